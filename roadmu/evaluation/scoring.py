"""Scoring one braking run's friction estimates against the true road mu, as the paper's Tables 3-7 do.

One code path for ``roadmu evaluate`` (simulated runs) and ``roadmu replay`` (recorded traces with
ground truth). The rules themselves (bands, outliers, MAE, eq. 6, time to band) are roadmu.evaluation.metrics;
this module decides *which samples* they are applied to:

- A braking is a stretch where some wheel pressure is at or above ``BRAKE_PRESSURE_MIN`` (2 bar, the
  estimator's default onset threshold); gaps shorter than ``RELEASE_GAP`` (ABS dumps) do not end it.
  Its onset is the first such sample and V0 the vehicle speed there.
- The braking window (the paper's eq. 1-4 condition 0.2 km/h < vx < 0.99 V0, the estimator's
  ``V_STOP`` and ``WINDOW_FRACTION``) runs from the
  braking's first sample below 0.99 V0 to its first sample at or below 0.2 km/h (after which a
  stopped car's speed noise must not reopen it), brake-applied samples only.
- Every window sample is scored, whatever the estimator's own ``mu_valid`` flag says: the estimate a
  consumer reads during braking is what is judged, and the estimator cannot shrink its own exam. The
  share of window samples flagged valid (coverage) and the outlier share over those valid samples are
  reported beside it.
- Time to band: from each braking onset until the estimate enters its band and stays in it for the
  rest of that braking's window (the worst braking of the run counts). Time to follow: the same from
  each change of the true mu's road class during a braking (the jump run). Beside both, the time to
  the first in-band sample ("first"), the paper's "reached ... within" reading.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from roadmu.estimator.features import V_STOP, WINDOW_FRACTION
from roadmu.estimator.inputs import WHEELS
from roadmu.evaluation.metrics import Score, correlation, in_band, surface_name, time_to_band

SIDES = {"left": ("fl", "rl"), "right": ("fr", "rr")}
# The exam's onset threshold is its own constant on purpose (retuning an estimator's onset must not
# move the samples it is judged on); test_scoring.py keeps it equal to the estimator's default.
BRAKE_PRESSURE_MIN = 2.0  # bar
RELEASE_GAP = 0.3  # s


@dataclass(frozen=True)
class RunTrace:
    """The signals one run is scored on, all on ``time`` [s] (n samples).

    ``vx`` [m/s] vehicle speed; per wheel (fl, fr, rl, rr): ``pressure`` [bar], ``truth`` [1] the
    true road mu, ``estimate`` [1] the friction estimate and optionally ``valid`` (the estimator's
    flag).
    """

    time: np.ndarray
    vx: np.ndarray
    pressure: Mapping[str, np.ndarray]
    truth: Mapping[str, np.ndarray]
    estimate: Mapping[str, np.ndarray]
    valid: Mapping[str, np.ndarray] | None = None


@dataclass(frozen=True)
class Braking:
    """One braking of a run: ``onset`` [s], ``v0`` [m/s] and the mask of its window samples."""

    onset: float
    v0: float
    window: np.ndarray


@dataclass(frozen=True)
class WheelScore:
    """Scores of one wheel over the braking windows of a run (times in s, None: never settles)."""

    score: Score  # every window sample
    valid_score: Score  # window samples the estimator flags valid
    coverage: float  # share of window samples flagged valid (nan without flags)
    time_to_band: float | None  # worst over the run's braking onsets
    time_to_follow: float | None  # worst over changes of the truth's road class; None if none
    first_in_band: float | None  # worst time from an onset to the first in-band sample
    first_follow: float | None  # worst time from a change of road class to the first in-band sample
    follows: int  # changes of the truth's road class within a braking window
    correlation: float | None  # eq. 6 over this run's window samples; None for a constant truth


@dataclass
class RunScore:
    """Scores of one run: per wheel, pooled over the wheels, by road class and by side of the car.

    ``samples`` keeps each wheel's scored (truth, estimate) pairs, for pooling eq. 6 over runs.
    """

    wheels: dict[str, WheelScore]
    overall: Score  # every scored sample of the four wheels
    valid_overall: Score  # those the estimator flags valid (nan without flags)
    by_surface: dict[str, Score]  # ordered from the lowest true mu to the highest
    by_side: dict[str, Score]
    brakings: list[Braking]
    samples: dict[str, tuple[np.ndarray, np.ndarray]] = field(repr=False)

    @property
    def worst_time_to_band(self) -> float | None:
        """The slowest wheel's time to band [s]; None if some wheel never settles or nothing braked."""
        times = [w.time_to_band for w in self.wheels.values()]
        return None if not times or any(t is None for t in times) else max(times)

    @property
    def worst_first_in_band(self) -> float | None:
        """The slowest wheel's time to its first in-band sample [s]; None if some wheel never gets there."""
        times = [w.first_in_band for w in self.wheels.values()]
        return None if not times or any(t is None for t in times) else max(times)


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last + 1) index pairs of the True stretches of ``mask``."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def find_brakings(time: np.ndarray, vx: np.ndarray, pressure: Mapping[str, np.ndarray]) -> list[Braking]:
    """The brakings of a run and their windows (see the module doc); ``pressure`` in bar per wheel."""
    time = np.asarray(time, dtype=float)
    vx = np.asarray(vx, dtype=float)
    applied = np.max(np.vstack([np.asarray(pressure[w], dtype=float) for w in WHEELS]), axis=0)
    applied = applied >= BRAKE_PRESSURE_MIN
    merged: list[list[int]] = []
    for first, end in _segments(applied):
        if merged and time[first] - time[merged[-1][1] - 1] < RELEASE_GAP:
            merged[-1][1] = end
        else:
            merged.append([first, end])
    brakings = []
    for first, end in merged:
        v0 = float(vx[first])
        window = np.zeros(time.size, dtype=bool)
        below_v0 = np.flatnonzero(vx[first:end] < WINDOW_FRACTION * v0)
        if below_v0.size:
            start = first + int(below_v0[0])
            # The window closes for good at the first sample at or below 0.2 km/h: at standstill
            # the measured speed's noise would reopen it.
            stopped = np.flatnonzero(vx[start:end] <= V_STOP)
            stop = start + int(stopped[0]) if stopped.size else end
            window[start:stop] = applied[start:stop]
        brakings.append(Braking(float(time[first]), v0, window))
    return brakings


