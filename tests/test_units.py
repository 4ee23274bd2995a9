"""Every FMU variable's unit, written down here by hand from its physical meaning and checked against
the built modelDescription.xml. The table is deliberately not generated from interface.toml: a unit
changed by mistake there (a speed in km/h, a pressure in Pa) is caught because this file disagrees.
A new variable must be added here, with its unit, by whoever adds it. ``None``: no unit (a Boolean,
an integer code or a count)."""

from __future__ import annotations

from pathlib import Path

import pytest
from fmpy import read_model_description

from roadmu.estimator.inputs import WHEELS


def per_wheel(prefix: str, unit: str | None) -> dict[str, str | None]:
    return {f"{prefix}_{w}": unit for w in WHEELS}


# What a vehicle's sensors give the estimator, in SI units except the pressure (bar, as brake
# systems report it).
VEHICLE_SIGNALS = {"vx": "m/s", **per_wheel("omega", "rad/s"), **per_wheel("p", "bar"), "mass": "kg"}

ESTIMATOR_OUTPUTS = {
    **per_wheel("mu_hat", "1"),
    **per_wheel("mu_valid", None),
    **per_wheel("road_class", None),
    "braking": None,
    "input_fault": None,
    "input_fault_code": None,
    **per_wheel("in_domain", None),
}

ESTIMATOR = {
    **VEHICLE_SIGNALS,
    "wheel_radius": "m",
    "input_set": None,
    "buffer_length": None,
    "sample_time": "s",
    "brake_pressure_threshold": "bar",
    "brake_release_time": "s",
    "estimate_min_speed": "m/s",
    "mu_default": "1",
    "pressure_max": "bar",
    "wheel_inertia": "kg.m2",
    "brake_gain_front": "N.m/bar",
    "brake_gain_rear": "N.m/bar",
    "wheelbase": "m",
    "cg_to_front": "m",
    "cg_height": "m",
    **ESTIMATOR_OUTPUTS,
}

VEHICLE = {
    # driver inputs
    "p_demand": "bar",
    "throttle": "1",
    "steer": "rad",
    # run and road
    "v0": "m/s",
    "abs_enabled": None,
    "mu_left": "1",
    "mu_right": "1",
    "mu_left_after": "1",
    "mu_right_after": "1",
    "x_jump": "m",
    # sensors
    "mass_error": "1",
    "noise_vx": "m/s",
    "noise_omega": "rad/s",
    "noise_p": "bar",
    "pressure_offset": "bar",
    "noise_seed": None,
    "omega_resolution": "rad/s",
    "sensor_period": "s",
    # the car
    "vehicle_mass": "kg",
    "wheel_radius": "m",
    "wheelbase": "m",
    "cg_to_front": "m",
    "cg_height": "m",
    "track_width": "m",
    "yaw_inertia": "kg.m2",
    "wheel_inertia": "kg.m2",
    "load_transfer_lag": "s",
    "brake_gain_front": "N.m/bar",
    "brake_gain_rear": "N.m/bar",
    "brake_lag": "s",
    "brake_build_rate": "bar/s",
    "brake_dump_rate": "bar/s",
    "abs_slip_dump": "1",
    "abs_wheel_decel": "m/s2",
    "abs_reapply_rate": "bar/s",
    "abs_logic": None,
    "abs_slip_target": "1",
    "abs_dump_floor": "1",
    "abs_reapply_time": "s",
    "drive_torque_max": "N.m",
    "drive_power_max": "W",
    "drag_area": "N.s2/m2",
    "rolling_resistance": "1",
    "cornering_stiffness_ratio": "1",
    "tyre_model": None,
    "tyre_stiffness_scale": "1",
    "tyre_shape_scale": "1",
    **per_wheel("radius_error", "1"),
    # outputs
    **VEHICLE_SIGNALS,
    "ax": "m/s2",
    "ay": "m/s2",
    "yaw_rate": "rad/s",
    "x": "m",
    "y": "m",
    **per_wheel("mu", "1"),
    **per_wheel("slip", "1"),
    "vx_true": "m/s",
    "abs_active": None,
}

# The driver inputs and their breakpoints: times in s, values in the signal's unit.
DRIVER_SIGNALS = {"p_demand": "bar", "throttle": "1", "steer": "rad"}
DRIVER = {
    **DRIVER_SIGNALS,
    **{f"{signal}_n": None for signal in DRIVER_SIGNALS},
    **{f"{signal}_t_{k}": "s" for signal in DRIVER_SIGNALS for k in range(1, 17)},
    **{f"{signal}_v_{k}": unit for signal, unit in DRIVER_SIGNALS.items() for k in range(1, 17)},
}

UNITS: dict[str, dict[str, str | None]] = {
    "VehicleDynamics": VEHICLE,
    "DriverInputs": DRIVER,
    "FrictionEstimator": ESTIMATOR,
    "FrictionEstimatorNative": ESTIMATOR,
    "FrictionEstimatorModelBased": {k: v for k, v in ESTIMATOR.items() if k != "input_set"},
    "EmptyPython": {**VEHICLE_SIGNALS, **ESTIMATOR_OUTPUTS},
    "EmptyC": {"u": "1", "y": "1"},
}


def declared_units(fmu: Path) -> dict[str, str | None]:
    """Units by variable name; FMI 3's independent variable (``time``) is checked to be in s and left out."""
    md = read_model_description(str(fmu))
    units = {}
    for v in md.modelVariables:
        if v.causality == "independent":
            assert (v.name, v.unit) == ("time", "s"), f"{fmu.name}: independent variable {v.name} [{v.unit}]"
            continue
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        units[v.name] = unit
    return units


def built_fmus(fmu_dir: Path) -> list[Path]:
    return sorted(fmu_dir.rglob("*.fmu"))


def test_every_model_has_a_units_table(fmu_dir):
    models = {read_model_description(str(f)).modelName for f in built_fmus(fmu_dir)}
    assert models <= set(UNITS), f"add the units of {sorted(models - set(UNITS))} to tests/test_units.py"
    assert set(UNITS) <= models


@pytest.mark.parametrize("model", sorted(UNITS))
def test_every_variable_declares_the_unit_of_its_physical_meaning(fmu_dir, model):
    fmus = [f for f in built_fmus(fmu_dir) if read_model_description(str(f)).modelName == model]
    assert fmus, f"{model}.fmu was not built"
    expected = UNITS[model]
    for fmu in fmus:
        declared = declared_units(fmu)
        unlisted = sorted(set(declared) - set(expected))
        assert not unlisted, f"{fmu.name}: add {unlisted} with their units to tests/test_units.py"
        gone = sorted(set(expected) - set(declared))
        assert not gone, f"{fmu.name} no longer has {gone}"
        wrong = {n: (declared[n], expected[n]) for n in expected if declared[n] != expected[n]}
        assert not wrong, f"{fmu.name}: declared vs physical unit {wrong}"
