"""Expand the training grid (grid.toml) into scenarios of the catalogue format.

Each grid run becomes a catalogue entry (the same TOML-shaped table roadmu/scenarios/catalogue.toml
holds) and goes through ``roadmu.scenarios.parse_catalogue``: training runs are checked against the
vehicle interface exactly like the paper scenarios, and there is one scenario format.
Random parts (noise level and seed, mass-estimate error, the run's vehicle and its rolling-radius
errors) are drawn from a generator seeded by the grid seed and the run's name, so a run does not
change when the grid around it grows.

Every cell (surface x speed x profile) is driven by the reference car (the paper's, or the car a
fleet is drawn ``around``) at each ``axes.mass_factor``; a grid that names a ``fleet``
(training/fleet.toml) adds ``axes.vehicles`` fleet vehicles per cell, and each special road is then
driven by the reference car and by ``special_vehicles`` fleet vehicles. The reference runs are what
the paper's input sets train on (training/config.toml ``[vehicles]``); they have no hidden
rolling-radius error, as the catalogue's car has none.
"""

from __future__ import annotations

import math
import tomllib
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np

from roadmu.scenarios import Scenario, parse_catalogue
from roadmu.scenarios.catalogue import vehicle_interface
from roadmu.training.fleet import FLEET_PATH, REFERENCE_NAME, Fleet, FleetError, Vehicle, load_fleet

GRID_PATH = Path(__file__).with_name("grid.toml")
GRAVITY = 9.80665
STEP_RISE = 0.15  # s, a pedal step reaches its level this fast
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
    source: bytes  # the grid file's bytes, and the fleet's (part of the dataset cache key)
    vehicles: dict[str, Vehicle]  # run name -> the vehicle it drives (its data-sheet calibration)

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


def _duration(
    grid: dict, profile: dict, speed_kmh: float, mu: float, final_brake: float, decel_per_bar: float
) -> float:
    """Until about 1 s after standstill (estimated from the demand, the brakes and the road), capped."""
    level = float(profile["level"])
    rise = level / float(profile["rate"]) if profile["shape"] != "step" else STEP_RISE
    deceleration = 0.8 * min(mu * GRAVITY, decel_per_bar * level)
    speed = speed_kmh / 3.6
    estimate = final_brake + rise + speed / max(deceleration, 0.05) + 1.0
    return round(min(float(grid["max_duration"]), estimate), 2)


@dataclass(frozen=True)
class _Run:
    """What a run of the grid is before its random parts are drawn."""

    name: str
    kind: str
    speed_kmh: float
    road: dict
    mu_for_driver: float  # the road mu the driver's demand is sized for
    profile: dict
    description: str
    jump_after: float | None = None  # s of braking before the front axle meets the jump


def _vehicle_of(
    rng: np.random.Generator, fleet: Fleet | None, mass_factor: float | None
) -> tuple[Vehicle, dict]:
    """The run's vehicle and per-run parameters: the reference car at ``mass_factor`` times its mass,
    or (``mass_factor`` None) a draw from the fleet."""
    if mass_factor is None:
        return fleet.draw(rng)
    reference = fleet.reference if fleet is not None else Vehicle(REFERENCE_NAME, {})
    mass = float(reference.parameters.get("vehicle_mass", vehicle_interface()["vehicle_mass"].start))
    return reference, {"vehicle_mass": mass * mass_factor}


def _entry(grid: dict, run: _Run, fleet: Fleet | None, mass_factor: float | None) -> tuple[dict, Vehicle]:
    rng = _rng(int(grid["seed"]), run.name)
    noise = grid["noise"]
    low, high = noise["factor_range"]
    factor = float(rng.uniform(low, high))
    vehicle, extra = _vehicle_of(_rng(int(grid["seed"]), "vehicle " + run.name), fleet, mass_factor)
    parameters = {**vehicle.parameters, **extra}
    probe = Vehicle(vehicle.name, parameters)
    pressure, throttle, final_brake = _brake_signal(
        run.profile, float(grid["brake_start"]), run.mu_for_driver
    )
    duration = _duration(
        grid, run.profile, run.speed_kmh, run.mu_for_driver, final_brake, probe.deceleration_per_bar()
    )
    pressure = [point for point in pressure if point[0] <= duration]
    throttle = [point for point in throttle if point[0] <= duration]
    road = dict(run.road)
    if run.jump_after is not None:
        cg_to_front = float(parameters.get("cg_to_front", vehicle_interface()["cg_to_front"].start))
        x_jump = run.speed_kmh / 3.6 * (float(grid["brake_start"]) + run.jump_after) + cg_to_front
        road["x_jump"] = round(x_jump, 2)  # the front axle (ahead of the CG) meets it then
    noise_level = factor * vehicle.noise_factor
    parameters.update(
        {
            "abs_enabled": bool(run.profile.get("abs", True)),
            "mass_error": float(rng.uniform(-grid["mass_error"], grid["mass_error"])),
            "noise_vx": float(noise["vx"]) * noise_level,
            "noise_omega": float(noise["omega"]) * noise_level,
            "noise_p": float(noise["p"]) * noise_level,
            "noise_seed": int(rng.integers(1, 2**31 - 1)),
        }
    )
    entry = {
        "name": run.name,
        "description": f"{run.description}; vehicle {vehicle.name}",
        "paper": "training grid",
        "kind": run.kind,
        "duration": duration,
        "speed_kmh": float(run.speed_kmh),
        "road": road,
        "parameters": parameters,
        "signals": {"p_demand": pressure, "throttle": throttle},
    }
    return entry, Vehicle(vehicle.name, {**vehicle.parameters, **extra}, vehicle.noise_factor)