def _surfaces(truth: np.ndarray) -> np.ndarray:
    """The paper's road class name of every true mu sample."""
    values, inverse = np.unique(truth, return_inverse=True)
    return np.array([surface_name(float(v)) for v in values], dtype=object)[inverse.reshape(truth.shape)]


def _first_in_band(time: np.ndarray, estimate: np.ndarray, truth: np.ndarray, start: float) -> float | None:
    """Seconds from ``start`` to the first sample in band (the paper's "reached ... within"), None if none."""
    inside = np.flatnonzero(in_band(estimate, truth))
    return float(time[inside[0]] - start) if inside.size else None


def _worst(times: list[float | None]) -> float | None:
    return None if any(t is None for t in times) else max(times)


def _wheel(trace: RunTrace, wheel: str, brakings: list[Braking], window: np.ndarray) -> WheelScore:
    time = np.asarray(trace.time, dtype=float)
    truth = np.asarray(trace.truth[wheel], dtype=float)
    estimate = np.asarray(trace.estimate[wheel], dtype=float)
    valid = None if trace.valid is None else np.asarray(trace.valid[wheel]).astype(bool)
    onset_times, follow_times, onset_firsts, follow_firsts = [], [], [], []
    for braking in brakings:
        if not braking.window.any():
            continue
        w = braking.window
        onset_times.append(time_to_band(time[w], estimate[w], truth[w], braking.onset))
        onset_firsts.append(_first_in_band(time[w], estimate[w], truth[w], braking.onset))
        surfaces = _surfaces(truth[w])
        for k in np.flatnonzero(surfaces[1:] != surfaces[:-1]) + 1:
            change = float(time[w][k])
            follow_times.append(time_to_band(time[w][k:], estimate[w][k:], truth[w][k:], change))
            follow_firsts.append(_first_in_band(time[w][k:], estimate[w][k:], truth[w][k:], change))
    in_window = window & (valid if valid is not None else True)
    return WheelScore(
        score=Score.of(estimate[window], truth[window]),
        valid_score=Score.of(estimate[in_window], truth[in_window])
        if valid is not None
        else Score.of([], []),
        coverage=float(np.mean(valid[window])) if valid is not None and window.any() else float("nan"),
        time_to_band=_worst(onset_times) if onset_times else None,
        time_to_follow=_worst(follow_times) if follow_times else None,
        first_in_band=_worst(onset_firsts) if onset_firsts else None,
        first_follow=_worst(follow_firsts) if follow_firsts else None,
        follows=len(follow_times),
        correlation=correlation(truth[window], estimate[window]),
    )


