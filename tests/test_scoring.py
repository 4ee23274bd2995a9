"""Which samples are scored and how: braking windows, every window sample, time to band and to
follow, eq. 6 pooled over runs, and replay scoring traces exactly like evaluate (numpy only)."""

from __future__ import annotations

import numpy as np
import pytest

from roadmu.estimator.features import FeatureParams
from roadmu.evaluation import replay
from roadmu.evaluation.metrics import Score, correlation
from roadmu.evaluation.scoring import (
    BRAKE_PRESSURE_MIN,
    WHEELS,
    RunTrace,
    find_brakings,
    pooled_correlation,
    score_run,
)

STEP = 0.01  # s


def braking_run(
    mu: float | np.ndarray,
    estimate: np.ndarray | float,
    duration: float = 6.0,
    onset: float = 1.0,
    v0: float = 15.0,
    decel: float = 5.0,
    valid=None,
) -> RunTrace:
    """Cruise at v0, brake from ``onset`` at ``decel`` to standstill (with speed noise once stopped)."""
    time = np.arange(0.0, duration, STEP)
    vx = np.where(time < onset, v0, np.maximum(v0 - decel * (time - onset), 0.0))
    vx = vx + np.where(vx == 0.0, 0.1 * (np.arange(time.size) % 2), 0.0)  # a stopped car's noisy speed
    pressure = np.where(time >= onset, 40.0, 0.0)
    full = np.broadcast_to
    return RunTrace(
        time=time,
        vx=vx,
        pressure={w: pressure for w in WHEELS},
        truth={w: np.array(full(mu, time.shape), dtype=float) for w in WHEELS},
        estimate={w: np.array(full(estimate, time.shape), dtype=float) for w in WHEELS},
        valid=None if valid is None else {w: full(valid, time.shape) for w in WHEELS},
    )


def test_window_runs_from_below_99_percent_of_v0_to_standstill_and_noise_cannot_reopen_it():
    trace = braking_run(0.9, 0.9)
    (braking,) = find_brakings(trace.time, trace.vx, trace.pressure)
    assert braking.onset == pytest.approx(1.0)
    assert braking.v0 == pytest.approx(15.0)
    t = trace.time[braking.window]
    assert t[0] == pytest.approx(1.04)  # first sample below 0.99 V0 = 14.85 m/s (14.85 at 1.03 s)
    stop = 1.0 + (15.0 - 0.2 / 3.6) / 5.0
    assert t[-1] == pytest.approx(stop, abs=STEP)
    assert not braking.window[trace.time > stop + STEP].any()  # the 0.1 m/s noise after the stop


def test_abs_dumps_do_not_split_a_braking_but_a_release_does():
    trace = braking_run(0.9, 0.9)
    pressure = np.array(trace.pressure["fl"])
    pressure[(trace.time > 2.0) & (trace.time < 2.2)] = 0.0  # a 0.2 s dump on every wheel
    pressure[(trace.time > 3.0) & (trace.time < 3.5)] = 0.0  # a 0.5 s release
    brakings = find_brakings(trace.time, trace.vx, {w: pressure for w in WHEELS})
    assert [round(b.onset, 2) for b in brakings] == [1.0, 3.5]
    assert not brakings[0].window[(trace.time > 2.0) & (trace.time < 2.2)].any()  # brake not applied


def test_every_window_sample_is_scored_whatever_the_valid_flag_says():
    time = np.arange(0.0, 6.0, STEP)
    estimate = np.where(time < 1.5, 0.5, 0.9)  # out of the asphalt band for 0.5 s after the onset
    valid = time >= 1.5  # ... while the estimator says its estimate is not valid yet
    score = score_run(braking_run(0.9, estimate, valid=valid))
    window = find_brakings(time, braking_run(0.9, 0.9).vx, braking_run(0.9, 0.9).pressure)[0].window
    expected = Score.of(estimate[window], np.full(window.sum(), 0.9))
    assert score.overall.samples == 4 * window.sum()
    assert score.wheels["fl"].score.outlier_share == pytest.approx(expected.outlier_share)
    assert score.wheels["fl"].valid_score.outlier_share == 0.0
    assert score.wheels["fl"].coverage == pytest.approx(np.mean(valid[window]))
    assert score.wheels["fl"].time_to_band == pytest.approx(0.5)
    assert score.wheels["fl"].correlation is None  # a constant truth


