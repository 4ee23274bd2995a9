"""VehicleDynamics' sensor behaviour beyond noise, on the built FMU: wheel speeds quantised to
omega_resolution, measured signals sampled and held at sensor_period; both off by default and
neither touching the vehicle's motion or the true signals."""

from __future__ import annotations

import numpy as np
import pytest
from vehicle_runs import brake_run, failed_initialisation_messages, uniform_road

from roadmu.estimator.inputs import WHEELS

MEASURED = ["vx", *(f"omega_{w}" for w in WHEELS), *(f"p_{w}" for w in WHEELS)]
TRUE = ["vx_true", "x", "ax", *(f"slip_{w}" for w in WHEELS)]
NOISE = {"noise_vx": 0.05, "noise_omega": 0.1, "noise_p": 0.3, "noise_seed": 5}


def braking(fmu, step: float = 1e-3, **parameters) -> np.ndarray:
    """An ABS stop on snow with the catalogue's sensor noise."""
    return brake_run(fmu, v0=20.0, stop_time=2.5, step=step, **uniform_road(0.35), **NOISE, **parameters)


@pytest.fixture(scope="module")
def plain(vehicle_fmu) -> np.ndarray:
    return braking(vehicle_fmu)


def test_wheel_speeds_read_the_nearest_multiple_of_the_resolution(vehicle_fmu, plain):
    resolution = 0.5  # rad/s
    quantised = braking(vehicle_fmu, omega_resolution=resolution)
    for wheel in WHEELS:
        steps = quantised[f"omega_{wheel}"] / resolution
        np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
        error = quantised[f"omega_{wheel}"] - plain[f"omega_{wheel}"]
        assert np.abs(error).max() <= resolution / 2 + 1e-9
        assert np.abs(error).max() > 0.4 * resolution  # the step shows
        assert len(np.unique(quantised[f"omega_{wheel}"])) < 0.2 * len(np.unique(plain[f"omega_{wheel}"]))
    for name in ["vx", *(f"p_{w}" for w in WHEELS), *TRUE]:  # only the wheel speeds are quantised
        np.testing.assert_array_equal(quantised[name], plain[name], err_msg=name)


@pytest.mark.parametrize("step", [1e-3, 0.01])
def test_measured_signals_are_sampled_and_held_at_the_bus_period(vehicle_fmu, plain, step):
    period = 0.02  # s
    held = braking(vehicle_fmu, step=step, sensor_period=period)
    fresh = plain if step == 1e-3 else braking(vehicle_fmu, step=step)
    time = held["time"]
    sample = np.isclose((time + 1e-9) % period, 0.0, atol=1e-6)  # the communication points at k * period
    for name in MEASURED:
        # at the sample points the fresh measurement, in between the last sample
        np.testing.assert_array_equal(held[name][sample], fresh[name][sample], err_msg=name)
        last = np.maximum.accumulate(np.where(sample, np.arange(time.size), 0))
        np.testing.assert_array_equal(held[name], fresh[name][last], err_msg=name)
    assert np.count_nonzero(np.diff(held["omega_fl"])) <= time[-1] / period + 1
    for name in TRUE:
        np.testing.assert_array_equal(held[name], fresh[name], err_msg=name)


def test_a_period_off_the_communication_grid_takes_each_sample_at_the_next_point(vehicle_fmu, plain):
    held = braking(vehicle_fmu, sensor_period=0.0125)  # 12.5 ms over 1 ms steps
    changes = np.flatnonzero(np.diff(held["vx"])) + 1
    times = held["time"][changes]
    # samples at 13, 25, 38, 50, ... ms: the first communication point at or after k * 12.5 ms
    expected = np.ceil(np.arange(1, 12) * 12.5 - 1e-6) * 1e-3
    np.testing.assert_allclose(times[:11], expected, atol=1e-9)
    np.testing.assert_array_equal(held["vx"][changes], plain["vx"][changes])


@pytest.mark.parametrize(
    "name, value, logged",
    [
        ("omega_resolution", -0.1, "parameter omega_resolution = -0.1 is invalid"),
        ("sensor_period", 2.0, "parameter sensor_period = 2 is invalid: it must lie in [0, 1]"),
    ],
)
def test_an_impossible_sensor_parameter_fails_initialisation_naming_it(
    vehicle_fmu, tmp_path, name, value, logged
):
    messages = failed_initialisation_messages(vehicle_fmu, tmp_path, name, value)
    assert any(logged in m for m in messages), messages
