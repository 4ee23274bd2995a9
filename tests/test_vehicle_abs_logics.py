"""VehicleDynamics' ABS control logics (abs_logic 0 cycle, 1 slip target, 2 slow cycle) under full
braking on the built FMU: each keeps the wheels from locking and stops the car shorter than locked
wheels, the slip target holds its slip, the slow cycle cycles 2-4 times a second, and logic 0 ignores
the other logics' parameters bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from vehicle_runs import (
    BRAKE_START,
    GRAVITY,
    brake_run,
    failed_initialisation_messages,
    pressure_cycles,
    stopping_distance,
    uniform_road,
)

from roadmu.estimator.inputs import WHEELS

DEMAND = 150.0  # bar: far beyond any road's limit, so the ABS regulates all the way down


def initial_speed(mu: float) -> float:
    """[m/s] 30 km/h on ice, 60 km/h on other roads (stops of a few seconds)."""
    return (30.0 if mu < 0.2 else 60.0) / 3.6


def full_braking(fmu, mu: float, to_standstill: bool = False, step: float = 2e-3, **parameters) -> np.ndarray:
    """A pedal step to DEMAND on a road of ``mu``: 3 s of braking, or ``to_standstill`` (long enough for
    locked wheels of half the peak's friction)."""
    v0 = initial_speed(mu)
    stop_time = 1.0 + (2.0 * v0 / (mu * GRAVITY) if to_standstill else 3.0)
    return brake_run(
        fmu, p_demand=DEMAND, v0=v0, stop_time=stop_time, step=step, **uniform_road(mu), **parameters
    )


def regulated(result: np.ndarray) -> np.ndarray:
    """The samples where the ABS regulates: from 0.4 s after the pedal step until 3 m/s."""
    return (result["time"] > BRAKE_START + 0.4) & (result["vx_true"] > 3.0)


def cycle_frequency(result: np.ndarray, wheel: str) -> float:
    """Pressure cycles per second [Hz] of one wheel while the ABS regulates (a cycle: a fall and a rise
    of more than a tenth of the wheel's high pressure)."""
    window = regulated(result)
    pressure = result[f"p_{wheel}"][window]
    return pressure_cycles(pressure, min_amplitude=0.1 * np.percentile(pressure, 90)) / np.ptp(
        result["time"][window]
    )


@pytest.fixture(scope="module")
def locked_wheels(vehicle_fmu) -> dict[float, np.ndarray]:
    """Stops without ABS on ice and snow, with the peak-scaled Magic Formula: a locked wheel slides at
    54 % (ice) and 80 % (snow) of its peak."""
    return {
        mu: full_braking(vehicle_fmu, mu, to_standstill=True, tyre_model=1, abs_enabled=False)
        for mu in (0.1, 0.35)
    }


@pytest.mark.parametrize("logic", [0, 1, 2])
@pytest.mark.parametrize("mu", [0.1, 0.35])
def test_every_abs_logic_keeps_the_wheels_rolling_and_stops_shorter_than_locked_wheels(
    vehicle_fmu, locked_wheels, logic, mu
):
    locked = locked_wheels[mu]
    result = full_braking(vehicle_fmu, mu, to_standstill=True, tyre_model=1, abs_logic=logic)
    assert stopping_distance(result) < 0.95 * stopping_distance(locked)
    assert stopping_distance(result) < 1.3 * initial_speed(mu) ** 2 / (2 * mu * GRAVITY)
    window = regulated(result)
    assert np.mean(result["abs_active"][window]) > 0.95
    for wheel in WHEELS:
        slip = result[f"slip_{wheel}"][window]
        assert np.percentile(slip, 99) < 0.4, wheel  # abs_slip_dump 0.3 and the dump's overshoot
        assert np.mean(locked[f"slip_{wheel}"][regulated(locked)] > 0.99) > 0.9  # ... where locked ones slide


@pytest.mark.parametrize("target", [0.03, 0.05, 0.08])
@pytest.mark.parametrize(
    "tyre_model, mu",
    [(1, 0.1), (3, 0.1), (2, 0.35), (4, 0.35)],
    ids=["mf1-ice", "brush-ice", "burckhardt-snow", "tmsimple-snow"],
)
def test_the_slip_target_abs_holds_every_wheel_at_its_target(vehicle_fmu, target, tyre_model, mu):
    result = full_braking(vehicle_fmu, mu, tyre_model=tyre_model, abs_logic=1, abs_slip_target=target)
    window = regulated(result)
    for wheel in WHEELS:
        slip = result[f"slip_{wheel}"][window]
        assert slip.mean() == pytest.approx(target, abs=0.003), wheel
        assert target - 0.01 < np.percentile(slip, 1) and np.percentile(slip, 99) < target + 0.01, wheel
        # the pressure is the controller's, far below the driver's demand
        assert np.percentile(result[f"p_{wheel}"][window], 95) < 0.6 * DEMAND, wheel
    assert np.mean(result["abs_active"][window]) == 1.0


def test_a_slip_target_below_the_tyres_peak_leaves_the_roads_friction_unused(vehicle_fmu):
    # TMsimple on asphalt peaks at 13.7 % slip: held at 5 % the tyres transmit about 70 % of mu, held near
    # the peak nearly all of it, and VehicleDynamics' own cycle (through the peak) most of it
    decel = {}
    for name, parameters in {
        "target 5 %": {"abs_logic": 1, "abs_slip_target": 0.05},
        "target 13 %": {"abs_logic": 1, "abs_slip_target": 0.13},
        "cycle": {"abs_logic": 0},
    }.items():
        result = full_braking(vehicle_fmu, 0.9, tyre_model=4, **parameters)
        decel[name] = -np.mean(result["ax"][regulated(result)]) / GRAVITY
    assert decel["target 5 %"] < 0.75 * 0.9
    assert decel["target 13 %"] > 0.93 * 0.9
    assert decel["target 5 %"] < decel["cycle"] < decel["target 13 %"]


@pytest.mark.parametrize("tyre_model", [0, 4])
@pytest.mark.parametrize("mu", [0.1, 0.35, 0.9])
def test_the_slow_cycle_abs_cycles_two_to_four_times_a_second(vehicle_fmu, tyre_model, mu):
    result = full_braking(vehicle_fmu, mu, tyre_model=tyre_model, abs_logic=2)
    own = full_braking(vehicle_fmu, mu, tyre_model=tyre_model, abs_logic=0)
    window = regulated(result)
    for wheel in WHEELS:
        assert 2.0 <= cycle_frequency(result, wheel) <= 4.0, (wheel, cycle_frequency(result, wheel))
        assert cycle_frequency(result, wheel) < 0.75 * cycle_frequency(own, wheel), (
            wheel
        )  # fewer than logic 0's
        # deep: each dump falls to 40 % of its pressure or below
        pressure = result[f"p_{wheel}"][window]
        assert pressure.min() < 0.45 * np.percentile(pressure, 95), wheel
        if mu > 0.2:  # long intervals well below the peak, short ones past it
            slip = result[f"slip_{wheel}"][window]
            assert np.mean(slip < 0.1) > 0.45 and np.mean(slip > 0.2) < 0.25, wheel


def test_logic_0_ignores_the_other_logics_parameters_bit_for_bit(vehicle_fmu):
    common = {"tyre_model": 3, "noise_omega": 0.1, "noise_p": 0.3, "noise_seed": 11}
    plain = full_braking(vehicle_fmu, 0.35, step=1e-3, **common)
    other = full_braking(
        vehicle_fmu, 0.35, step=1e-3, abs_slip_target=0.12, abs_dump_floor=0.2, abs_reapply_time=0.6, **common
    )
    assert int(plain["abs_active"].sum()) > 1000
    for name in plain.dtype.names:
        np.testing.assert_array_equal(other[name], plain[name], err_msg=name)


@pytest.mark.parametrize(
    "name, value, logged",
    [
        ("abs_logic", 3, "parameter abs_logic = 3"),
        ("abs_logic", -1, "parameter abs_logic = -1"),
        ("abs_slip_target", 0.0, "parameter abs_slip_target = 0 is invalid: it must lie in [0.01, 0.3]"),
        ("abs_dump_floor", 1.0, "parameter abs_dump_floor = 1 is invalid"),
        ("abs_reapply_time", 0.0, "parameter abs_reapply_time = 0 is invalid"),
    ],
)
def test_an_impossible_abs_parameter_fails_initialisation_naming_it(
    vehicle_fmu, tmp_path, name, value, logged
):
    messages = failed_initialisation_messages(vehicle_fmu, tmp_path, name, value)
    assert any(logged in m for m in messages), messages