def test_time_to_follow_a_change_of_road_during_braking():
    time = np.arange(0.0, 6.0, STEP)
    truth = np.where(time < 2.0, 0.9, 0.1)
    estimate = np.where(time < 2.3, 0.9, 0.1)
    score = score_run(braking_run(truth, estimate))
    wheel = score.wheels["rr"]
    assert wheel.follows == 1
    assert wheel.time_to_follow == pytest.approx(0.3)
    late_estimate = estimate.copy()
    late_estimate[(time > 2.5) & (time < 2.6)] = 0.3  # a late excursion: in band first, settled later
    late = score_run(braking_run(truth, late_estimate)).wheels["rr"]
    assert late.first_follow == pytest.approx(0.3) and late.time_to_follow == pytest.approx(0.6)
    assert list(score.by_surface) == ["ice", "asphalt"]  # lowest true mu first
    assert score.by_surface["ice"].outlier_share > 0 and score.by_surface["asphalt"].outlier_share == 0
    plain = braking_run(0.9, 0.9)
    window = find_brakings(time, plain.vx, plain.pressure)[0].window
    assert wheel.correlation == pytest.approx(correlation(truth[window], estimate[window]))


def test_eq_6_is_pooled_over_the_scored_samples_of_several_runs():
    rng = np.random.default_rng(3)
    runs = [
        score_run(braking_run(mu, mu + rng.normal(0, 0.05, 600), duration=6.0, decel=d))
        for mu, d in ((0.1, 1.0), (0.35, 3.0), (0.9, 8.0))
    ]
    assert all(run.wheels["fl"].correlation is None for run in runs)  # each alone: a constant truth
    pooled = pooled_correlation(runs)
    truth = np.concatenate([r.samples["fl"][0] for r in runs])
    estimate = np.concatenate([r.samples["fl"][1] for r in runs])
    coefficient, samples = pooled["fl"]
    assert samples == truth.size == sum(r.overall.samples for r in runs) // 4
    assert coefficient == pytest.approx(np.corrcoef(truth, estimate)[0, 1], rel=1e-12)
    assert pooled_correlation(runs[:1])["fl"][0] is None


def test_replay_scores_a_trace_with_ground_truth_like_evaluate():
    run = braking_run(0.35, 0.3, valid=True)
    names = ["time", "vx", *(f"p_{w}" for w in WHEELS), *(f"mu_{w}" for w in WHEELS)]
    trace = np.zeros(run.time.size, dtype=[(n, float) for n in names])
    trace["time"], trace["vx"] = run.time, run.vx
    for w in WHEELS:
        trace[f"p_{w}"], trace[f"mu_{w}"] = run.pressure[w], run.truth[w]
    outputs = [(f"mu_hat_{w}", float) for w in WHEELS] + [(f"mu_valid_{w}", bool) for w in WHEELS]
    result = np.zeros(run.time.size - 1, dtype=outputs + [("braking", bool)])
    for w in WHEELS:
        result[f"mu_hat_{w}"] = run.estimate[w][1:]
        result[f"mu_valid_{w}"] = True
    result["braking"] = run.pressure["fl"][1:] > 0
    summary = replay.summarise(trace, result)
    expected = score_run(
        RunTrace(
            run.time[1:],
            run.vx[1:],
            {w: v[1:] for w, v in run.pressure.items()},
            {w: v[1:] for w, v in run.truth.items()},
            {w: v[1:] for w, v in run.estimate.items()},
        )
    )
    assert summary.score is not None
    assert summary.score.overall == expected.overall
    text = replay.format_summary(summary)
    assert "paper metrics" in text and "time to band" in text and "eq. 6 correlation" in text


@pytest.mark.parametrize("gap, brakings", [(0.29, 1), (0.31, 2)])
def test_the_release_gap_is_0p3_s_a_shorter_dump_keeps_the_braking_a_longer_release_splits_it(gap, brakings):
    trace = braking_run(0.9, 0.9)
    pressure = np.array(trace.pressure["fl"])
    last_applied = int(round(2.0 / STEP))  # pressure applied at 2.00 s, released until 2.00 s + gap
    pressure[last_applied + 1 : last_applied + int(round(gap / STEP))] = 0.0
    found = find_brakings(trace.time, trace.vx, {w: pressure for w in WHEELS})
    assert len(found) == brakings
    if brakings == 2:
        assert found[1].onset == pytest.approx(2.0 + gap)


def test_the_exams_braking_onset_is_the_estimators_default_onset():
    # Kept apart on purpose (an estimator's tuning must not move its exam), equal by default.
    assert BRAKE_PRESSURE_MIN == FeatureParams().brake_pressure_threshold
