"""Expand the training grid (grid.toml) into scenarios of the catalogue format.

Each grid run becomes a catalogue entry (the same TOML-shaped table roadmu/scenarios/catalogue.toml
holds) and goes through ``roadmu.scenarios.parse_catalogue``: training runs are checked against the
vehicle interface exactly like the paper scenarios, and there is one scenario format.
Random parts (noise level and seed, mass-estimate error) are drawn from a generator seeded by the
grid seed and the run's name, so a run does not change when the grid around it grows.
"""

from __future__ import annotations

import math
import tomllib
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadmu.scenarios import Scenario, parse_catalogue
from roadmu.scenarios.catalogue import vehicle_default, vehicle_interface

GRID_PATH = Path(__file__).with_name("grid.toml")
GRAVITY = 9.80665
STEP_RISE = 0.15  # s, a pedal step reaches its level this fast
BAR_TO_DECEL = 0.1  # m/s2 per bar of demand, roughly, with the default brake gains
PROFILE_SHAPES = ("ramp", "step", "cycles")


class GridError(ValueError):
    """The grid file is malformed or empty; the message names the field."""


@dataclass(frozen=True)
class Grid:
    """The expanded grid: its scenarios by name plus the settings the dataset needs."""

    scenarios: dict[str, Scenario]
    step: float  # s
    validation_share: float
    seed: int
    source: bytes  # the grid file's bytes (part of the dataset cache key)

    def validation_names(self) -> set[str]:
        """The runs held out for validation: whole runs, never samples.

        Each run is held out by a seeded draw of its own (from the grid seed and its name), so a run
        stays on its side of the split when the grid grows, and two grids can be compared on the
        runs they share.
        """
        return {
            name
            for name in self.scenarios
            if _rng(self.seed, "validation " + name).random() < self.validation_share
        }


def _require(table: dict, key: str, where: str):
    if key not in table:
        raise GridError(f"{where}: missing {key!r}")
    return table[key]


def _rng(seed: int, name: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(name.encode())])


def _brake_signal(
    profile: dict, start: float, mu: float
) -> tuple[list[list[float]], list[list[float]], float]:
    """p_demand and throttle breakpoints of one profile, and the time [s] the final stop begins."""
    level = float(profile["level"])
    shape = profile["shape"]
    if shape == "ramp":
        return (
            [[0.0, 0.0], [start, 0.0], [start + level / float(profile["rate"]), level]],
            [[0.0, 0.0]],
            start,
        )
    if shape == "step":
        return [[0.0, 0.0], [start, 0.0], [start + STEP_RISE, level]], [[0.0, 0.0]], start
    # cycles: brake, release, accelerate (throttle scaled down on low mu: the FMU has no traction
    # control), repeated; then brake to standstill
    rise = level / float(profile["rate"])
    throttle = float(profile["throttle"]) * min(1.0, mu / 0.4)
    pressure, pedal = [[0.0, 0.0]], [[0.0, 0.0]]
    t = start
    for _ in range(int(profile["count"])):
        hold_end = t + rise + float(profile["brake_time"])
        pressure += [[t, 0.0], [t + rise, level], [hold_end, level], [hold_end + 0.1, 0.0]]
        accelerate_start, accelerate_end = hold_end + 0.3, hold_end + 0.3 + float(profile["accelerate"])
        pedal += [
            [accelerate_start, 0.0],
            [accelerate_start + 0.1, throttle],
            [accelerate_end, throttle],
            [accelerate_end + 0.1, 0.0],
        ]
        t = accelerate_end + 0.4
    pressure += [[t, 0.0], [t + rise, level]]
    return pressure, pedal, t


def _duration(grid: dict, profile: dict, speed_kmh: float, mu: float, final_brake: float) -> float:
    """Until about 1 s after standstill (estimated from the demand and the road), capped."""
    level = float(profile["level"])
    rise = level / float(profile["rate"]) if profile["shape"] != "step" else STEP_RISE
    deceleration = 0.8 * min(mu * GRAVITY, BAR_TO_DECEL * level)
    speed = speed_kmh / 3.6
    estimate = final_brake + rise + speed / max(deceleration, 0.05) + 1.0
    return round(min(float(grid["max_duration"]), estimate), 2)


