"""Input set 7's rolling-radius adaptation (free_rolling.py): a tyre whose rolling radius differs from
the calibration by e shows the free-rolling slip e / (1 + e); set 7's ``slip_adapted`` subtracts it, so
the braking slip it reports is the tyre's own. Accelerating, slow or braking samples do not adapt."""

from __future__ import annotations

import numpy as np
import pytest
from estimator_traces import RADIUS, braking

from roadmu.estimator import free_rolling
from roadmu.estimator.features import FEATURE_NAMES, FeatureExtractor, FeatureParams, compute_features

SLIP, ADAPTED, SLOPE, MU_USED = (
    FEATURE_NAMES.index(n) for n in ("slip", "slip_adapted", "slip_slope", "mu_used")
)
RADIUS_ERRORS = np.array([0.015, -0.012, 0.02, 0.0])  # per wheel: the true rolling radius is R (1 + e)
BRAKE_SLIP = 0.04


def _with_radius_errors(trace, errors=RADIUS_ERRORS):
    """The trace's wheels with rolling radii R (1 + e): they turn 1 / (1 + e) as fast."""
    trace.omega = trace.omega / (1.0 + errors)
    return trace


def _features_during_braking(trace) -> np.ndarray:
    result = compute_features(trace.time, trace.vx, trace.omega, trace.pressure, trace.mass, FeatureParams())
    k = np.searchsorted(trace.time, trace.time[-1] - 1.5)  # well into the stop
    assert result.updated[k - 10 : k + 1].any(axis=0).all()
    return result.features[k]


def test_the_adapted_slip_is_the_tyres_own_slip_for_any_rolling_radius():
    # Cruise 2.5 s (more than the 2 s of the running mean), then brake at a constant tyre slip. The
    # wheel turns at vx (1 - s) / (R (1 + e)): its raw slip is 1 - (1 - s) / (1 + e).
    # t_brake off the sample grid: no sample sees the braking slip before the pressure does.
    trace = _with_radius_errors(
        braking(t_brake=2.505, duration=7.0, slip=BRAKE_SLIP, v_start=25.0, decel=5.0)
    )
    features = _features_during_braking(trace)
    raw = 1.0 - (1.0 - BRAKE_SLIP) / (1.0 + RADIUS_ERRORS)
    np.testing.assert_allclose(features[:, SLIP], raw, atol=1e-9)
    free = RADIUS_ERRORS / (1.0 + RADIUS_ERRORS)
    np.testing.assert_allclose(features[:, ADAPTED], raw - free, atol=1e-9)
    # Within 1e-3 of the tyre's own slip (the remainder is the (1 + e) scaling of the slip, e * s).
    np.testing.assert_allclose(features[:, ADAPTED], BRAKE_SLIP, atol=1e-3)
    # The secant slope uses the adapted slip.
    np.testing.assert_allclose(features[:, SLOPE], features[:, MU_USED] / features[:, ADAPTED], rtol=1e-12)


def test_without_free_rolling_before_the_brake_nothing_is_subtracted():
    trace = _with_radius_errors(
        braking(t_brake=0.005, duration=4.0, slip=BRAKE_SLIP, v_start=20.0, decel=5.0)
    )
    features = _features_during_braking(trace)
    np.testing.assert_array_equal(features[:, ADAPTED], features[:, SLIP])


def _cruise(vx: np.ndarray, step: float = 0.01):
    time = np.arange(vx.size) * step
    omega = np.repeat((vx / RADIUS)[:, None], 4, axis=1) / (1.0 + RADIUS_ERRORS)
    return time, vx, omega


@pytest.mark.parametrize(
    ("speeds", "adapts"),
    [
        (np.full(300, 20.0), True),
        (np.full(300, free_rolling.MIN_SPEED * 0.9), False),  # too slow: the wheel-speed resolution
        (10.0 + 0.02 * np.arange(300), False),  # accelerating at 2 m/s2: drive slip
        (20.0 - 0.02 * np.arange(300), False),  # decelerating at 2 m/s2 (engine braking, drag)
    ],
    ids=["cruise", "slow", "accelerating", "decelerating"],
)
def test_only_a_car_rolling_free_adapts(speeds, adapts):
    extractor = FeatureExtractor(FeatureParams())
    for t, v, w in zip(*_cruise(speeds), strict=True):
        extractor.update(float(t), float(v), w.tolist(), [0.0] * 4, 2000.0, [True] * 4)
    if adapts:
        np.testing.assert_allclose(extractor.slip_offset, RADIUS_ERRORS / (1.0 + RADIUS_ERRORS), atol=1e-12)
        assert extractor.offset_count == [free_rolling.samples(0.01)] * 4
    else:
        assert extractor.slip_offset == [0.0] * 4


def test_a_wheel_without_a_clean_buffer_does_not_adapt():
    extractor = FeatureExtractor(FeatureParams())
    for t, v, w in zip(*_cruise(np.full(100, 20.0)), strict=True):
        extractor.update(float(t), float(v), w.tolist(), [0.0] * 4, 2000.0, [True, True, True, False])
    # Every sample once the wheel's buffer is clean: from the 11th (buffer_length 10) on.
    assert extractor.offset_count[:3] == [90] * 3
    assert extractor.offset_count[3] == 0 and extractor.slip_offset[3] == 0.0


def test_the_paper_sets_track_no_free_rolling_slip():
    extractor = FeatureExtractor(FeatureParams(), physics_features=False)
    for t, v, w in zip(*_cruise(np.full(100, 20.0)), strict=True):
        extractor.update(float(t), float(v), w.tolist(), [0.0] * 4, 2000.0, [True] * 4)
    assert extractor.slip_offset == [0.0] * 4
