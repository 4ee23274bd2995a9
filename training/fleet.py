"""The training fleet (fleet.toml): vehicles of VehicleDynamics.fmu drawn, seeded, over ranges.

A fleet vehicle is a set of VehicleDynamics parameters (its data sheet plus what the data sheet does
not say: tyre law and shape, brake lag, ABS tuning, sensor quality). The grid (training/grid.py)
gives every run one vehicle: the reference car (the paper's, or ``around``) for a share of the runs,
a fleet member for the rest; rolling-radius errors are drawn per run on top.

Choices where the fleet's design gives only ranges: masses are drawn log-uniformly (small and large cars
alike); wheel inertia follows radius^2 and sqrt(mass) around the paper car's 1.2 kg.m2; brake gains
come from the pressure for 1 g and the front share, so every car is physically consistent; yaw
inertia is the paper car's 0.22 m L^2. With ``around`` every [around] parameter varies by its share
around the given car and the rest stays the car's own.
"""

from __future__ import annotations

import math
import tomllib
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadmu.estimator.inputs import WHEELS
from roadmu.scenarios.calibration import calibration_of
from roadmu.scenarios.catalogue import vehicle_default, vehicle_interface

FLEET_PATH = Path(__file__).with_name("fleet.toml")
GRAVITY = 9.80665
REFERENCE_NAME = "reference_car"  # the paper's car, or the car given as ``around``
# The paper car (VehicleDynamics' start values) the fleet's scaling laws are anchored to.
_PAPER_CAR = {
    name: float(vehicle_default(name))
    for name in (
        "vehicle_mass",
        "wheelbase",
        "yaw_inertia",
        "wheel_radius",
        "wheel_inertia",
        "drive_torque_max",
    )
}
# The paper car's yaw inertia over m L^2.
YAW_INERTIA_SHARE = _PAPER_CAR["yaw_inertia"] / (_PAPER_CAR["vehicle_mass"] * _PAPER_CAR["wheelbase"] ** 2)


class FleetError(ValueError):
    """The fleet file is malformed; the message names the field."""


@dataclass(frozen=True)
class Vehicle:
    """One vehicle: its name, VehicleDynamics ``parameters`` and its sensor ``noise_factor``."""

    name: str
    parameters: Mapping[str, float | int]
    noise_factor: float = 1.0

    @property
    def calibration(self) -> dict[str, float]:
        """What its data sheet tells an estimator (roadmu.scenarios.calibration): nominal values only."""
        return calibration_of(self.parameters)

    def deceleration_per_bar(self) -> float:
        """Deceleration [m/s2] per bar of pressure at every wheel, below the friction limit."""
        p = {
            n: float(self.parameters.get(n, vehicle_default(n)))
            for n in ("brake_gain_front", "brake_gain_rear", "wheel_radius", "vehicle_mass")
        }
        torque = 2.0 * (p["brake_gain_front"] + p["brake_gain_rear"])
        return torque / (p["wheel_radius"] * p["vehicle_mass"])


@dataclass(frozen=True)
class Fleet:
    """The reference car, the sampled members and the per-run settings of fleet.toml."""

    reference: Vehicle
    members: tuple[Vehicle, ...]
    reference_share: float
    reference_mass_factor: tuple[float, float]
    radius_error: float
    pressure_offset: float  # [bar] per-run pressure-sensor zero error, uniform in +/- this
    source: bytes  # the fleet file plus ``around``: part of the dataset cache key

    def draw(self, rng: np.random.Generator) -> tuple[Vehicle, dict[str, float]]:
        """A run's vehicle and its per-run parameters (load of the reference car, radius errors and
        pressure-sensor offset: the hidden sensor errors)."""
        extra: dict[str, float] = {}
        if not self.members or rng.random() < self.reference_share:
            vehicle = self.reference
            low, high = self.reference_mass_factor
            mass = float(self.reference.parameters.get("vehicle_mass", vehicle_default("vehicle_mass")))
            extra["vehicle_mass"] = mass * float(rng.uniform(low, high))
        else:
            vehicle = self.members[int(rng.integers(len(self.members)))]
        for wheel in WHEELS:
            extra[f"radius_error_{wheel}"] = float(rng.uniform(-self.radius_error, self.radius_error))
        if self.pressure_offset:
            extra["pressure_offset"] = float(rng.uniform(-self.pressure_offset, self.pressure_offset))
        return vehicle, extra


