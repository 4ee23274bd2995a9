"""Eq. 1-4 pre-processing: closed-form feature values, window logic, re-arming, step-size independence,
and compute_features as the same code the estimator runs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from estimator_traces import RADIUS, braking, cycles

from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from roadmu.estimator.features import (
    FEATURE_NAMES,
    V_STOP,
    FeatureExtractor,
    FeatureParams,
    compute_features,
)

V0, DVX, SLIP, MASS, P, DP = range(6)


def run(trace, params=None):
    return compute_features(trace.time, trace.vx, trace.omega, trace.pressure, trace.mass, params)


@pytest.mark.parametrize("step", [1e-3, 1e-2, 2e-2])
def test_constant_deceleration_gives_exactly_that_dvx(step):
    trace = braking(step=step, decel=6.0, slip=0.05, pressure_rate=1000.0, pressure_max=60.0)
    result = run(trace)
    rows = result.updated[:, 0]
    assert rows.sum() > 50
    # Once the buffer holds braking samples only (0.2 s after onset covers N = 10 samples of 20 ms).
    late = rows & (result.time > 1.25)
    np.testing.assert_allclose(result.features[late, 0, DVX], -6.0, rtol=0, atol=1e-9)
    # Above the slip-speed floor (0.5 m/s, reached at 4.25 s) the slip ratio is exact.
    above_floor = late & (result.time < 4.0)
    np.testing.assert_allclose(result.features[above_floor, :, SLIP], 0.05, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.features[late, :, MASS], 2150.0)
    # The pressure ramp ends at 1.06 s: after the buffer has passed it, P = 60 bar and dP = 0.
    np.testing.assert_allclose(result.features[late, :, P], 60.0, atol=1e-9)
    np.testing.assert_allclose(result.features[late, :, DP], 0.0, atol=1e-6)


def test_pressure_gradient_is_the_ramp_rate():
    trace = braking(step=1e-3, pressure_rate=100.0, pressure_max=150.0, decel=3.0)
    result = run(trace)
    rows = result.updated[:, 0] & (result.time > 1.2) & (result.time < 2.4)
    assert rows.sum() > 50
    np.testing.assert_allclose(result.features[rows, :, DP], 100.0, rtol=1e-9)
    # Mean pressure of the last N = 10 samples of a ramp: the value 4.5 sample periods ago.
    t = result.time[rows]
    sample_time = np.floor(t / 0.01 + 1e-6) * 0.01
    np.testing.assert_allclose(result.features[rows, 0, P], 100.0 * (sample_time - 1.0 - 0.045), atol=1e-9)


def test_features_only_inside_the_window_and_held_below_0p2_kmh():
    trace = braking(decel=2.0, v_start=10.0, duration=8.0)  # slow: 0.99 V0 is reached 50 ms after the onset
    result = run(trace)
    updated = result.updated[:, 0]
    first = result.time[updated][0]
    v0 = result.features[updated][0, 0, V0]
    assert v0 == pytest.approx(10.0 - 2.0 * 0.01)  # onset seen at the first 10 ms sample with p >= 2 bar
    assert trace.vx[np.searchsorted(trace.time, first)] < 0.99 * v0
    assert trace.vx[np.searchsorted(trace.time, first - 0.01)] >= 0.99 * v0 - 1e-9
    last = result.time[updated][-1]
    assert trace.vx[np.searchsorted(trace.time, last)] > V_STOP
    stopped = result.time > last
    assert stopped.sum() > 100  # the car stands still for a while
    np.testing.assert_array_equal(
        result.features[stopped],
        np.broadcast_to(result.features[updated][-1], result.features[stopped].shape),
    )
    assert result.braking[stopped].all()  # pressure is still applied at standstill


def test_rearms_for_the_next_braking_with_a_new_v0():
    trace = cycles()
    result = run(trace)
    updated = result.updated[:, 0]
    first = updated & (result.time < 2.0)
    second = updated & (result.time > 5.0)
    assert first.any() and second.any()
    assert result.features[first, 0, V0] == pytest.approx(20.0)
    assert result.features[second, 0, V0] == pytest.approx(25.0)
    np.testing.assert_allclose(
        result.features[second & (result.time > 5.2) & (result.time < 7.0), 0, DVX], -4.0, atol=1e-9
    )
    # Braking ends brake_release_time (0.3 s) after the release at 2 s and 7 s.
    assert not result.braking[(result.time > 2.31) & (result.time < 4.99)].any()
    assert result.braking[(result.time > 2.0) & (result.time < 2.29)].all()
    assert not result.braking[result.time > 7.31].any()


def test_short_pressure_dump_does_not_restart_the_braking():
    trace = braking(decel=5.0)
    dump = (trace.time >= 2.0) & (trace.time < 2.1)  # 100 ms ABS dump, shorter than the release time
    trace.pressure[dump] = 0.0
    result = run(trace)
    v0 = result.features[result.updated[:, 0], 0, V0]
    assert np.all(v0 == v0[0])
    assert result.braking[(result.time > 1.1) & (result.time < 4.0)].all()


def test_step_sizes_1_to_10_ms_give_the_same_features_at_the_same_sample_times():
    reference = None
    for step in (1e-3, 2e-3, 5e-3, 1e-2):
        trace = braking(step=step, decel=7.0, slip=0.08)
        result = run(trace)
        # Sample instants every 10 ms: compare the features just after each instant.
        on_grid = np.isclose((result.time / 0.01) % 1.0, 0.0, atol=1e-6) | np.isclose(
            (result.time / 0.01) % 1.0, 1.0, atol=1e-6
        )
        features = result.features[on_grid]
        if reference is None:
            reference = features
        else:
            np.testing.assert_allclose(features, reference, rtol=1e-9, atol=1e-9)


def test_20_ms_step_gives_the_same_gradients():
    fine = run(braking(step=1e-3, decel=7.0, slip=0.08))
    coarse = run(braking(step=2e-2, decel=7.0, slip=0.08))
    for result in (fine, coarse):
        late = result.updated[:, 0] & (result.time > 1.3)
        np.testing.assert_allclose(result.features[late, 0, DVX], -7.0, atol=1e-9)
        np.testing.assert_allclose(result.features[late & (result.time < 3.5), :, SLIP], 0.08, atol=1e-12)
    v0_fine = fine.features[fine.updated[:, 0]][0, 0, V0]
    v0_coarse = coarse.features[coarse.updated[:, 0]][0, 0, V0]
    assert abs(v0_fine - v0_coarse) <= 7.0 * 0.02  # onset seen up to one 20 ms step later


def test_slip_stays_finite_with_a_locked_wheel_near_standstill():
    trace = braking(decel=8.0)
    trace.omega[trace.time > 1.5, 0] = 0.0  # front-left locks
    result = run(trace, FeatureParams(estimate_min_speed=0.0))  # the paper's window, down to 0.2 km/h
    rows = result.updated[:, 0]
    slip = result.features[rows, 0, SLIP]
    assert np.all(np.isfinite(slip)) and slip.max() <= 1.0
    locked_fast = trace.vx[rows] > 1.0
    assert slip[locked_fast].max() == pytest.approx(1.0)
    # Below the 0.5 m/s floor the ratio shrinks with vx instead of dividing by almost zero.
    assert 0.0 < slip[-1] < 1.0


def test_features_are_held_below_the_estimate_min_speed():
    trace = braking(decel=8.0)
    for min_speed in (2.0, 4.0):
        result = run(trace, FeatureParams(estimate_min_speed=min_speed))
        refreshed = result.updated.any(axis=1)
        assert trace.vx[refreshed].min() > min_speed
        last = np.flatnonzero(refreshed)[-1]
        # held from the last refresh to the end, through the stop
        assert np.all(result.features[last:] == result.features[last])
        assert trace.vx[last + 1] <= min_speed + 8.0 * 0.01 + 1e-9


def test_buffer_length_changes_the_averaging_span():
    trace = braking(step=1e-3, pressure_rate=100.0, pressure_max=150.0, decel=3.0)
    short = run(trace, FeatureParams(buffer_length=4))
    long = run(trace, FeatureParams(buffer_length=20))
    rows = short.updated[:, 0] & long.updated[:, 0] & (short.time > 1.5) & (short.time < 2.4)
    # Mean of the last N ramp samples lags by (N - 1) / 2 sample periods.
    lag = short.features[rows, 0, P] - long.features[rows, 0, P]
    np.testing.assert_allclose(lag, 100.0 * 0.01 * (20 - 4) / 2, atol=1e-9)


def test_compute_features_is_the_estimators_front_end():
    trace = cycles(step=2e-3)
    result = run(trace)
    estimator = FrictionEstimator(EstimatorParams(input_set=6))  # set 7's physics features not computed
    n = estimator.n_features
    for k in range(len(trace.time)):
        estimator.step(*trace.row(k))
        np.testing.assert_array_equal(estimator.extractor.features[:, :n], result.features[k, :, :n])
        np.testing.assert_array_equal(estimator.extractor.features[:, n:], 0.0)
        np.testing.assert_array_equal(estimator.extractor.updated, result.updated[k])
    assert result.updated.any() and np.ptp(result.features[:, :, n:]) > 0.1  # compute_features has them


def test_extractor_state_restores_the_buffers():
    trace = braking()
    extractor = FeatureExtractor()
    ok = [True] * 4
    for k in range(1300):
        t, vx, omega, pressure, mass = trace.row(k)
        extractor.update(t, vx, omega, pressure, mass, ok)
    saved = extractor.get_state()
    twin = FeatureExtractor()
    twin.set_state(saved)
    for k in range(1300, 2000):
        t, vx, omega, pressure, mass = trace.row(k)
        extractor.update(t, vx, omega, pressure, mass, ok)
        twin.update(t, vx, omega, pressure, mass, ok)
        np.testing.assert_array_equal(extractor.features, twin.features)
    assert extractor.updated.any() or extractor.published.any()


def test_the_extractor_takes_numpy_inputs_and_a_reused_mask_as_it_takes_fresh_lists():
    # The estimator's input guard hands the extractor fresh lists; a direct caller may pass arrays
    # (whose + adds instead of joining), numpy booleans (which a state's JSON cannot hold), and one
    # usable-mask list it changes between samples.
    trace = cycles()
    fresh, arrays, reused = FeatureExtractor(), FeatureExtractor(), FeatureExtractor()
    mask = [True] * 4
    for k in range(3000):
        t, vx, omega, pressure, mass = trace.row(k)
        mask[k % 4] = k % 97 != 0  # an unusable sample now and then
        fresh.update(t, vx, omega, pressure, mass, list(mask))
        arrays.update(t, vx, np.array(omega), np.array(pressure), mass, list(np.array(mask)))
        reused.update(t, vx, omega, pressure, mass, mask)
        for other in (arrays, reused):
            np.testing.assert_array_equal(other.features, fresh.features)
            assert other.clean == fresh.clean
    assert fresh.published.any()
    assert json.dumps(arrays.get_state()) == json.dumps(reused.get_state()) == json.dumps(fresh.get_state())


def test_invalid_parameters_are_rejected():
    with pytest.raises(ValueError, match="buffer_length"):
        FeatureParams(buffer_length=1)
    with pytest.raises(ValueError, match="sample_time"):
        FeatureParams(sample_time=0.0)


def test_a_long_run_gives_one_feature_row_per_sample_and_wheel():
    # Its speed is measured by benchmarks/bench_training.py (dataset runs per second), not timed here.
    trace = braking(step=1e-3, duration=10.0)
    result = run(trace)
    assert result.features.shape == (len(trace.time), 4, len(FEATURE_NAMES))
    assert RADIUS == FeatureParams().wheel_radius


@pytest.mark.parametrize("step", [1e-3, 7e-3, 1e-2, 2e-2])
def test_gradients_are_divided_by_the_real_time_between_samples(step):
    """dVx and dP of a constant deceleration and a pressure ramp equal their closed-form rates at
    every communication step: a gradient divided by the nominal sample_time instead of the real
    elapsed time is off by the step's share (2x at 20 ms)."""
    trace = braking(step=step, decel=3.0, pressure_rate=100.0, pressure_max=150.0)
    result = run(trace)
    rows = result.updated[:, 0] & (result.time > 1.25) & (result.time < 2.4)
    assert rows.sum() >= 40
    exact = abs(round(0.01 / step) * step - 0.01) < 1e-12 or abs(round(step / 0.01) * 0.01 - step) < 1e-12
    # Steps that do not divide the 10 ms sample time give uneven sample spacing; the buffer mean of
    # the gradients then matches the rate only to the share of one step in the buffer's span.
    tolerance = 1e-9 if exact else 0.1
    np.testing.assert_allclose(result.features[rows, :, DP], 100.0, rtol=tolerance)
    np.testing.assert_allclose(result.features[rows, 0, DVX], -3.0, rtol=tolerance)
