"""The foreign-vehicle suite (training/foreign.toml) as catalogue-format scenarios.

Every [[run]] template is driven by every vehicle; each becomes a catalogue entry (the format of
roadmu/scenarios/catalogue.toml) and goes through ``parse_catalogue``, so a foreign run is checked,
simulated and scored exactly like a paper scenario. The driver's demand is a deceleration, turned
into each vehicle's own pressure; the vehicle's part (dev or test) decides where its runs count.
"""

from __future__ import annotations

import math
import tomllib
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from roadmu.estimator.physics import GRAVITY
from roadmu.paths import TRAINING_DIR
from roadmu.scenarios.calibration import calibration_of
from roadmu.scenarios.catalogue import (
    CatalogueError,
    Scenario,
    parse_catalogue,
    vehicle_default,
    vehicle_interface,
)

FOREIGN_PATH = TRAINING_DIR / "foreign.toml"
PARTS = ("dev", "test")
STEP_RISE = 0.15  # s, a pedal step reaches its level this fast
# VehicleDynamics' mechanisms that only this suite uses, never the training (fleet.toml, grid.toml):
# parameter -> its foreign-only values (tyre laws, ABS logics), or None: any value but the default 0
# (the sensor behaviour). tests/test_foreign_suite.py keeps them out of training and in both parts.
FOREIGN_ONLY: dict[str, tuple[int, ...] | None] = {
    "tyre_model": (2, 4),  # Burckhardt, TMsimple
    "abs_logic": (1, 2),  # slip target, slow cycle
    "omega_resolution": None,  # wheel-speed quantisation
    "sensor_period": None,  # sample and hold at a bus period
}


def foreign_mechanisms(parameters: Mapping[str, object]) -> list[str]:
    """The foreign-only mechanisms (FOREIGN_ONLY) a set of VehicleDynamics parameters uses, named
    ``tyre_model 4``, ``abs_logic 1``, ``sensor_period``; empty for a car the training may see."""
    used = []
    for name, values in FOREIGN_ONLY.items():
        value = parameters.get(name, vehicle_default(name))
        if values is None and float(value) != 0.0:
            used.append(name)
        elif values is not None and int(value) in values:
            used.append(f"{name} {int(value)}")
    return used


@dataclass(frozen=True)
class ForeignSuite:
    """The suite's scenarios by run name, and for each run its vehicle, part and tyre model."""

    scenarios: dict[str, Scenario]
    vehicle: dict[str, str]
    part: dict[str, str]
    tyre_model: dict[str, int]
    descriptions: dict[str, str]  # vehicle name -> description

    def select(self, part: str | None) -> ForeignSuite:
        """Only the runs of ``part`` (dev or test); None: all."""
        if part is None:
            return self
        keep = [name for name in self.scenarios if self.part[name] == part]
        return ForeignSuite(
            {n: self.scenarios[n] for n in keep},
            {n: self.vehicle[n] for n in keep},
            {n: self.part[n] for n in keep},
            {n: self.tyre_model[n] for n in keep},
            self.descriptions,
        )


def _pressure_for(parameters: Mapping[str, object], decel_g: float) -> float:
    """The pressure [bar] at every wheel that decelerates the vehicle by ``decel_g`` below the limit."""
    p = {
        n: float(parameters.get(n, vehicle_default(n)))
        for n in ("brake_gain_front", "brake_gain_rear", "wheel_radius", "vehicle_mass")
    }
    return (
        decel_g
        * GRAVITY
        * p["vehicle_mass"]
        * p["wheel_radius"]
        / (2 * (p["brake_gain_front"] + p["brake_gain_rear"]))
    )