def _range(table: Mapping, key: str) -> tuple[float, float]:
    value = table.get(key)
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, int | float) for v in value)):
        raise FleetError(f"fleet: vehicle.{key} must be [low, high], got {value!r}")
    low, high = float(value[0]), float(value[1])
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise FleetError(f"fleet: vehicle.{key} = {value!r} is not a range low <= high")
    return low, high


def _uniform(rng: np.random.Generator, table: Mapping, key: str) -> float:
    low, high = _range(table, key)
    return float(rng.uniform(low, high))


def sample_vehicle(table: Mapping, rng: np.random.Generator, name: str) -> Vehicle:
    """One vehicle over the [vehicle] ranges of fleet.toml."""
    low, high = _range(table, "vehicle_mass")
    mass = float(math.exp(rng.uniform(math.log(low), math.log(high))))
    wheelbase = _uniform(rng, table, "wheelbase")
    radius = _uniform(rng, table, "wheel_radius")
    front_share, p_1g = _uniform(rng, table, "brake_front_share"), _uniform(rng, table, "brake_pressure_1g")
    total_gain = mass * GRAVITY * radius / (2.0 * p_1g)  # N.m/bar per wheel pair share
    models = [int(m) for m in table.get("tyre_model", [0])]
    share_0 = float(table.get("tyre_model_0_share", 1.0 / len(models)))
    tyre_model = (
        0 if (0 in models and rng.random() < share_0) else int(rng.choice([m for m in models if m] or [0]))
    )
    power = _uniform(rng, table, "power_to_mass") * mass
    parameters = {
        "vehicle_mass": mass,
        "wheelbase": wheelbase,
        "cg_to_front": _uniform(rng, table, "cg_front_share") * wheelbase,
        "cg_height": _uniform(rng, table, "cg_height"),
        "track_width": _uniform(rng, table, "track_width"),
        "yaw_inertia": YAW_INERTIA_SHARE * mass * wheelbase**2,
        "wheel_radius": radius,
        "wheel_inertia": _PAPER_CAR["wheel_inertia"]
        * (radius / _PAPER_CAR["wheel_radius"]) ** 2
        * math.sqrt(mass / _PAPER_CAR["vehicle_mass"])
        * _uniform(rng, table, "wheel_inertia_factor"),
        "brake_gain_front": front_share * total_gain,
        "brake_gain_rear": (1.0 - front_share) * total_gain,
        "brake_lag": _uniform(rng, table, "brake_lag"),
        "abs_slip_dump": _uniform(rng, table, "abs_slip_dump"),
        "abs_wheel_decel": _uniform(rng, table, "abs_wheel_decel"),
        "abs_reapply_rate": _uniform(rng, table, "abs_reapply_rate"),
        "drag_area": _uniform(rng, table, "drag_area"),
        "drive_power_max": power,
        "drive_torque_max": _PAPER_CAR["drive_torque_max"] * mass / _PAPER_CAR["vehicle_mass"],
        "tyre_model": tyre_model,
        "tyre_stiffness_scale": _uniform(rng, table, "tyre_stiffness_scale"),
        "tyre_shape_scale": _uniform(rng, table, "tyre_shape_scale"),
    }
    return Vehicle(name, parameters, _uniform(rng, table, "noise_factor"))


def vary_around(car: Mapping[str, float], shares: Mapping, table: Mapping, rng, name: str) -> Vehicle:
    """A vehicle around ``car``: each [around] parameter within +/- its share of the car's value;
    tyre law and shape, sensor quality as the fleet draws them."""
    base = sample_vehicle(table, rng, name)
    parameters = {**car}
    for key in ("tyre_model", "tyre_stiffness_scale", "tyre_shape_scale"):
        parameters[key] = base.parameters[key]
    for key, share in shares.items():
        value = float(car.get(key, vehicle_default(key)))
        parameters[key] = value * (1.0 + float(rng.uniform(-float(share), float(share))))
    if parameters.get("cg_to_front", vehicle_default("cg_to_front")) >= parameters.get(
        "wheelbase", vehicle_default("wheelbase")
    ):
        raise FleetError(f"fleet around the given car: {name} has its CG behind the rear axle")
    return Vehicle(name, parameters, base.noise_factor)


