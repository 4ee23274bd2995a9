"""roadmu's acceptance targets, each judged on the evaluation's figures beside the paper's own.

Shares are outlier shares (fractions; the report prints them in %), times in s, correlations as
eq. 6 coefficients (fractions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadmu.cosim.variants import default_input_set
from roadmu.evaluation.catalogue import POOLS, Evaluation
from roadmu.evaluation.metrics import band_limits
from roadmu.evaluation.paper_results import PaperResults
from roadmu.evaluation.scoring import WHEELS, RunScore
from roadmu.report.cells import coefficient, pct, seconds
from roadmu.scenarios import Scenario

# roadmu's acceptance targets for the 6-input classifier (stated in the report's Targets table,
# each beside the paper's own figure); the report judges the FMU's default input set on them too.
TARGET_INPUT_SET = 6
TARGET_NORMAL_OUTLIERS = 0.10  # share, on every normal-braking run
TARGET_EXTREME_OUTLIERS = 0.15  # share, on every abs / jump / split run
TARGET_NORMAL_CORRELATION = 0.95  # pooled, every wheel
TARGET_EXTREME_CORRELATION = 0.90
TARGET_TIME_TO_BAND = 0.25  # s, every run, wheel and braking
TARGET_FOLLOW = 0.5  # s, the jump run


@dataclass(frozen=True)
class Check:
    """One target: what is required, what we measured, what the paper reports, and whether it is met."""

    target: str
    measured: str
    paper: str
    met: bool


def target_sets(evaluation: Evaluation) -> list[int]:
    """The input sets the targets are judged for: the paper's 6-input classifier and the FMU's default."""
    wanted = dict.fromkeys((TARGET_INPUT_SET, default_input_set()))
    return [n for n in wanted if n in evaluation.input_sets]


def target_checks(evaluation: Evaluation, paper: PaperResults, n: int = TARGET_INPUT_SET) -> list[Check]:
    """The acceptance targets for input set ``n`` (the 6-input classifier's by default), each judged
    on the figures of the tables."""
    if n not in evaluation.input_sets:
        return []
    checks = [*_outlier_checks(evaluation, n), *_correlation_checks(evaluation, n)]
    checks.append(_time_to_band_check(evaluation, n, paper))
    for scenario in evaluation.scenarios:
        score = evaluation.scores[(scenario.name, n)]
        if scenario.kind == "split":
            checks.append(_split_check(scenario, score))
        if scenario.kind == "jump":
            checks.append(_jump_check(scenario, score))
    return checks


def _outlier_checks(evaluation: Evaluation, n: int) -> list[Check]:
    """Outlier share on every run of the normal and of the extreme pool (four wheels pooled)."""
    checks = []
    for pool, limit, paper_text in (
        ("normal", TARGET_NORMAL_OUTLIERS, "0-23 %"),
        ("extreme", TARGET_EXTREME_OUTLIERS, "17-32 %"),
    ):
        label = {"normal": "normal-braking (normal, cycles)", "extreme": "extreme (abs, jump, split)"}[pool]
        runs = [s for s in evaluation.scenarios if s.kind in POOLS[pool]]
        if not runs:
            continue
        shares = {s.name: evaluation.scores[(s.name, n)].overall.outlier_share for s in runs}
        missed = [f"{name} {pct(v)} %" for name, v in shares.items() if not v <= limit]
        worst = max(shares, key=lambda k: -1.0 if math.isnan(shares[k]) else shares[k])
        measured = f"worst {worst} {pct(shares[worst])} %" + (
            f"; missed on {', '.join(missed)}" if missed else ""
        )
        target = f"outliers <= {100 * limit:g} % on every {label} run (four wheels pooled)"
        checks.append(Check(target, measured, paper_text, not missed))
    return checks


def _correlation_checks(evaluation: Evaluation, n: int) -> list[Check]:
    """Pooled eq. 6 correlation on every wheel, normal and extreme pools."""
    checks = []
    for pool, limit, paper_text in (
        ("normal", TARGET_NORMAL_CORRELATION, "0.86-0.95"),
        ("extreme", TARGET_EXTREME_CORRELATION, "0.70-0.84"),
    ):
        if (pool, n) not in evaluation.pooled:
            continue
        values = evaluation.pooled[(pool, n)]
        low = [w.upper() for w, (c, _) in values.items() if c is None or c < limit]
        text = ", ".join(f"{w.upper()} {coefficient(c)}" for w, (c, _) in values.items())
        checks.append(
            Check(f"pooled eq. 6 >= {limit:.2f} on every wheel, {pool} runs", text, paper_text, not low)
        )
    return checks


def _time_to_band_check(evaluation: Evaluation, n: int, paper: PaperResults) -> Check:
    """Time to band (stays) on every run, wheel and braking; the first in-band sample beside it."""
    times = {s.name: evaluation.scores[(s.name, n)].worst_time_to_band for s in evaluation.scenarios}
    firsts = {s.name: evaluation.scores[(s.name, n)].worst_first_in_band for s in evaluation.scenarios}
    slow = [f"{k} {seconds(v)}" for k, v in times.items() if v is None or v >= TARGET_TIME_TO_BAND]
    slow_first = [f"{k} {seconds(v)}" for k, v in firsts.items() if v is None or v >= TARGET_TIME_TO_BAND]
    first_text = (
        f"first in-band sample: under {TARGET_TIME_TO_BAND} s on {len(firsts) - len(slow_first)} of "
        f"{len(firsts)} runs" + (f" (not on {', '.join(slow_first)})" if slow_first else "")
    )
    measured = (
        f"missed on {len(slow)} of {len(times)} runs: {', '.join(slow)}" if slow else "met on every run"
    )
    return Check(
        f"time to band (stays in band to the end of braking) < {TARGET_TIME_TO_BAND} s on every run, wheel and braking",
        f"{measured}; {first_text}",
        f"{paper.time_to_band[0]:g}-{paper.time_to_band[1]:g} s (Figs. 12-14)",
        not slow,
    )


def _jump_check(scenario: Scenario, score: RunScore) -> Check:
    """Every wheel of the jump run follows the change of road within TARGET_FOLLOW."""
    wheels = {w: s for w, s in score.wheels.items() if s.follows}
    met = bool(wheels) and all(
        s.time_to_follow is not None and s.time_to_follow <= TARGET_FOLLOW for s in wheels.values()
    )
    follows = ", ".join(
        f"{w.upper()} {seconds(s.time_to_follow)} (first {seconds(s.first_follow)})"
        for w, s in wheels.items()
    )
    return Check(
        f"{scenario.name}: every wheel follows the change of road within {TARGET_FOLLOW} s "
        "(in band from then to the end of braking)",
        follows or "no change during braking",
        "estimates below 0.2 about 1.5 s after the change (Fig. 18)",
        met,
    )


def _split_check(scenario: Scenario, score: RunScore) -> Check:
    """Left estimates in the left road's band, right ones in the right road's, judged by the median
    scored estimate of each wheel."""
    cells, met = [], True
    for w in WHEELS:
        truth, estimate = score.samples[w]
        if not truth.size:
            met = False
            cells.append(f"{w.upper()} no samples")
            continue
        median = float(np.median(estimate))
        lower, upper = band_limits(np.array([np.median(truth)]))
        inside = bool(lower[0] <= median <= upper[0])
        met &= inside
        cells.append(f"{w.upper()} {median:.2f}{'' if inside else ' (out of band)'}")
    return Check(
        f"{scenario.name}: median estimate of the left wheels in the left road's band, right in the right's",
        ", ".join(cells),
        "left 0.6-0.8, right mostly < 0.3 (Fig. 19)",
        met,
    )
