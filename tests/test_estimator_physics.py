"""Input set 7's physics features against their closed forms on a synthetic stop: the wheel-spin
balance with the calibration's brake gains and wheel inertia, the load transfer of the measured
deceleration, and the secant slope; a heavier calibrated car or a stronger brake moves them as the
physics says."""

from __future__ import annotations

import numpy as np
import pytest
from estimator_traces import RADIUS, braking

from roadmu.estimator.calibration import PAPER_CAR
from roadmu.estimator.features import FEATURE_NAMES, FeatureParams, compute_features
from roadmu.estimator.physics import GRAVITY, SLOPE_SLIP_FLOOR

DECEL, SLIP, PRESSURE, MASS = 6.0, 0.05, 60.0, 2150.0
MU_USED, BRAKE_NORM, SLOPE = (FEATURE_NAMES.index(n) for n in ("mu_used", "brake_norm", "slip_slope"))


def _steady_features(params: FeatureParams, slip: float = SLIP) -> np.ndarray:
    """Features [4, 10] in the middle of a stop with constant deceleration, slip and pressure."""
    # The trace's slip steps to ``slip`` at t_brake; off the 10 ms sample grid, no sample sees it
    # before the pressure reaches the brake threshold (it would enter the free-rolling slip).
    trace = braking(
        t_brake=1.005, decel=DECEL, slip=slip, pressure_rate=1000.0, pressure_max=PRESSURE, mass=MASS
    )
    result = compute_features(trace.time, trace.vx, trace.omega, trace.pressure, trace.mass, params)
    k = np.searchsorted(trace.time, 2.0)  # 1 s into the stop: buffers hold steady samples only
    assert result.updated[k - 10 : k + 1].any()
    return result.features[k]


def _closed_form(car: dict, slip: float = SLIP) -> np.ndarray:
    """[4, 3] mu_used, brake_norm, slip_slope for the synthetic stop."""
    length, a, h = car["wheelbase"], car["cg_to_front"], car["cg_height"]
    ax = -DECEL
    loads = [MASS * (GRAVITY * (length - a) - ax * h) / (2 * length)] * 2
    loads += [MASS * (GRAVITY * a + ax * h) / (2 * length)] * 2
    domega = -DECEL * (1 - slip) / RADIUS  # the trace's wheels turn at vx (1 - slip) / RADIUS
    rows = []
    for i, load in enumerate(loads):
        gain = car["brake_gain_front"] if i < 2 else car["brake_gain_rear"]
        mu_used = (gain * PRESSURE + car["wheel_inertia"] * domega) / car["wheel_radius"] / load
        rows.append(
            (mu_used, gain * PRESSURE / car["wheel_radius"] / load, mu_used / max(slip, SLOPE_SLIP_FLOOR))
        )
    return np.array(rows)


def test_the_paper_cars_features_are_the_closed_form():
    features = _steady_features(FeatureParams())
    np.testing.assert_allclose(features[:, [MU_USED, BRAKE_NORM, SLOPE]], _closed_form(PAPER_CAR), rtol=1e-9)
    assert features[0, MU_USED] > features[2, MU_USED]  # the front brakes do more, on more load


@pytest.mark.parametrize(
    "change",
    [
        {"brake_gain_front": 40.0, "brake_gain_rear": 20.0},
        {"wheel_inertia": 3.0},
        {"cg_height": 0.9},
        {"wheelbase": 3.4, "cg_to_front": 1.9},
    ],
    ids=["gains", "inertia", "cg height", "wheelbase"],
)
def test_each_calibration_parameter_enters_as_the_physics_says(change):
    car = {**PAPER_CAR, **change}
    features = _steady_features(FeatureParams(**change))
    np.testing.assert_allclose(features[:, [MU_USED, BRAKE_NORM, SLOPE]], _closed_form(car), rtol=1e-9)


def test_a_small_slip_uses_the_slip_floor_and_the_paper_features_are_untouched():
    features = _steady_features(FeatureParams(), slip=0.005)
    np.testing.assert_allclose(features[:, SLOPE], features[:, MU_USED] / SLOPE_SLIP_FLOOR, rtol=1e-12)
    paper = _steady_features(FeatureParams(brake_gain_front=50.0, wheel_inertia=4.0), slip=0.005)
    np.testing.assert_array_equal(paper[:, :6], features[:, :6])  # sets 4-6 ignore the calibration