def _entry(
    grid: dict,
    name: str,
    kind: str,
    speed_kmh: float,
    road: dict,
    mu_for_driver: float,
    profile: dict,
    mass_factor: float,
    description: str,
) -> dict:
    rng = _rng(int(grid["seed"]), name)
    noise = grid["noise"]
    low, high = noise["factor_range"]
    factor = float(rng.uniform(low, high))
    pressure, throttle, final_brake = _brake_signal(profile, float(grid["brake_start"]), mu_for_driver)
    duration = _duration(grid, profile, speed_kmh, mu_for_driver, final_brake)
    pressure = [point for point in pressure if point[0] <= duration]
    throttle = [point for point in throttle if point[0] <= duration]
    parameters = {
        "abs_enabled": bool(profile.get("abs", True)),
        "vehicle_mass": float(vehicle_default("vehicle_mass")) * mass_factor,
        "mass_error": float(rng.uniform(-grid["mass_error"], grid["mass_error"])),
        "noise_vx": float(noise["vx"]) * factor,
        "noise_omega": float(noise["omega"]) * factor,
        "noise_p": float(noise["p"]) * factor,
        "noise_seed": int(rng.integers(1, 2**31 - 1)),
    }
    return {
        "name": name,
        "description": description,
        "paper": "training grid",
        "kind": kind,
        "duration": duration,
        "speed_kmh": float(speed_kmh),
        "road": road,
        "parameters": parameters,
        "signals": {"p_demand": pressure, "throttle": throttle},
    }


def grid_entries(grid: dict) -> list[dict]:
    """Every run of the grid as a catalogue entry (see roadmu/scenarios/catalogue.toml)."""
    surfaces = _require(grid, "surfaces", "grid")
    axes = _require(grid, "axes", "grid")
    profiles = {p["name"]: p for p in _require(grid, "profile", "grid")}
    for name, profile in profiles.items():
        if profile.get("shape") not in PROFILE_SHAPES:
            raise GridError(f"profile {name!r}: shape must be one of {PROFILE_SHAPES}")
    entries = []
    for surface, mu in surfaces.items():
        for speed in axes["speed_kmh"]:
            for profile in profiles.values():
                for mass_factor in axes["mass_factor"]:
                    name = f"{surface}_{speed}kmh_{profile['name']}_m{mass_factor:g}"
                    description = (
                        f"{surface} (mu {mu:g}) from {speed} km/h, {profile['name']}, mass x{mass_factor:g}"
                    )
                    entries.append(
                        _entry(
                            grid,
                            name,
                            profile["kind"],
                            speed,
                            {"surface": surface},
                            mu,
                            profile,
                            mass_factor,
                            description,
                        )
                    )
    for special in grid.get("special", []):
        kind = _require(special, "kind", "special")
        for first, second in _require(special, "pairs", f"special {kind}"):
            for speed in special["speed_kmh"]:
                for profile_name in special["profiles"]:
                    if profile_name not in profiles:
                        raise GridError(f"special {kind}: unknown profile {profile_name!r}")
                    profile = profiles[profile_name]
                    name = f"{kind}_{first}_{second}_{speed}kmh_{profile_name}"
                    if kind == "jump":
                        speed_ms = speed / 3.6
                        x_jump = (
                            speed_ms * (float(grid["brake_start"]) + float(special["jump_after"]))
                            + float(vehicle_default("cg_to_front"))  # the front axle is ahead of the CG
                        )
                        road = {"surface": first, "after": second, "x_jump": round(x_jump, 2)}
                        description = (
                            f"{first} to {second} at x = {x_jump:.0f} m from {speed} km/h, {profile_name}"
                        )
                        driver_mu = min(surfaces[first], surfaces[second])
                    elif kind == "split":
                        road = {"left": first, "right": second}
                        description = (
                            f"split: left {first}, right {second}, from {speed} km/h, {profile_name}"
                        )
                        driver_mu = max(surfaces[first], surfaces[second])
                    else:
                        raise GridError(f"special: kind must be jump or split, got {kind!r}")
                    entries.append(
                        _entry(grid, name, kind, speed, road, driver_mu, profile, 1.0, description)
                    )
    return entries


def load_grid(path: str | Path = GRID_PATH) -> Grid:
    """Read grid.toml and expand it; GridError if it is malformed or holds no braking run."""
    path = Path(path)
    source = path.read_bytes()
    try:
        grid = tomllib.loads(source.decode())
    except tomllib.TOMLDecodeError as error:
        raise GridError(f"{path}: not valid TOML: {error}") from None
    entries = grid_entries(grid)
    if not entries:
        raise GridError(f"{path}: the grid is empty (no surface x speed x profile x mass, no special road)")
    data = {"surfaces": grid["surfaces"], "scenario": entries}
    scenarios = parse_catalogue(data, vehicle_interface())
    for scenario in scenarios.values():
        if scenario.brake_start is None:
            raise GridError(f"{path}: run {scenario.name!r} never brakes")
    step = float(grid.get("step", 0.01))
    if not (math.isfinite(step) and step > 0):
        raise GridError(f"{path}: step must be positive")
    share = float(grid.get("validation_share", 0.2))
    if not 0.0 <= share < 1.0:
        raise GridError(f"{path}: validation_share must be in [0, 1)")
    return Grid(scenarios, step, share, int(grid.get("seed", 0)), source)
