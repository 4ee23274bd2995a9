"""``roadmu replay TRACE.csv``: estimates CSV, summary figures, clear error for a missing column."""

from __future__ import annotations

import subprocess

import numpy as np
from conftest import run_roadmu
from estimator_traces import braking, in_process_estimates
from fmpy.util import read_csv, write_csv


def replay(*args) -> subprocess.CompletedProcess:
    return run_roadmu("replay", *args, timeout=300)


def test_replay_writes_estimates_and_prints_accuracy(fmu_dir, tmp_path):
    synthetic = braking(step=2e-3, decel=6.0)
    trace = synthetic.structured(truth=0.6)
    write_csv(str(tmp_path / "trace.csv"), trace)
    out = tmp_path / "estimates.csv"
    result = replay(
        tmp_path / "trace.csv", "--out", out, "--input-set", 5, "--fmu", fmu_dir / "FrictionEstimator.fmu"
    )
    assert result.returncode == 0, result.stderr
    estimates = read_csv(str(out))
    assert len(estimates) == len(trace) - 1
    assert {"mu_hat_fl", "mu_valid_rr", "road_class_fl", "input_fault"} <= set(estimates.dtype.names)
    mu, valid = in_process_estimates(synthetic, input_set=5)
    # CSV row k holds the outputs after trace row k; the CSV rounds to its printed precision.
    np.testing.assert_allclose(estimates["mu_hat_fl"], mu[:-1, 0], rtol=1e-6)
    np.testing.assert_array_equal(estimates["mu_valid_fl"].astype(bool), valid[:-1, 0])
    assert "in truth band (valid)" in result.stdout and "MAE while braking" in result.stdout
    mae = float(result.stdout.split("MAE while braking")[1].split()[1])
    scored = valid[:-1, 0] & estimates["braking"].astype(bool)
    assert abs(mae - np.mean(np.abs(mu[:-1, 0][scored] - 0.6))) < 0.0006


def test_replay_without_ground_truth_says_so(fmu_dir, tmp_path):
    write_csv(str(tmp_path / "trace.csv"), braking(step=5e-3).structured())
    result = replay(tmp_path / "trace.csv", "--fmu", fmu_dir / "FrictionEstimator.fmu")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "trace_estimates.csv").exists()
    assert "no ground truth" in result.stdout


def test_missing_column_is_a_clear_error(fmu_dir, tmp_path):
    trace = braking(step=5e-3).structured()
    names = [n for n in trace.dtype.names if n != "p_rl"]
    write_csv(str(tmp_path / "trace.csv"), trace[names])
    result = replay(tmp_path / "trace.csv", "--fmu", fmu_dir / "FrictionEstimator.fmu")
    assert result.returncode == 2
    assert "missing column(s) p_rl" in result.stderr
    assert not (tmp_path / "trace_estimates.csv").exists()
