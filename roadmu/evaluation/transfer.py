"""Vehicles not seen in training: the foreign-vehicle suite scored, tabulated and summarised.

The runs are roadmu.cosim.batch records of the suite (training/foreign.toml via roadmu.scenarios.foreign)
and are scored by roadmu.evaluation.catalogue / roadmu.evaluation.scoring, exactly as ``roadmu evaluate`` scores the
catalogue. Beside the estimators one baseline is scored the same way: the vehicle's smoothed
deceleration over g (``DECEL_BASELINE``), the friction a car shows while its brakes saturate the
road, and the figure to beat for the shipped network on foreign traces.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadmu.cosim.variants import VariantKey
from roadmu.cosim.variants import label as variant_label
from roadmu.estimator.physics import GRAVITY
from roadmu.evaluation.catalogue import Evaluation, evaluate_records
from roadmu.evaluation.scoring import WHEELS, RunScore, RunTrace, score_run
from roadmu.scenarios.foreign import ForeignSuite, foreign_suite

DECEL_BASELINE = "decel/g"
DECEL_WINDOW = 0.3  # s, the speed difference over this span gives the deceleration ...
DECEL_SMOOTHING = 0.1  # s, ... then a first-order low-pass of this time constant (both causal)
FAMILIES = ("normal", "abs", "jump", "split")
# The foreign-suite acceptance targets (judged here for every estimator, the default input set included)
TARGET_TIME_TO_BAND = 0.3  # s, every wheel in band this soon after the onset ...
TARGET_FAST_SHARE = 0.75  # ... on at least this share (3 of 4) of each vehicle's normal runs
TARGET_NORMAL_EACH = 0.10  # outlier share, every normal run
TARGET_NORMAL_MEAN = 0.05  # outlier share, mean over the normal runs
TARGET_EXTREME_EACH = 0.10  # outlier share, every abs / jump / split run
TARGET_MAE = 0.06  # mean MAE over the runs
TYRE_LABELS = {0: "MF, mu-shaped", 1: "MF, peak-scaled", 2: "Burckhardt", 3: "brush", 4: "TMsimple"}


def deceleration_over_g(time: np.ndarray, vx: np.ndarray) -> np.ndarray:
    """Causal smoothed deceleration / g [1] from the measured speed [m/s] on ``time`` [s]."""
    step = float(np.median(np.diff(time))) if time.size > 1 else 1e-3
    lag = max(1, int(round(DECEL_WINDOW / step)))
    past = np.concatenate([np.full(lag, vx[0]), vx[:-lag]]) if vx.size > lag else np.full(vx.shape, vx[0])
    raw = np.clip((past - vx) / (lag * step), 0.0, None) / GRAVITY
    smoothed = np.empty_like(raw)
    weight = step / (DECEL_SMOOTHING + step)
    state = 0.0
    for index, value in enumerate(raw):
        state += weight * (value - state)
        smoothed[index] = state
    return smoothed


def baseline_score(record: np.ndarray) -> RunScore:
    """The deceleration/g baseline of one record, scored like an estimator (same estimate at every wheel)."""
    estimate = deceleration_over_g(record["time"], record["vx"])
    return score_run(
        RunTrace(
            time=record["time"],
            vx=record["vx"],
            pressure={w: record[f"p_{w}"] for w in WHEELS},
            truth={w: record[f"mu_{w}"] for w in WHEELS},
            estimate={w: estimate for w in WHEELS},
        )
    )


@dataclass
class TransferResult:
    """Scores of the suite's runs per estimator label (``<n>-input``, ``model-based`` and the baseline)."""

    suite: ForeignSuite
    evaluation: Evaluation
    scores: dict[str, dict[str, RunScore]]  # label -> run name -> score

    @property
    def labels(self) -> list[str]:
        return list(self.scores)


def score_suite(
    records: Mapping[str, np.ndarray], estimators: Sequence[VariantKey], suite: ForeignSuite | None = None
) -> TransferResult:
    """Score the records of the suite's runs for every estimator variant (input sets and the
    model-based reference, roadmu.cosim.variants), plus the decel/g baseline."""
    suite = suite or foreign_suite()
    scenarios = [suite.scenarios[name] for name in records]
    evaluation = evaluate_records(scenarios, records, estimators)
    scores = {
        variant_label(n): {s.name: evaluation.scores[(s.name, n)] for s in scenarios} for n in estimators
    }
    scores[DECEL_BASELINE] = {s.name: baseline_score(records[s.name]) for s in scenarios}
    return TransferResult(suite, evaluation, scores)


def _pct(share: float) -> str:
    return "–" if share is None or math.isnan(share) else f"{100 * share:.1f}"


def run_rows(result: TransferResult) -> list[dict[str, str]]:
    """Per run: vehicle, part, tyre law, family, then each estimator's outliers [%] (MAE)."""
    rows = []
    for scenario in result.evaluation.scenarios:
        name = scenario.name
        row = {
            "run": name,
            "part": result.suite.part[name],
            "vehicle": result.suite.vehicle[name],
            "tyre": TYRE_LABELS.get(result.suite.tyre_model[name], str(result.suite.tyre_model[name])),
            "kind": scenario.kind,
            "road": f"{scenario.road}, {scenario.speed_kmh:g} km/h",
        }
        for label, scores in result.scores.items():
            overall = scores[name].overall
            mae = f"{overall.mae:.3f}" if overall.samples else "–"
            row[f"{label}: outliers % (MAE)"] = f"{_pct(overall.outlier_share)} ({mae})"
        rows.append(row)
    return rows