def score_run(trace: RunTrace) -> RunScore:
    """Score one run's estimates over its braking windows (see the module doc)."""
    brakings = find_brakings(trace.time, trace.vx, trace.pressure)
    window = np.zeros(np.asarray(trace.time).size, dtype=bool)
    for braking in brakings:
        window |= braking.window
    samples = {
        w: (
            np.asarray(trace.truth[w], dtype=float)[window],
            np.asarray(trace.estimate[w], dtype=float)[window],
        )
        for w in WHEELS
    }
    wheels = {w: _wheel(trace, w, brakings, window) for w in WHEELS}

    def pooled(names: Iterable[str]) -> tuple[np.ndarray, np.ndarray]:
        names = list(names)
        return (
            np.concatenate([samples[w][0] for w in names]),
            np.concatenate([samples[w][1] for w in names]),
        )

    truth_all, estimate_all = pooled(WHEELS)
    if trace.valid is not None:
        flags = np.concatenate([np.asarray(trace.valid[w]).astype(bool)[window] for w in WHEELS])
        valid_overall = Score.of(estimate_all[flags], truth_all[flags])
    else:
        valid_overall = Score.of([], [])
    surfaces = _surfaces(truth_all)
    by_surface = {}  # from the lowest true mu to the highest
    for surface in sorted(set(surfaces), key=lambda s: truth_all[surfaces == s].min()):
        by_surface[surface] = Score.of(estimate_all[surfaces == surface], truth_all[surfaces == surface])
    by_side = {}
    for side, names in SIDES.items():
        truth_side, estimate_side = pooled(names)
        by_side[side] = Score.of(estimate_side, truth_side)
    return RunScore(
        wheels=wheels,
        overall=Score.of(estimate_all, truth_all),
        valid_overall=valid_overall,
        by_surface=by_surface,
        by_side=by_side,
        brakings=brakings,
        samples=samples,
    )


def pooled_correlation(runs: Iterable[RunScore]) -> dict[str, tuple[float | None, int]]:
    """Eq. 6 per wheel over the scored samples of several runs concatenated: (coefficient, samples).

    Pooling makes eq. 6 defined where each run alone has a constant true mu; every scored sample
    weighs the same, so a long run weighs more than a short one.
    """
    runs = list(runs)
    result = {}
    for w in WHEELS:
        truth = np.concatenate([r.samples[w][0] for r in runs]) if runs else np.zeros(0)
        estimate = np.concatenate([r.samples[w][1] for r in runs]) if runs else np.zeros(0)
        result[w] = (correlation(truth, estimate), int(truth.size))
    return result


def format_run_score(score: RunScore) -> str:
    """The scores of one run as aligned text lines (shares in %, MAE [1], times [s])."""

    def row(label: str, cells: Mapping[str, str], tail: str = "") -> str:
        return f"{label:26s}" + "  ".join(f"{k.upper()} {v}" for k, v in cells.items()) + tail

    def pct(share: float) -> str:
        return "  n/a" if np.isnan(share) else f"{100 * share:5.1f}"

    def seconds(value: float | None) -> str:
        return "never" if value is None else f"{value:5.2f}"

    wheels = score.wheels
    lines = [
        f"braking window            {score.overall.samples // len(WHEELS)} samples per wheel in "
        f"{sum(b.window.any() for b in score.brakings)} braking(s) (0.2 km/h < vx < 0.99 V0, brake applied)",
        row(
            "outliers, every sample",
            {w: pct(s.score.outlier_share) for w, s in wheels.items()},
            f"  all {pct(score.overall.outlier_share)}  [%]",
        ),
        row(
            "outliers, valid samples",
            {w: pct(s.valid_score.outlier_share) for w, s in wheels.items()},
            f"  all {pct(score.valid_overall.outlier_share)}  [%]",
        ),
        row(
            "MAE, every sample",
            {w: f"{s.score.mae:5.3f}" for w, s in wheels.items()},
            f"  all {score.overall.mae:5.3f}",
        ),
        row("time to band (stays)", {w: seconds(s.time_to_band) for w, s in wheels.items()}, "  [s]"),
        row("time to band (first)", {w: seconds(s.first_in_band) for w, s in wheels.items()}, "  [s]"),
        row(
            "eq. 6 correlation",
            {w: "undef." if s.correlation is None else f"{s.correlation:5.3f}" for w, s in wheels.items()},
            "  (undef.: constant true mu)",
        ),
    ]
    return "\n".join(lines)
