"""The braking summary of ``roadmu simulate``: values against the closed form of a hand-made run and
against the record of a simulated one (not just the words of the printout)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from test_simulate_cli import roadmu

from roadmu.cosim import read_csv
from roadmu.estimator.inputs import WHEELS
from roadmu.evaluation.summary import SLIP_MIN_SPEED, STOPPED_SPEED, format_summary, summarise

STEP = 1e-3  # s


def constant_deceleration_record(
    v0: float = 20.0, decel: float = 8.0, brake_start: float = 1.0
) -> np.ndarray:
    """Cruise at v0 [m/s], brake at ``decel`` [m/s2] from ``brake_start`` [s] to standstill; slip 0.1
    front, 0.05 rear while braking; ABS on in the first half of the stop; the true mu is 0.9 and the
    estimate 0.85 (valid once 0.5 s of braking have passed)."""
    time = np.round(np.arange(0.0, brake_start + v0 / decel + 1.0, STEP), 9)
    braking = np.clip(time - brake_start, 0.0, None)
    vx = np.maximum(v0 - decel * braking, 0.0)
    x = v0 * np.minimum(time, brake_start) + np.where(
        braking < v0 / decel, v0 * braking - 0.5 * decel * braking**2, v0**2 / (2 * decel)
    )
    names = [
        "vx",
        "vx_true",
        "x",
        "abs_active",
        *(f"{p}_{w}" for p in ("slip", "mu", "mu_hat", "mu_valid") for w in WHEELS),
    ]
    record = np.zeros(time.size, dtype=[("time", float)] + [(n, float) for n in names])
    record["time"], record["vx"], record["vx_true"], record["x"] = time, vx, vx, x
    record["abs_active"] = (braking > 0) & (braking < 0.5 * v0 / decel)
    for w in WHEELS:
        record[f"slip_{w}"] = np.where(braking > 0, 0.1 if w[0] == "f" else 0.05, 0.0)
        record[f"mu_{w}"] = 0.9
        record[f"mu_hat_{w}"] = 0.85
        record[f"mu_valid_{w}"] = braking >= 0.5
    return record


def test_summary_of_a_constant_deceleration_is_its_closed_form():
    v0, decel = 20.0, 8.0
    summary = summarise(constant_deceleration_record(v0, decel), brake_start=1.0)
    assert summary.speed_at_brake == pytest.approx(v0)
    # The stop is the first sample below STOPPED_SPEED: up to that speed's share of the stop later.
    stop_time = (v0 - STOPPED_SPEED) / decel
    assert summary.stop_time == pytest.approx(stop_time, abs=STEP)
    assert summary.stop_distance == pytest.approx(v0 * stop_time - 0.5 * decel * stop_time**2, abs=v0 * STEP)
    assert summary.mean_deceleration == pytest.approx(v0 / stop_time, rel=1e-3)
    assert summary.peak_slip == {"fl": 0.1, "fr": 0.1, "rl": 0.05, "rr": 0.05}
    assert summary.abs_share == pytest.approx(0.5, abs=0.01)
    for stats in summary.estimates.values():
        assert stats.mean == pytest.approx(0.85) and stats.mae == pytest.approx(0.05)
        assert stats.correlation is None  # a constant true mu has no eq. 6 correlation


def test_summary_without_braking_and_without_a_stop():
    record = constant_deceleration_record()
    assert summarise(record, brake_start=None).stop_time is None
    assert format_summary(summarise(record, brake_start=None)) == "no braking in this run"
    unfinished = summarise(record[: int(3.0 / STEP)], brake_start=1.0)
    assert unfinished.stop_time is None and unfinished.stop_distance is None


def printed(text: str, label: str) -> float:
    match = re.search(rf"{label}\s+(-?[0-9.]+)", text)
    assert match, f"{label!r} not in:\n{text}"
    return float(match.group(1))


def test_simulate_prints_the_stopping_figures_of_the_run_it_wrote(vehicle_fmu, tmp_path):
    result = roadmu(
        "simulate",
        "snow_45",
        "--out",
        str(tmp_path),
        "--vehicle-dynamics",
        str(vehicle_fmu),
        "--no-estimator",
    )
    assert result.returncode == 0, result.stderr
    record = read_csv(tmp_path / "snow_45.csv")
    t, v = record["time"], record["vx_true"]
    start = float(t[np.flatnonzero(record["p_demand"] > 0)[0]])
    i0 = int(np.searchsorted(t, start))
    i1 = i0 + int(np.flatnonzero(v[i0:] < STOPPED_SPEED)[0])
    stop_time = t[i1] - t[i0]
    distance = float(np.trapezoid(v[i0 : i1 + 1], t[i0 : i1 + 1]))  # the distance is the speed's integral
    fast = v[i0 : i1 + 1] > SLIP_MIN_SPEED
    out = result.stdout
    assert printed(out, "stopping time") == pytest.approx(stop_time, abs=0.006)
    assert printed(out, "stopping distance") == pytest.approx(distance, abs=0.06)
    assert printed(out, "mean deceleration") == pytest.approx(v[i0] / stop_time, abs=0.006)
    slips = re.search(
        r"peak slip \(>2 m/s\)\s+FL ([0-9.]+)\s+FR ([0-9.]+)\s+RL ([0-9.]+)\s+RR ([0-9.]+)", out
    )
    assert slips, out
    for w, value in zip(WHEELS, slips.groups(), strict=True):
        assert float(value) == pytest.approx(record[f"slip_{w}"][i0 : i1 + 1][fast].max(), abs=0.006)
    # On snow (mu 0.35) the car cannot decelerate harder than mu * g.
    assert v[i0] / stop_time <= 0.35 * 9.80665