def check_vehicle_parameters(parameters: Mapping[str, object], where: str) -> dict[str, float | int]:
    """``parameters`` checked against VehicleDynamics' interface: known names, numbers."""
    known = {v.name: v for v in vehicle_interface().by_causality("parameter")}
    checked: dict[str, float | int] = {}
    for key, value in parameters.items():
        if key not in known:
            raise FleetError(f"{where}: VehicleDynamics has no parameter {key!r}")
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise FleetError(f"{where}: {key} must be a finite number, got {value!r}")
        checked[key] = int(value) if known[key].type == "Integer" else float(value)
    return checked


# Set per run by the grid (road, speed, noise, hidden errors), never by a car's data.
RUN_PARAMETERS = (
    "v0",
    "mu_left",
    "mu_right",
    "mu_left_after",
    "mu_right_after",
    "x_jump",
    "abs_enabled",
    "mass_error",
    "noise_vx",
    "noise_omega",
    "noise_p",
    "noise_seed",
    *(f"radius_error_{w}" for w in WHEELS),
    "pressure_offset",
)


def read_vehicle_file(path: str | Path) -> dict[str, float | int]:
    """A car's VehicleDynamics parameters from a TOML file of ``name = value`` lines (e.g. the
    ``my_car.toml`` of ``roadmu train --vehicle``); FleetError names a faulty entry."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as error:
        raise FleetError(f"{path}: cannot be read ({error})") from None
    except tomllib.TOMLDecodeError as error:
        raise FleetError(f"{path}: not valid TOML: {error}") from None
    per_run = [key for key in data if key in RUN_PARAMETERS]
    if per_run:
        raise FleetError(f"{path}: {', '.join(per_run)} is set per run by the training grid, not by the car")
    if not data:
        raise FleetError(f"{path}: no VehicleDynamics parameter given")
    return check_vehicle_parameters(data, str(path))


def _run_share(data: Mapping, path: Path, key: str) -> float:
    """A [run] half-width (``key`` +/- this, drawn per run): a finite number >= 0, 0 when absent."""
    value = data.get("run", {}).get(key, 0.0)
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (math.isfinite(value) and value >= 0)
    ):
        raise FleetError(
            f"{path}: run.{key} must be a number >= 0 (the half-width of a uniform draw), got {value!r}"
        )
    return float(value)


def load_fleet(path: str | Path = FLEET_PATH, around: Mapping[str, object] | None = None) -> Fleet:
    """Read fleet.toml and sample its vehicles; with ``around`` (VehicleDynamics parameters of a
    car) the fleet is drawn around that car and the car itself is the reference."""
    path = Path(path)
    source = path.read_bytes()
    try:
        data = tomllib.loads(source.decode())
    except tomllib.TOMLDecodeError as error:
        raise FleetError(f"{path}: not valid TOML: {error}") from None
    table = data.get("vehicle")
    if not isinstance(table, dict):
        raise FleetError(f"{path}: missing the [vehicle] ranges")
    seed, size = int(data.get("seed", 0)), int(data.get("size", 0))
    car = check_vehicle_parameters(around or {}, "the given car")
    members = []
    for index in range(size):
        name = f"fleet_{index:03d}"
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        if around is None:
            members.append(sample_vehicle(table, rng, name))
        else:
            members.append(vary_around(car, data.get("around", {}), table, rng, name))
    share = float(data.get("paper_car_share", 0.0))
    if not 0.0 <= share <= 1.0:
        raise FleetError(f"{path}: paper_car_share must be in [0, 1]")
    low, high = data.get("paper_car_mass_factor", [1.0, 1.0])
    around_bytes = repr(sorted(car.items())).encode()
    return Fleet(
        reference=Vehicle(REFERENCE_NAME, car),
        members=tuple(members),
        reference_share=share,
        reference_mass_factor=(float(low), float(high)),
        radius_error=_run_share(data, path, "radius_error"),
        pressure_offset=_run_share(data, path, "pressure_offset"),
        source=source + b"\naround " + around_bytes,
    )
