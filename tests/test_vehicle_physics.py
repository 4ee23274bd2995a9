"""VehicleDynamics.fmu against closed-form limits of braking physics."""

from __future__ import annotations

import numpy as np
import pytest
from vehicle_runs import BRAKE_START, GRAVITY, brake_run, pressure_cycles, stopping_distance, uniform_road

V0 = 80 / 3.6
WHEELS = ("fl", "fr", "rl", "rr")


@pytest.mark.parametrize("mu", [0.9, 0.35, 0.1])
def test_abs_stopping_distance_is_close_to_the_friction_limit(vehicle_fmu, mu):
    result = brake_run(vehicle_fmu, v0=V0, stop_time=35.0, abs_enabled=True, **uniform_road(mu))
    ideal = V0**2 / (2 * mu * GRAVITY)
    distance = stopping_distance(result)
    # Never shorter than physics allows (small slack for the load-transfer transient), at most 15 % longer.
    assert 0.98 * ideal < distance < 1.15 * ideal, f"mu {mu}: {distance:.1f} m vs ideal {ideal:.1f} m"


@pytest.mark.parametrize("mu", [0.35, 0.1])
def test_abs_bounds_slip_and_cycles_pressure_on_low_mu(vehicle_fmu, mu):
    result = brake_run(vehicle_fmu, v0=V0, stop_time=8.0, abs_enabled=True, **uniform_road(mu))
    regulating = (result["time"] > BRAKE_START + 0.5) & (result["vx_true"] > 3.0)
    seconds = regulating.sum() * 1e-3
    for wheel in WHEELS:
        assert result[f"slip_{wheel}"][regulating].max() < 0.45, wheel
        cycles = pressure_cycles(result[f"p_{wheel}"][regulating])
        assert cycles / seconds >= 2.0, f"{wheel}: {cycles} pressure cycles in {seconds:.1f} s"
    assert result["abs_active"][regulating].mean() > 0.9


def test_without_abs_the_wheels_lock_on_ice(vehicle_fmu):
    result = brake_run(vehicle_fmu, v0=V0, stop_time=3.0, abs_enabled=False, **uniform_road(0.1))
    late = result["time"] > BRAKE_START + 0.5
    for wheel in WHEELS:
        assert np.all(result[f"omega_{wheel}"][late] == 0.0), f"{wheel} is not locked"
        assert np.all(result[f"slip_{wheel}"][late] == pytest.approx(1.0)), wheel
    # Locked wheels slide at the ice curve's value at slip 1 (B=4, C=2, E=1: sin(2 atan(atan 4))), plus drag.
    sliding = 0.1 * np.sin(2 * np.arctan(np.arctan(4.0)))
    expected = sliding * GRAVITY + 0.39 * result["vx_true"][late] ** 2 / 2150.0
    assert -result["ax"][late] == pytest.approx(expected, rel=0.01)


def test_split_mu_yaws_towards_the_high_friction_side(vehicle_fmu):
    result = brake_run(
        vehicle_fmu,
        v0=25 / 3.6,
        stop_time=3.0,
        abs_enabled=True,
        mu_left=0.9,
        mu_right=0.1,
        mu_left_after=0.9,
        mu_right_after=0.1,
    )
    braking = (result["time"] > BRAKE_START + 0.2) & (result["vx_true"] > 1.0)
    assert result["slip_fl"][braking].mean() != pytest.approx(result["slip_fr"][braking].mean(), abs=0.02)
    assert (
        result["p_fl"][braking].mean() > 3 * result["p_fr"][braking].mean()
    )  # ABS lets the left brake harder
    assert result["yaw_rate"][braking].mean() > 0.0  # counter-clockwise: towards the left, high-mu side
    assert result["y"][-1] > 0.0


def test_front_wheels_meet_a_friction_jump_before_the_rear(vehicle_fmu):
    x_jump = 20.0
    result = brake_run(
        vehicle_fmu,
        v0=60 / 3.6,
        stop_time=4.0,
        abs_enabled=True,
        mu_left=0.9,
        mu_right=0.9,
        mu_left_after=0.1,
        mu_right_after=0.1,
        x_jump=x_jump,
    )
    time = result["time"]
    first = {w: time[np.argmax(result[f"mu_{w}"] < 0.5)] for w in WHEELS}
    assert first["fl"] == first["fr"] and first["rl"] == first["rr"]
    assert first["fl"] < first["rl"]
    # The gap is the wheelbase travelled at the current speed.
    i = np.searchsorted(time, first["fl"])
    expected_gap = 2.874 / result["vx_true"][i]
    assert first["rl"] - first["fl"] == pytest.approx(expected_gap, rel=0.1)
    # Front wheels cross x_jump: their position is the CG's plus the CG-to-front distance.
    assert result["x"][i] + 1.38 == pytest.approx(x_jump, abs=0.05)


def test_coasting_decelerates_only_by_drag_and_rolling_resistance(vehicle_fmu):
    result = brake_run(vehicle_fmu, p_demand=0.0, v0=V0, stop_time=2.0, abs_enabled=True)
    vx = result["vx_true"]
    mass, drag_area, rolling = 2150.0, 0.39, 0.012
    expected = (drag_area * V0**2 + rolling * mass * GRAVITY) / mass
    measured = (vx[0] - vx[-1]) / result["time"][-1]
    assert measured == pytest.approx(expected, rel=0.05)
    assert np.abs(result["yaw_rate"]).max() < 1e-9 and np.abs(result["y"]).max() < 1e-9
    for wheel in WHEELS:
        assert np.abs(result[f"slip_{wheel}"]).max() < 0.01


def test_load_transfer_puts_more_brake_pressure_on_the_front_limit(vehicle_fmu):
    # On asphalt with ABS, the front wheel (more load) carries more braking torque than the rear.
    result = brake_run(vehicle_fmu, v0=V0, stop_time=2.5, abs_enabled=True, **uniform_road(0.9))
    braking = (result["time"] > BRAKE_START + 0.5) & (result["vx_true"] > 3.0)
    front_torque = 24.0 * result["p_fl"][braking].mean()
    rear_torque = 11.0 * result["p_rl"][braking].mean()
    assert front_torque > 1.3 * rear_torque


def test_throttle_accelerates_within_the_power_limit(vehicle_fmu):
    import fmpy

    signals = np.array([(0.0, 1.0), (10.0, 1.0)], dtype=[("time", float), ("throttle", float)])
    result = fmpy.simulate_fmu(
        str(vehicle_fmu), stop_time=3.0, output_interval=1e-3, input=signals, start_values={"v0": 20.0}
    )
    power = 2150.0 * result["ax"] * result["vx_true"]
    assert result["vx_true"][-1] > 23.0
    assert power.max() < 150e3 * 1.01


@pytest.mark.parametrize("step", [1e-4, 1e-3, 5e-3, 2e-2])
def test_any_communication_step_gives_the_same_stop(vehicle_fmu, step):
    reference = stopping_distance(brake_run(vehicle_fmu, v0=V0, stop_time=5.0, **uniform_road(0.9)))
    result = brake_run(vehicle_fmu, v0=V0, stop_time=5.0, step=step, **uniform_road(0.9))
    assert np.all(np.isfinite(result["vx"]))
    # ABS decisions are taken on internal sub-steps, so only sampling of the stop differs.
    assert stopping_distance(result) == pytest.approx(reference, abs=max(0.5, 22.3 * step))