def family_rows(result: TransferResult) -> list[dict[str, str]]:
    """Per family (normal, abs, jump, split) and estimator: mean and worst run outliers [%], MAE,
    and on normal runs how many have every wheel in band within 0.3 s of the onset (first sample)."""
    rows = []
    kinds = {s.name: s.kind for s in result.evaluation.scenarios}
    for family in FAMILIES:
        members = [name for name, kind in kinds.items() if kind == family]
        if not members:
            continue
        for label, scores in result.scores.items():
            shares = [scores[n].overall.outlier_share for n in members]
            maes = [scores[n].overall.mae for n in members if scores[n].overall.samples]
            worst = max(members, key=lambda n: np.nan_to_num(scores[n].overall.outlier_share, nan=-1.0))
            row = {
                "family": family,
                "estimator": label,
                "runs": str(len(members)),
                "mean outliers %": _pct(float(np.nanmean(shares))),
                "worst run": f"{_pct(scores[worst].overall.outlier_share)} ({worst})",
                "mean MAE": f"{np.mean(maes):.3f}" if maes else "–",
            }
            fast = [
                n
                for n in members
                if (t := scores[n].worst_first_in_band) is not None and t <= TARGET_TIME_TO_BAND
            ]
            row[f"in band within {TARGET_TIME_TO_BAND:g} s (first)"] = (
                f"{len(fast)} of {len(members)}" if family == "normal" else "–"
            )
            rows.append(row)
    return rows


def _worst(share: Mapping[str, float], names: list[str]) -> str:
    name = max(names, key=lambda n: np.nan_to_num(share[n], nan=2.0))
    return f"worst {_pct(share[name])} ({name})"


def _targets(result: TransferResult, scores: Mapping[str, RunScore]) -> list[tuple[str, str, bool]]:
    """(target, measured, met) of one estimator's scores."""
    kinds = {s.name: s.kind for s in result.evaluation.scenarios}
    normal = [n for n, k in kinds.items() if k == "normal"]
    extreme = [n for n, k in kinds.items() if k in ("abs", "jump", "split")]
    share = {n: scores[n].overall.outlier_share for n in kinds}
    checks = []
    if normal:
        mean = float(np.nanmean([share[n] for n in normal]))
        fast: dict[str, list[bool]] = {}
        for n in normal:
            t = scores[n].worst_first_in_band
            fast.setdefault(result.suite.vehicle[n], []).append(t is not None and t <= TARGET_TIME_TO_BAND)
        checks += [
            (
                f"normal: every run <= {100 * TARGET_NORMAL_EACH:g} %",
                _worst(share, normal),
                all(share[n] <= TARGET_NORMAL_EACH for n in normal),
            ),
            (
                f"normal: mean <= {100 * TARGET_NORMAL_MEAN:g} %",
                f"{_pct(mean)} %",
                mean <= TARGET_NORMAL_MEAN,
            ),
            (
                f"normal: every wheel in band within {TARGET_TIME_TO_BAND:g} s on >= 3 of 4 runs per vehicle",
                ", ".join(f"{v} {sum(f)} of {len(f)}" for v, f in fast.items()),
                all(sum(f) >= TARGET_FAST_SHARE * len(f) for f in fast.values()),
            ),
        ]
    if extreme:
        checks.append(
            (
                f"abs, jump, split: every run <= {100 * TARGET_EXTREME_EACH:g} %",
                _worst(share, extreme),
                all(share[n] <= TARGET_EXTREME_EACH for n in extreme),
            )
        )
    maes = [scores[n].overall.mae for n in kinds if scores[n].overall.samples]
    mae = float(np.mean(maes)) if maes else float("nan")
    checks.append((f"mean MAE <= {TARGET_MAE:g}", f"{mae:.3f}", mae <= TARGET_MAE))
    return checks


def target_rows(result: TransferResult) -> list[dict[str, str]]:
    """The foreign-suite acceptance targets, judged per estimator (met or missed, with the figure)."""
    return [
        {"estimator": label, "target": target, "measured": measured, "status": "met" if met else "**MISSED**"}
        for label, scores in result.scores.items()
        for target, measured, met in _targets(result, scores)
    ]


def summary_text(result: TransferResult, part: str | None) -> str:
    """A few lines for the terminal: per family and estimator, mean / worst outliers and MAE."""
    lines = [f"vehicles not seen in training ({part or 'dev + test'}): outliers [%] mean / worst run, MAE"]
    for row in family_rows(result):
        lines.append(
            f"  {row['family']:7s} {row['estimator']:11s} {row['mean outliers %']:>6s} / "
            f"{row['worst run']:42s} MAE {row['mean MAE']}"
        )
    for label, scores in result.scores.items():
        checks = _targets(result, scores)
        missed = [target for target, _, met in checks if not met]
        lines.append(
            f"  targets met, {label}: {len(checks) - len(missed)} of {len(checks)}"
            + (f" (missed: {'; '.join(missed)})" if missed else "")
        )
    return "\n".join(lines)


def foreign_summary(
    vehicle_fmu: Path,
    estimator_fmu: Path,
    input_sets: Sequence[int],
    part: str = "dev",
    jobs: int | None = None,
    progress: bool = True,
) -> str:
    """Run the foreign suite's ``part`` with the estimator FMU and return its summary text (for
    ``roadmu train``: the dev part, the one design decisions may look at)."""
    from roadmu.cosim.batch import RunSetup, run_scenarios

    suite = foreign_suite().select(part)
    setup = RunSetup(Path(vehicle_fmu), Path(estimator_fmu), tuple(input_sets), suite="foreign")
    records = run_scenarios(setup, list(suite.scenarios), jobs=jobs, progress=progress)
    return summary_text(score_suite(records, input_sets, suite), part)
