"""Key figures of a recorded braking run: stopping, slip, ABS and (if present) friction estimates."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roadmu.estimator.inputs import WHEELS
from roadmu.evaluation import metrics

STOPPED_SPEED = 0.05  # m/s: below this the car counts as stopped
SLIP_MIN_SPEED = 2.0  # m/s: peak slip is taken above this speed (at a crawl any slip ratio means little)


@dataclass(frozen=True)
class EstimateStats:
    """Friction estimate of one wheel over the braking phase (where the estimator flags it valid, if it
    does): mean, mean absolute error and correlation with the true mu (the paper's Tables 6-7)."""

    mean: float
    mae: float
    correlation: float | None


@dataclass(frozen=True)
class RunSummary:
    """Braking figures of one run; times [s], distance [m], speed [m/s], deceleration [m/s2]."""

    brake_start: float | None
    speed_at_brake: float | None
    stop_time: float | None  # from brake_start to standstill
    stop_distance: float | None
    mean_deceleration: float | None
    peak_slip: dict[str, float]
    abs_share: float | None  # fraction of the braking phase with abs_active
    estimates: dict[str, EstimateStats] = field(default_factory=dict)


def _column(result: np.ndarray, name: str) -> np.ndarray | None:
    for candidate in result.dtype.names:
        if candidate == name or candidate.endswith("." + name):
            return result[candidate]
    return None


def summarise(result: np.ndarray, brake_start: float | None) -> RunSummary:
    """Figures of a co-simulation record; ``brake_start`` [s] is when the driver starts braking."""
    t = result["time"]
    speed = result["vx_true"] if "vx_true" in result.dtype.names else result["vx"]
    if brake_start is None or brake_start > t[-1]:
        return RunSummary(None, None, None, None, None, {}, None)
    i0 = int(np.searchsorted(t, brake_start))
    stopped = np.flatnonzero(speed[i0:] < STOPPED_SPEED)
    i1 = i0 + int(stopped[0]) if stopped.size else len(t) - 1
    braking = slice(i0, i1 + 1)
    v_brake = float(speed[i0])
    stop_time = float(t[i1] - t[i0]) if stopped.size else None
    distance = float(result["x"][i1] - result["x"][i0]) if stopped.size else None
    deceleration = v_brake / stop_time if stop_time else None
    fast = speed[braking] > SLIP_MIN_SPEED
    peak_slip = {
        w: float(result[f"slip_{w}"][braking][fast].max()) if fast.any() else float("nan") for w in WHEELS
    }
    abs_share = float(np.mean(result["abs_active"][braking])) if "abs_active" in result.dtype.names else None
    estimates = {}
    for w in WHEELS:
        mu_hat = _column(result, f"mu_hat_{w}")
        if mu_hat is None:
            continue
        truth = result[f"mu_{w}"][braking]
        est = mu_hat[braking].astype(np.float64)
        valid = _column(result, f"mu_valid_{w}")  # an estimator may flag when its estimate means something
        if valid is not None:
            mask = valid[braking].astype(bool)
            if not mask.any():
                continue
            truth, est = truth[mask], est[mask]
        estimates[w] = EstimateStats(
            float(np.mean(est)), float(np.mean(np.abs(est - truth))), metrics.correlation(truth, est)
        )
    return RunSummary(
        brake_start, v_brake, stop_time, distance, deceleration, peak_slip, abs_share, estimates
    )


def format_summary(summary: RunSummary) -> str:
    """A few human-readable lines."""
    if summary.brake_start is None:
        return "no braking in this run"
    lines = [f"braking start      {summary.brake_start:.2f} s at {summary.speed_at_brake * 3.6:.1f} km/h"]
    if summary.stop_time is None:
        lines.append("stopping           the car has not stopped by the end of the run")
    else:
        lines += [
            f"stopping time      {summary.stop_time:.2f} s",
            f"stopping distance  {summary.stop_distance:.1f} m",
            f"mean deceleration  {summary.mean_deceleration:.2f} m/s2"
            f" ({summary.mean_deceleration / 9.81:.2f} g)",
        ]
    slips = "  ".join(f"{w.upper()} {s:.2f}" for w, s in summary.peak_slip.items())
    lines.append(f"peak slip (>{SLIP_MIN_SPEED:g} m/s)  {slips}")
    if summary.abs_share is not None:
        lines.append(f"ABS active         {100 * summary.abs_share:.0f} % of the braking phase")
    if summary.estimates:
        lines.append("friction estimate  wheel  mean   MAE    corr (braking phase)")
        for w, stats in summary.estimates.items():
            corr = "  n/a" if stats.correlation is None else f"{stats.correlation:5.2f}"
            lines.append(f"                   {w.upper():5s}  {stats.mean:.3f}  {stats.mae:.3f}  {corr}")
    return "\n".join(lines)