RunDraw = tuple[_Run, float | None]  # a run and its reference-car mass factor, or None: a fleet draw


def _drivers(template: _Run, factors: list, fleet_runs: int) -> list[RunDraw]:
    """The runs of one cell or special road: the reference car at each mass factor, then fleet draws."""
    name, text = template.name, template.description
    runs = [
        (replace(template, name=f"{name}_m{f:g}", description=f"{text}, mass x{f:g}"), float(f))
        for f in factors
    ]
    return runs + [(replace(template, name=f"{name}_v{k}"), None) for k in range(fleet_runs)]


def _cell_runs(grid: dict, profiles: dict) -> list[RunDraw]:
    """Every surface x speed x profile cell, driven by the reference car and the fleet (module doc)."""
    surfaces, axes = grid["surfaces"], grid["axes"]
    factors = _require(axes, "mass_factor", "grid axes")
    repeats = int(axes.get("vehicles", 0)) if "fleet" in grid else 0
    runs = []
    for surface, mu in surfaces.items():
        for speed in axes["speed_kmh"]:
            for profile in profiles.values():
                cell = f"{surface}_{speed}kmh_{profile['name']}"
                description = f"{surface} (mu {mu:g}) from {speed} km/h, {profile['name']}"
                cell_run = partial(
                    _Run,
                    kind=profile["kind"],
                    speed_kmh=speed,
                    road={"surface": surface},
                    mu_for_driver=mu,
                    profile=profile,
                )
                runs += _drivers(cell_run(cell, description=description), factors, repeats)
    return runs


def _special_runs(grid: dict, profiles: dict) -> list[_Run]:
    surfaces = grid["surfaces"]
    runs = []
    for special in grid.get("special", []):
        kind = _require(special, "kind", "special")
        if kind not in ("jump", "split"):
            raise GridError(f"special: kind must be jump or split, got {kind!r}")
        for first, second in _require(special, "pairs", f"special {kind}"):
            for speed in special["speed_kmh"]:
                for profile_name in special["profiles"]:
                    if profile_name not in profiles:
                        raise GridError(f"special {kind}: unknown profile {profile_name!r}")
                    name = f"{kind}_{first}_{second}_{speed}kmh_{profile_name}"
                    if kind == "jump":
                        road = {"surface": first, "after": second}
                        driver_mu = min(surfaces[first], surfaces[second])
                        text = f"{first} to {second} from {speed} km/h, {profile_name}"
                        jump_after = float(special["jump_after"])
                    else:
                        road = {"left": first, "right": second}
                        driver_mu = max(surfaces[first], surfaces[second])
                        text = f"split: left {first}, right {second}, from {speed} km/h, {profile_name}"
                        jump_after = None
                    runs.append(
                        _Run(name, kind, speed, road, driver_mu, profiles[profile_name], text, jump_after)
                    )
    return runs


def grid_entries(grid: dict, fleet: Fleet | None = None) -> tuple[list[dict], dict[str, Vehicle]]:
    """Every run of the grid as a catalogue entry (see roadmu/scenarios/catalogue.toml), and the
    vehicle each run drives."""
    _require(grid, "surfaces", "grid")
    _require(grid, "axes", "grid")
    profiles = {p["name"]: p for p in _require(grid, "profile", "grid")}
    for name, profile in profiles.items():
        if profile.get("shape") not in PROFILE_SHAPES:
            raise GridError(f"profile {name!r}: shape must be one of {PROFILE_SHAPES}")
    entries, vehicles = [], {}
    special_vehicles = int(grid.get("special_vehicles", 0)) if "fleet" in grid else 0
    specials = [
        draw for run in _special_runs(grid, profiles) for draw in _drivers(run, [1.0], special_vehicles)
    ]
    runs = _cell_runs(grid, profiles) + specials
    for run, mass_factor in runs:
        entry, vehicle = _entry(grid, run, fleet, mass_factor)
        entries.append(entry)
        vehicles[run.name] = vehicle
    return entries, vehicles


def load_grid(path: str | Path = GRID_PATH, around: Mapping[str, object] | None = None) -> Grid:
    """Read grid.toml and expand it; GridError if it or its fleet is malformed or it holds no braking run.

    ``around``: VehicleDynamics parameters of a car; the grid's fleet is then drawn around that car
    (training/fleet.py), for training an estimator on one's own vehicle.
    """
    path = Path(path)
    source = path.read_bytes()
    try:
        grid = tomllib.loads(source.decode())
    except tomllib.TOMLDecodeError as error:
        raise GridError(f"{path}: not valid TOML: {error}") from None
    fleet = None
    if "fleet" in grid or around is not None:
        try:
            fleet = load_fleet(path.parent / grid.get("fleet", FLEET_PATH), around)
        except (FleetError, OSError) as error:
            raise GridError(f"{path}: fleet: {error}") from None
        grid.setdefault("fleet", str(FLEET_PATH))
        source += b"\nfleet " + fleet.source
    entries, vehicles = grid_entries(grid, fleet)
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
    return Grid(scenarios, step, share, int(grid.get("seed", 0)), source, vehicles)
