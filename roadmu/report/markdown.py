"""The Markdown report of ``roadmu evaluate``: our tables beside the paper's, the targets, the figures.

Percentages in the tables are outlier shares [%]; MAE in friction units [1]; times in s; eq. 6
coefficients as fractions (the paper prints them as %).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadmu.cosim.variants import VariantKey, default_input_set, label, title
from roadmu.evaluation import scoring
from roadmu.evaluation.catalogue import POOL_TITLES, POOLS, Evaluation
from roadmu.evaluation.metrics import band_limits
from roadmu.evaluation.paper_results import PaperResults, figure_of
from roadmu.evaluation.scoring import WHEELS, RunScore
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


@dataclass(frozen=True)
class ReportContext:
    """Where the runs came from and what the report links: ``figures`` maps scenario -> PNG path
    relative to the report; ``wall_time`` [s] of the whole evaluation."""

    vehicle_fmu: Path
    estimator_fmu: Path
    step: float
    figures: Mapping[str, str]
    wall_time: float | None = None
    weights_status: str | None = None
    weights_summary: str | None = None
    weight_hashes: Mapping[str, str] | None = None
    weight_training: Mapping[str, str] | None = None  # file name -> how it was trained (model card)


def _pct(share: float) -> str:
    return "–" if share is None or math.isnan(share) else f"{100 * share:.1f}"


def _seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.2f}"


def _coefficient(value: float | None) -> str:
    return "undef." if value is None else f"{value:.3f}"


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
        overall = _pct(score.overall.outlier_share)
        split = parts(scenario, score)
        if split:
            overall += " (" + " / ".join(f"{k} {_pct(v)}" for k, v in split.items()) + ")"
        coverage = np.nanmean([w.coverage for w in score.wheels.values()])
        rows.append(
            {
                "run": scenario.name,
                "fig.": f"{figure}" if figure else "–",
                "kind": scenario.kind,
                "road": f"{scenario.road}, {scenario.speed_kmh:g} km/h",
                **{w.upper(): _pct(score.wheels[w].score.outlier_share) for w in WHEELS},
                "all wheels": overall,
                "paper": _paper_outliers(
                    paper.outlier(figure, key if isinstance(key, int) else TARGET_INPUT_SET)
                ),
                "MAE": f"{score.overall.mae:.3f}" if score.overall.samples else "–",
                "time to band: stays / first": f"{_seconds(score.worst_time_to_band)} / {_seconds(score.worst_first_in_band)}",
                "valid": _pct(float(coverage)),
                "valid-only outliers": _pct(score.valid_overall.outlier_share),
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
            row[label(n)] = f"{_pct(score.outlier_share)} / {score.mae:.3f}" if score.samples else "–"
        rows.append(row)
    return rows


def markdown_table(rows: Sequence[Mapping[str, str]], align_left: int = 1) -> str:
    """A Markdown table of ``rows`` (same keys in each); the first ``align_left`` columns left-aligned."""
    if not rows:
        return "(no rows)\n"
    keys = list(rows[0])
    rule = ["---" if i < align_left else "---:" for i in range(len(keys))]
    lines = ["| " + " | ".join(keys) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(row[k] for k in keys) + " |" for row in rows]
    return "\n".join(lines) + "\n"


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
            coefficient, samples = evaluation.pooled[(pool, n)][w]
            row[f"ours {label(n)}, pooled"] = _coefficient(coefficient)
        for s in per_run:
            for n in evaluation.estimators:
                row[f"ours {label(n)}, {s.name} alone"] = _coefficient(
                    evaluation.scores[(s.name, n)].wheels[w].correlation
                )
        for f in figures:
            row[f"paper Fig. {f}"] = f"{paper.correlation[f][w] / 100:.2f}"
        if figures:
            values = [paper.correlation[f][w] / 100 for f in figures]
            row["paper range"] = f"{min(values):.2f}-{max(values):.2f}"
        rows.append(row)
    return rows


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
        missed = [f"{name} {_pct(v)} %" for name, v in shares.items() if not v <= limit]
        worst = max(shares, key=lambda k: -1.0 if math.isnan(shares[k]) else shares[k])
        measured = f"worst {worst} {_pct(shares[worst])} %" + (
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
        text = ", ".join(f"{w.upper()} {_coefficient(c)}" for w, (c, _) in values.items())
        checks.append(
            Check(f"pooled eq. 6 >= {limit:.2f} on every wheel, {pool} runs", text, paper_text, not low)
        )
    return checks


def _time_to_band_check(evaluation: Evaluation, n: int, paper: PaperResults) -> Check:
    """Time to band (stays) on every run, wheel and braking; the first in-band sample beside it."""
    times = {s.name: evaluation.scores[(s.name, n)].worst_time_to_band for s in evaluation.scenarios}
    firsts = {s.name: evaluation.scores[(s.name, n)].worst_first_in_band for s in evaluation.scenarios}
    slow = [f"{k} {_seconds(v)}" for k, v in times.items() if v is None or v >= TARGET_TIME_TO_BAND]
    slow_first = [f"{k} {_seconds(v)}" for k, v in firsts.items() if v is None or v >= TARGET_TIME_TO_BAND]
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
        f"{w.upper()} {_seconds(s.time_to_follow)} (first {_seconds(s.first_follow)})"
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


def _header_lines(evaluation: Evaluation, context: ReportContext) -> list[str]:
    """The report's title, what was run, the default input set and the weights' provenance."""
    out = ["# roadmu evaluation: the paper's section III on the open pipeline", ""]
    out.append(
        f"Closed-loop co-simulation of `{context.vehicle_fmu.name}` and `{context.estimator_fmu.name}` "
        f"(fmpy, {context.step * 1e3:g} ms communication step), every catalogue run, input sets "
        f"{', '.join(map(str, evaluation.input_sets))} as instances of the estimator in the same run"
        + (
            ", beside the model-based reference estimator (`FrictionEstimatorModelBased.fmu`: wheel-spin "
            "balance, load transfer, a Burckhardt curve fitted with forgetting; the bar a network must clear)."
            if len(evaluation.estimators) > len(evaluation.input_sets)
            else "."
        )
    )
    out += [
        "",
        f"**Default input set of the estimator FMUs: {default_input_set()}** (`input_set`'s start value; "
        "chosen on the foreign-vehicle suite's dev part, never on this catalogue or the suite's test part). "
        "Its estimates are the network's raised by the friction floor (a wheel that has used more friction "
        "than a road class allows is not on it; fmu_src/estimator/friction_floor.py), lowered by the friction "
        "ceiling (an axle whose wheels slip far at little used friction is on ice; friction_ceiling.py) and by "
        "the road memory (a rear wheel takes its front wheel's ice reading and floor of the same road; "
        "road_memory.py); the paper's sets 4-6 are their networks alone.",
    ]
    if context.weights_status:
        out += ["", f"**Weights: {context.weights_status}.** {context.weights_summary or ''}".rstrip()]
    if context.weight_hashes:
        out += [
            "",
            "Weight files: "
            + ", ".join(f"`{k}` sha256 `{v[:12]}`" for k, v in context.weight_hashes.items()),
        ]
    if context.weight_training:
        out += ["", "How each file was trained (model card):"]
        out += [f"- `{name}`: {text}" for name, text in context.weight_training.items()]
    if context.wall_time is not None:
        out += ["", f"Wall time of this evaluation: {context.wall_time:.1f} s."]
    return out


def render_report(evaluation: Evaluation, paper: PaperResults, context: ReportContext) -> str:
    """The whole report as Markdown."""
    out = _header_lines(evaluation, context)
    for n in target_sets(evaluation):
        out += _targets_section(target_checks(evaluation, paper, n), n)
    if len(evaluation.estimators) > 1:
        out += [
            "",
            "## Every estimator side by side",
            "",
            "Outliers [%] / MAE over the braking windows, four wheels pooled (details per estimator below).",
            "",
            markdown_table(comparison_rows(evaluation), align_left=2),
        ]
    out += ["", "## What is scored", "", _METHOD]
    for n in evaluation.estimators:
        out += ["", f"## Outliers, {title(n)} (Tables 3-5)", ""]
        if not isinstance(n, int):
            out += [
                f"The *paper* column holds the paper's {TARGET_INPUT_SET}-input classifier, for comparison.",
                "",
            ]
        out.append(markdown_table(outlier_rows(evaluation, n, paper), align_left=4))
    for pool in POOLS:
        if any(key[0] == pool for key in evaluation.pooled):
            table = 6 if pool == "normal" else 7
            out += ["", f"## Eq. 6 correlation, {POOL_TITLES[pool]}", ""]
            out.append(
                f"Ours: pooled over every scored sample of the {pool} runs evaluated here (Table {table}'s "
                "figures are per run; the paper gives them for the 6-input classifier only), per estimator."
            )
            out += ["", markdown_table(correlation_rows(evaluation, pool, paper))]
    out += _figures_section(evaluation, context)
    return "\n".join(out).rstrip() + "\n"


def _targets_section(checks: list[Check], n: int) -> list[str]:
    """The report's Targets section: how many are met, then each target with ours and the paper's figure."""
    if not checks:
        return []
    missed = [c for c in checks if not c.met]
    summary = f"{len(checks) - len(missed)} of {len(checks)} targets met."
    if missed:
        summary += " **Missed: " + "; ".join(c.target for c in missed) + ".**"
    rows = [
        {"target": c.target, "ours": c.measured, "paper": c.paper, "status": "met" if c.met else "**MISSED**"}
        for c in checks
    ]
    return [
        "",
        f"## Targets ({n}-input classifier"
        + (", the paper's" if n == TARGET_INPUT_SET else ", the FMU's default")
        + ")",
        "",
        summary,
        "",
        markdown_table(rows, align_left=4),
    ]


def _figures_section(evaluation: Evaluation, context: ReportContext) -> list[str]:
    """The report's Figures section, one subsection per plotted run in catalogue order."""
    if not context.figures:
        return []
    out = ["", "## Figures (the paper's layout)", ""]
    for scenario in evaluation.scenarios:
        if scenario.name in context.figures:
            figure = figure_of(scenario.paper)
            heading = f"### {scenario.name} (paper Fig. {figure})" if figure else f"### {scenario.name}"
            out += [
                heading,
                "",
                scenario.description,
                "",
                f"![{scenario.name}]({context.figures[scenario.name]})",
                "",
            ]
    return out


