"""The Markdown report of ``roadmu evaluate``: our tables beside the paper's, the targets, the figures.

Percentages in the tables are outlier shares [%]; MAE in friction units [1]; times in s; eq. 6
coefficients as fractions (the paper prints them as %).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from roadmu.cosim.variants import default_input_set, title
from roadmu.evaluation import scoring
from roadmu.evaluation.catalogue import POOL_TITLES, POOLS, Evaluation
from roadmu.evaluation.paper_results import PaperResults, figure_of
from roadmu.report.cells import markdown_table
from roadmu.report.tables import comparison_rows, correlation_rows, outlier_rows
from roadmu.report.targets import TARGET_INPUT_SET, Check, target_checks, target_sets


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
