"""A sweep's outputs: the case table (CSV, and Parquet when pyarrow is installed), one degradation
plot per axis and a short Markdown summary.

Plots and summary pool each axis value over the sweep's scenarios the way the paper's tables pool
samples: the outlier share and the MAE over every scored sample of every scenario (a long run
weighs more than a short one), one line per estimator.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)

from roadmu.sweep.case import METRICS  # noqa: E402
from roadmu.sweep.spec import Axis, Sweep  # noqa: E402

COLUMNS = ("axis", "value", "scenario", "kind", "estimator", *METRICS, "case")


def write_table(rows: Sequence[dict], out: Path) -> list[Path]:
    """OUT/cases.csv (empty cell: undefined, see roadmu.sweep.case.case_metrics) and, with pyarrow,
    OUT/cases.parquet (null for the same cells)."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "cases.csv"
    with path.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(COLUMNS))
        writer.writeheader()
        writer.writerows({k: ("" if row[k] is None else row[k]) for k in COLUMNS} for row in rows)
    written = [path]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    table = pa.Table.from_pylist([{k: row[k] for k in COLUMNS} for row in rows])
    pq.write_table(table, out / "cases.parquet")
    return [*written, out / "cases.parquet"]


def pooled(
    rows: Sequence[dict], target: str, value: float, estimator: str
) -> tuple[float, float, int] | None:
    """(outliers [%], MAE [1], samples) of one axis value and estimator, pooled over the scenarios."""
    chosen = [r for r in rows if r["axis"] == target and r["value"] == value and r["estimator"] == estimator]
    chosen = [r for r in chosen if r["samples"]]
    samples = sum(r["samples"] for r in chosen)
    if not samples:
        return None
    outliers = sum(r["outliers_pct"] * r["samples"] for r in chosen) / samples
    mae = sum(r["mae"] * r["samples"] for r in chosen) / samples
    return outliers, mae, samples


def axis_file(index: int, axis: Axis) -> str:
    return f"axis{index}_{axis.target.replace('.', '_')}.png"


def save_axis_plot(sweep: Sweep, rows: Sequence[dict], index: int, path: Path) -> Path:
    """Outliers and MAE against the axis value, one line per estimator, the baseline dashed."""
    axis = sweep.axes[index]
    values = sorted(set(axis.values))
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    for estimator in sweep.estimators:
        points = [(v, pooled(rows, axis.target, v, estimator.name)) for v in values]
        points = [(v, p) for v, p in points if p is not None]
        xs = [v for v, _ in points]
        top.plot(xs, [p[0] for _, p in points], marker="o", label=estimator.label)
        bottom.plot(xs, [p[1] for _, p in points], marker="o", label=estimator.label)
    for panel in (top, bottom):
        panel.axvline(sweep.baseline(axis), color="grey", linestyle="--", linewidth=0.8)
        panel.grid(alpha=0.3)
    top.set_ylabel("outliers [%]")
    bottom.set_ylabel("MAE [1]")
    bottom.set_xlabel(f"{axis.label} [{axis.unit}]")
    top.set_title(f"{axis.label}: {len(sweep.scenarios)} runs pooled (dashed: baseline)", fontsize=10)
    top.legend(fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def write_summary(sweep: Sweep, rows: Sequence[dict], out: Path, command: str, timing: str) -> Path:
    """OUT/summary.md: what was swept, and per axis the pooled outliers / MAE of every estimator."""
    lines = [
        f"# Sweep {sweep.path.stem}",
        "",
        sweep.description,
        "",
        f"Made by `{command}` ({timing}).",
        "",
        f"- Runs ({len(sweep.scenarios)}): {', '.join(s.name for s in sweep.scenarios)}",
        "- Estimators: "
        + "; ".join(f"{e.label} ({e.fmu.name}, {dict(e.parameters)})" for e in sweep.estimators),
        f"- Cases: {len(sweep.rows)} table rows, {len(sweep.cases)} distinct simulations; "
        f"communication step {sweep.step * 1e3:g} ms unless an axis sets it",
        "- Each cell: outliers [%] / MAE over every braking-window sample of the four wheels, pooled "
        "over the runs (roadmu.evaluation.scoring, as in `roadmu evaluate`); table: cases.csv",
        "",
    ]
    for index, axis in enumerate(sweep.axes):
        baseline = sweep.baseline(axis)
        lines += [
            f"## {axis.label} [{axis.unit}]",
            "",
            f"![{axis.label}](plots/{axis_file(index, axis)})",
            "",
        ]
        lines.append("| value | " + " | ".join(e.label for e in sweep.estimators) + " |")
        lines.append("|---:|" + "---:|" * len(sweep.estimators))
        for value in sorted(set(axis.values)):
            cells = []
            for estimator in sweep.estimators:
                point = pooled(rows, axis.target, value, estimator.name)
                cells.append("n/a" if point is None else f"{point[0]:.1f} / {point[1]:.3f}")
            mark = " (baseline)" if value == baseline else ""
            lines.append(f"| {value:g}{mark} | " + " | ".join(cells) + " |")
        lines.append("")
        lines += _worst_lines(sweep, rows, axis, baseline)
    path = out / "summary.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _worst_lines(sweep: Sweep, rows: Sequence[dict], axis: Axis, baseline: float) -> list[str]:
    if baseline not in axis.values:
        return []
    lines = []
    for estimator in sweep.estimators:
        base = pooled(rows, axis.target, baseline, estimator.name)
        points = [(v, pooled(rows, axis.target, v, estimator.name)) for v in axis.values]
        points = [(v, p) for v, p in points if p is not None and v != baseline]
        if base is None or not points:
            continue
        value, worst = max(points, key=lambda item: item[1][0])
        lines.append(
            f"- {estimator.label}: worst at {value:g} {axis.unit}, {worst[0]:.1f} % outliers "
            f"({worst[0] - base[0]:+.1f} points against the baseline), MAE {worst[1]:.3f} ({worst[1] - base[1]:+.3f})"
        )
    return [*lines, ""] if lines else []


def write_outputs(sweep: Sweep, rows: Sequence[dict], out: Path, command: str, timing: str) -> list[Path]:
    """Table, plots and summary; returns the files written."""
    written = write_table(rows, out)
    for index, axis in enumerate(sweep.axes):
        written.append(save_axis_plot(sweep, rows, index, out / "plots" / axis_file(index, axis)))
    written.append(write_summary(sweep, rows, out, command, timing))
    return written