_METHOD = f"""\
- **Samples scored**: every sample of the braking windows, whatever the estimator's `mu_valid` flag says
  (what a consumer of `mu_hat` reads while braking is judged, and the estimator cannot narrow its own
  exam). The columns *valid* (share of window samples the estimator flags valid) and *valid-only
  outliers* show the other choice beside it.
- **Braking window** (eq. 1-4): a braking is a stretch where some wheel pressure is at least
  {scoring.BRAKE_PRESSURE_MIN:g} bar (pressure gaps under {scoring.RELEASE_GAP:g} s, e.g. ABS dumps, do not end it);
  V0 is the speed at its onset; its window (0.2 km/h < vx < 0.99 V0) runs from its first sample below
  0.99 V0 to its first sample at or below 0.2 km/h (so that a stopped car's speed noise cannot reopen
  it), brake-applied samples only. vx is the measured (noisy) speed the estimator sees.
- **Outlier**: an estimate outside the band of the true road mu under its wheel (ice below 0.2, snow
  0.2-0.5, asphalt above 0.8, +/- 0.1 elsewhere: roadmu/evaluation/metrics.py). *all wheels* pools the four
  wheels' samples (the paper gives one number per run); on the jump run it is also split by the
  highest / lowest true mu, on the split run by side, as Table 5 does.
- **MAE**: mean absolute error over the same samples, four wheels pooled.
- **Time to band** (*stays*, the definition the targets judge): from a braking onset until
  the estimate enters its band and stays there for the rest of that braking's window, down to
  0.2 km/h; the worst wheel and braking of the run ("never": some wheel is out of band on the last
  window sample). One 10 ms excursion just outside the band near standstill therefore counts. *first*:
  from the onset to the first in-band sample, the paper's "reached ... within" reading, shown beside
  it, not judged (on asphalt the estimator's default 0.9, held until its first estimate, is already
  in band). The jump check measures both from the change of the true mu under each wheel.
- **Eq. 6 correlation**: undefined on a run whose true mu under a wheel is constant, so it is pooled
  per wheel over every scored sample of the normal-braking runs (kinds normal + cycles) and of the
  extreme runs (abs + jump + split); each sample weighs the same, so long runs weigh more. Per-run
  values are shown where they are defined (the jump run).
- **Paper numbers**: transcribed once from Tables 3-7 (roadmu/evaluation/paper_results.toml). The paper scores
  field data with its own (unstated) sample selection; ours are simulated runs of the catalogue."""


def write_report(
    evaluation: Evaluation, paper: PaperResults, context: ReportContext, path: str | Path
) -> Path:
    """Write the report to ``path`` (Markdown); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_report(evaluation, paper, context))
    return path