def _entry(data: dict, vehicle_name: str, vehicle: dict, run: dict, surfaces: Mapping[str, float]) -> dict:
    name = f"{vehicle_name}_{run['name']}"
    brake = run.get("brake", {})
    parameters = dict(vehicle.get("parameters", {}))
    start = float(data.get("brake_start", 1.0))
    if brake.get("shape") not in ("ramp", "step") or not isinstance(brake.get("decel_g"), int | float):
        raise CatalogueError(f"foreign run {run.get('name')!r}: brake needs shape ramp|step and decel_g")
    level = round(_pressure_for(parameters, float(brake["decel_g"])), 2)
    rise = float(brake.get("rise", STEP_RISE)) if brake["shape"] == "ramp" else STEP_RISE
    road = dict(run.get("road", {}))
    mus = [surfaces[v] for k, v in road.items() if k != "x_jump" and isinstance(v, str) and v in surfaces]
    speed = float(run["speed_kmh"]) / 3.6
    if "jump_after" in run:
        cg_to_front = float(parameters.get("cg_to_front", vehicle_default("cg_to_front")))
        road["x_jump"] = round(speed * (start + float(run["jump_after"])) + cg_to_front, 2)
    road_mu = min(mus or [1.0]) if "jump_after" in run else max(mus or [1.0])  # a jump ends on its last road
    deceleration = 0.8 * min(road_mu * GRAVITY, float(brake["decel_g"]) * GRAVITY)
    duration = min(
        float(data.get("max_duration", 15.0)), start + rise + speed / max(deceleration, 0.05) + 1.5
    )
    factor = float(vehicle.get("noise_factor", 1.0))
    noise = data.get("noise", {})
    parameters.update(
        {
            "noise_vx": float(noise.get("vx", 0.0)) * factor,
            "noise_omega": float(noise.get("omega", 0.0)) * factor,
            "noise_p": float(noise.get("p", 0.0)) * factor,
            "noise_seed": int(vehicle.get("noise_seed", 1)) * 1000 + zlib.crc32(run["name"].encode()) % 1000,
        }
    )
    return {
        "name": name,
        "description": f"{vehicle_name}: {run.get('description', run['name'])}",
        "paper": f"foreign suite ({vehicle.get('part')})",
        "kind": run.get("kind", ""),
        "duration": round(math.ceil(duration * 10) / 10, 1),
        "speed_kmh": float(run["speed_kmh"]),
        "road": road,
        "parameters": parameters,
        "signals": {"p_demand": [[0.0, 0.0], [start, 0.0], [start + rise, level]]},
    }


def parse_foreign(data: Mapping) -> ForeignSuite:
    """Expand foreign-suite data (as read from TOML); CatalogueError names the faulty entry."""
    surfaces = dict(data.get("surfaces", {}))
    vehicles = data.get("vehicle", {})
    runs = data.get("run", [])
    if not vehicles or not runs:
        raise CatalogueError("foreign suite: needs [vehicle.<name>] tables and [[run]] entries")
    entries, vehicle_of, part_of, tyre_of = [], {}, {}, {}
    for vehicle_name, vehicle in vehicles.items():
        if vehicle.get("part") not in PARTS:
            raise CatalogueError(f"foreign vehicle {vehicle_name!r}: part must be one of {PARTS}")
        for run in runs:
            entry = _entry(data, vehicle_name, vehicle, run, surfaces)
            entries.append(entry)
            vehicle_of[entry["name"]] = vehicle_name
            part_of[entry["name"]] = vehicle["part"]
            tyre_of[entry["name"]] = int(
                vehicle.get("parameters", {}).get("tyre_model", vehicle_default("tyre_model"))
            )
    scenarios = parse_catalogue({"surfaces": surfaces, "scenario": entries}, vehicle_interface())
    descriptions = {name: str(v.get("description", name)) for name, v in vehicles.items()}
    return ForeignSuite(scenarios, vehicle_of, part_of, tyre_of, descriptions)


def load_foreign(path: str | Path = FOREIGN_PATH) -> ForeignSuite:
    """Read and expand a foreign-suite file."""
    path = Path(path)
    with path.open("rb") as stream:
        data = tomllib.load(stream)
    try:
        return parse_foreign(data)
    except CatalogueError as error:
        raise CatalogueError(f"{path.name}: {error}") from None


@cache
def foreign_suite() -> ForeignSuite:
    """The shipped suite (training/foreign.toml), read once."""
    return load_foreign()


def estimator_calibration(scenario: Scenario, estimator_parameters: set[str]) -> dict[str, float]:
    """The vehicle's data-sheet calibration for an estimator instance: only the parameters the
    estimator FMU has (by name), so this works with estimators with or without calibration inputs."""
    return {k: v for k, v in calibration_of(scenario.parameters).items() if k in estimator_parameters}
