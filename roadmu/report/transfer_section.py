"""The report's section on vehicles not seen in training: the foreign suite's targets, families and
runs (roadmu.evaluation.transfer) as Markdown, with the bar chart of roadmu.report.transfer_plot."""

from __future__ import annotations

from roadmu.evaluation.transfer import DECEL_BASELINE, TransferResult, family_rows, run_rows, target_rows
from roadmu.report.cells import markdown_table

PLOT_PATH = "figures/foreign_outliers.png"  # the section's bar chart, relative to the report's folder


def markdown_section(result: TransferResult, part: str | None) -> str:
    """The report's section 'vehicles not seen in training'."""
    which = {None: "both parts", "dev": "the dev part", "test": "the test part"}[part]
    vehicles = sorted({result.suite.vehicle[s.name] for s in result.evaluation.scenarios})
    lines = [
        "## Vehicles not seen in training (foreign-vehicle suite)",
        "",
        f"`training/foreign.toml`, {which}: {len(result.evaluation.scenarios)} runs of "
        f"{', '.join(vehicles)}. Vehicles, the Burckhardt and TMsimple tyre laws, the slip-target and "
        "slow-cycling ABS logics, wheel-speed quantisation and signals held at a bus period never appear in "
        "the training fleet (each vehicle's description says which it has); "
        "about 1 % rolling-radius error per wheel and a mass-estimate error are not told to the estimator, "
        "which is told each vehicle's data-sheet calibration where it has the parameters. Scored by the "
        "same code as the catalogue's tables (roadmu.evaluation.scoring). The dev part is for design decisions; the test part gives the "
        f"reported figures. `{DECEL_BASELINE}`: the smoothed deceleration over g, scored the same way.",
        "",
    ]
    for vehicle in vehicles:
        lines.append(f"- `{vehicle}`: {result.suite.descriptions[vehicle]}")
    lines += ["", "### Targets", "", markdown_table(target_rows(result), align_left=3)]
    lines += ["", "### Per family", "", markdown_table(family_rows(result), align_left=2)]
    lines += ["", "### Per run", "", f"![outliers per run]({PLOT_PATH})", ""]
    lines += [markdown_table(run_rows(result), align_left=6)]
    return "\n".join(lines)
