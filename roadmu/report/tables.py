"""The report's tables: the paper's Tables 3-5 (outliers per run and wheel) and 6-7 (eq. 6 correlation)
beside ours, and every estimator variant side by side; rows of text cells keyed by column title."""

from __future__ import annotations

import numpy as np

from roadmu.cosim.variants import VariantKey, label
from roadmu.evaluation.catalogue import POOLS, Evaluation
from roadmu.evaluation.paper_results import PaperResults, figure_of
from roadmu.evaluation.scoring import WHEELS, RunScore
from roadmu.report.cells import coefficient, pct, seconds
from roadmu.report.targets import TARGET_INPUT_SET
from roadmu.scenarios import Scenario


def _paper_outliers(value) -> str:
    if value is None:
        return "–"
    if isinstance(value, dict):
        return " / ".join(f"{v:g} ({k})" for k, v in value.items())
    return f"{value:g}"


def parts(scenario: Scenario, score: RunScore) -> dict[str, float]:
    """Outlier shares of the parts the paper splits a run into: left / right on the split road,
    high / low (highest and lowest true mu) where the true mu changes."""
    if scenario.kind == "split":
        return {side: s.outlier_share for side, s in score.by_side.items()}
    if len(score.by_surface) > 1:
        surfaces = list(score.by_surface.values())
        return {"high": surfaces[-1].outlier_share, "low": surfaces[0].outlier_share}
    return {}


def outlier_rows(evaluation: Evaluation, key: VariantKey, paper: PaperResults) -> list[dict[str, str]]:
    """One row per scenario of the Tables 3-5 layout for estimator variant ``key`` (an input set or
    the model-based reference, whose "paper" cells are the paper's 6-input classifier's), as text
    cells keyed by column title."""
    rows = []
    for scenario in evaluation.scenarios:
        score = evaluation.scores[(scenario.name, key)]
        figure = figure_of(scenario.paper)
        overall = pct(score.overall.outlier_share)
        split = parts(scenario, score)
        if split:
            overall += " (" + " / ".join(f"{k} {pct(v)}" for k, v in split.items()) + ")"
        coverage = np.nanmean([w.coverage for w in score.wheels.values()])
        rows.append(
            {
                "run": scenario.name,
                "fig.": f"{figure}" if figure else "–",
                "kind": scenario.kind,
                "road": f"{scenario.road}, {scenario.speed_kmh:g} km/h",
                **{w.upper(): pct(score.wheels[w].score.outlier_share) for w in WHEELS},
                "all wheels": overall,
                "paper": _paper_outliers(
                    paper.outlier(figure, key if isinstance(key, int) else TARGET_INPUT_SET)
                ),
                "MAE": f"{score.overall.mae:.3f}" if score.overall.samples else "–",
                "time to band: stays / first": f"{seconds(score.worst_time_to_band)} / {seconds(score.worst_first_in_band)}",
                "valid": pct(float(coverage)),
                "valid-only outliers": pct(score.valid_overall.outlier_share),
                "samples": f"{score.overall.samples}",
            }
        )
    return rows


def comparison_rows(evaluation: Evaluation) -> list[dict[str, str]]:
    """One row per scenario: outliers [%] / MAE of every estimator variant side by side."""
    rows = []
    for scenario in evaluation.scenarios:
        row = {"run": scenario.name, "kind": scenario.kind}
        for n in evaluation.estimators:
            score = evaluation.scores[(scenario.name, n)].overall
            row[label(n)] = f"{pct(score.outlier_share)} / {score.mae:.3f}" if score.samples else "–"
        rows.append(row)
    return rows


def correlation_rows(evaluation: Evaluation, pool: str, paper: PaperResults) -> list[dict[str, str]]:
    """Tables 6 / 7: per wheel, our pooled eq. 6 per input set, then the paper's per-figure values."""
    members = [s for s in evaluation.scenarios if s.kind in POOLS[pool]]
    figures = [f for f in (figure_of(s.paper) for s in members) if f in paper.correlation]
    per_run = [
        s
        for s in members
        if any(
            evaluation.scores[(s.name, n)].wheels[w].correlation is not None
            for n in evaluation.estimators
            for w in WHEELS
        )
    ]
    rows = []
    for w in WHEELS:
        row = {"wheel": w.upper()}
        for n in evaluation.estimators:
            value, _ = evaluation.pooled[(pool, n)][w]
            row[f"ours {label(n)}, pooled"] = coefficient(value)
        for s in per_run:
            for n in evaluation.estimators:
                row[f"ours {label(n)}, {s.name} alone"] = coefficient(
                    evaluation.scores[(s.name, n)].wheels[w].correlation
                )
        for f in figures:
            row[f"paper Fig. {f}"] = f"{paper.correlation[f][w] / 100:.2f}"
        if figures:
            values = [paper.correlation[f][w] / 100 for f in figures]
            row["paper range"] = f"{min(values):.2f}-{max(values):.2f}"
        rows.append(row)
    return rows
