"""Bad inputs never crash the estimator nor put NaN/Inf on an output; they raise a warning, flag the
affected wheels, hold their estimates, and the estimator recovers when the inputs are sane again."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import run_fresh
from estimator_traces import braking

from roadmu.estimator import inputs
from roadmu.estimator.estimator import FrictionEstimator

FAULT_START, FAULT_END = 2.0, 2.3  # s, inside the braking window of the trace
ALL = (0, 1, 2, 3)


def drive(corrupt, wheels_hit, code_bit, trace=None):
    """Run a braking with ``corrupt(t, vx, omega, pressure, mass)`` applied during the fault window."""
    trace = trace or braking(decel=5.0, duration=5.0)
    estimator = FrictionEstimator()
    clean = FrictionEstimator()  # the same trace without the fault
    before = during = after = None
    codes = set()
    for k in range(len(trace.time)):
        t, vx, omega, pressure, mass = trace.row(k)
        if FAULT_START <= t < FAULT_END:
            vx, omega, pressure, mass = corrupt(t, vx, omega, pressure, mass)
        clean.step(*trace.row(k))
        code = estimator.step(t, vx, omega, pressure, mass)
        outputs = np.concatenate([estimator.mu_hat, estimator.valid, estimator.road_class])
        assert np.all(np.isfinite(outputs)), f"non-finite output at t = {t}"
        if FAULT_START <= t < FAULT_END:
            codes.add(code)
        if t == pytest.approx(FAULT_START - 0.001):
            before = (estimator.mu_hat.copy(), estimator.valid.copy())
        if t == pytest.approx(FAULT_END - 0.001):
            during = (estimator.mu_hat.copy(), estimator.valid.copy())
        if t == pytest.approx(FAULT_END + 0.2):
            after = (estimator.mu_hat.copy(), estimator.valid.copy(), code)
            clean_mu = clean.mu_hat.copy()
    assert all(c & code_bit for c in codes), f"fault bit {code_bit} not raised: {codes}"
    assert before[1].all()
    hit = list(wheels_hit)
    spared = [w for w in ALL if w not in wheels_hit]
    assert not during[1][hit].any(), "affected wheels must be flagged not valid"
    assert during[1][spared].all(), "unaffected wheels stay valid"
    np.testing.assert_array_equal(during[0][hit], before[0][hit])  # held
    mu, valid, code = after
    assert code == 0 and valid.all(), "recovered 0.2 s after the fault"
    # Once the buffers hold only sane samples again, the estimate is that of the run without the fault.
    np.testing.assert_allclose(mu, clean_mu, rtol=1e-12)
    messages = estimator.pop_messages()
    assert messages[0][0] == "warning" and inputs.describe_faults(code_bit) in messages[0][1]
    assert messages[-1][0] == "info" and "plausible again" in messages[-1][1]
    return messages


def replace_wheel(values, index, value):
    values = list(values)
    values[index] = value
    return values


def test_nan_speed():
    drive(lambda t, vx, w, p, m: (math.nan, w, p, m), ALL, inputs.NONFINITE)


def test_infinite_wheel_speed():
    messages = drive(lambda t, vx, w, p, m: (vx, replace_wheel(w, 1, math.inf), p, m), [1], inputs.NONFINITE)
    assert "omega_fr" in messages[0][1]


def test_nan_pressure():
    drive(lambda t, vx, w, p, m: (vx, w, replace_wheel(p, 2, math.nan), m), [2], inputs.NONFINITE)


def test_negative_speed():
    drive(lambda t, vx, w, p, m: (-5.0, w, p, m), ALL, inputs.NEGATIVE_SPEED)


def test_negative_pressure():
    drive(lambda t, vx, w, p, m: (vx, w, replace_wheel(p, 3, -40.0), m), [3], inputs.NEGATIVE_PRESSURE)


def test_absurd_pressure():
    drive(lambda t, vx, w, p, m: (vx, w, replace_wheel(p, 0, 5000.0), m), [0], inputs.ABSURD_PRESSURE)


@pytest.mark.parametrize("mass", [0.0, -2150.0])
def test_zero_or_negative_mass(mass):
    drive(lambda t, vx, w, p, m: (vx, w, p, mass), ALL, inputs.BAD_MASS)


def test_small_noise_around_zero_is_not_a_fault():
    estimator = FrictionEstimator()
    for k in range(200):
        assert estimator.step(k * 1e-3, -0.05, [-0.1] * 4, [-0.5] * 4, 2150.0) == 0


def test_wheel_speed_stuck_at_zero_while_the_car_moves():
    trace = braking(decel=5.0, duration=5.0)
    trace.omega[trace.time < 2.6, 1] = 0.0  # the FR sensor reads zero from the start until 2.6 s
    estimator = FrictionEstimator()
    flagged_at = None
    for k in range(len(trace.time)):
        t, *signals = trace.row(k)
        code = estimator.step(t, *signals)
        assert np.all(np.isfinite(estimator.mu_hat))
        if code & inputs.STUCK_WHEEL and flagged_at is None:
            flagged_at = t
        if t == pytest.approx(2.5):
            assert code & inputs.STUCK_WHEEL  # still latched while braking with the sensor at zero
            assert list(estimator.valid) == [True, False, True, True]
            assert estimator.mu_hat[1] == 0.9 and estimator.road_class[1] == 0  # never estimated
        if t == pytest.approx(3.0):
            assert code == 0 and estimator.valid.all()
    assert flagged_at == pytest.approx(0.2)  # after stuck_time of cruising at 20 m/s
    assert estimator.pop_messages()[0][0] == "warning"


def test_locked_wheel_under_pressure_is_not_a_stuck_sensor():
    trace = braking(decel=5.0, duration=5.0)
    trace.omega[trace.time > 1.5, 0] = 0.0  # locks while braked
    estimator = FrictionEstimator()
    codes = [estimator.step(*trace.row(k)) for k in range(len(trace.time))]
    assert not any(c & inputs.STUCK_WHEEL for c in codes)


def test_fmu_logs_a_warning_and_keeps_outputs_finite(fmu_dir, tmp_path):
    trace = braking(decel=5.0, duration=4.0).structured()
    corrupt = (trace["time"] >= 2.0) & (trace["time"] < 2.2)
    trace["vx"][corrupt] = np.nan
    trace["p_rl"][corrupt] = -1e9
    np.save(tmp_path / "trace.npy", trace)
    result = run_fresh(
        f"""
        import json
        import numpy as np
        from roadmu.evaluation.replay import run_fmu
        trace = np.load({str(tmp_path / "trace.npy")!r})
        result, messages = run_fmu({str(fmu_dir / "FrictionEstimator.fmu")!r}, trace)
        reals = [n for n in result.dtype.names if result[n].dtype == float]
        print(json.dumps({{
            "finite": bool(all(np.isfinite(result[n]).all() for n in reals)),
            "messages": [[m.status, m.category, m.message] for m in messages],
            "fault_codes": sorted(set(int(c) for c in result["input_fault_code"])),
            "valid_during": bool(result["mu_valid_fl"][(result["time"] > 2.05) & (result["time"] < 2.2)].any()),
            "valid_after": bool(result["mu_valid_fl"][result["time"] > 2.5].all()),
        }}))
        """
    )
    assert result["finite"]
    assert result["fault_codes"] == [0, inputs.NONFINITE | inputs.NEGATIVE_PRESSURE]
    status, category, message = result["messages"][0]
    assert status == 1 and category == "logStatusWarning"  # fmi2Warning
    assert "non-finite input" in message and "p_rl" in message
    assert not result["valid_during"] and result["valid_after"]
