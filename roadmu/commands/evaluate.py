"""``roadmu evaluate``: the paper's section III on the open pipeline, as tables, figures and a report.

Runs every catalogue scenario as a closed co-simulation of VehicleDynamics.fmu and the friction
estimator FMUs (the network once per input set and the model-based reference estimator
FrictionEstimatorModelBased.fmu, all in the same run, in fresh worker processes), scores every
estimator's estimates as the paper's Tables 3-7 do, with the paper's numbers beside ours, and writes
OUT/report.md, OUT/figures/<scenario>.png, OUT/outliers_<variant>.csv (6-input, model-based, ...)
and OUT/scores.json.

``--suite foreign`` scores the foreign-vehicle suite (training/foreign.toml: vehicles and a tyre law
never seen in training) with the same code and writes its section "vehicles not seen in training"
(OUT/foreign.md, OUT/foreign_runs.csv, OUT/foreign_families.csv); ``--suite all`` does both and puts
that section into OUT/report.md too. ``--part dev`` is the part for design decisions, ``--part test``
(the default) the one whose figures are reported.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

from roadmu.commands.arguments import (
    add_command,
    add_estimator_fmu_option,
    add_vehicle_dynamics_option,
    add_vehicle_fmu_options,
    default_fmu,
    foreign_vehicle,
    positive_int,
)
from roadmu.cosim.batch import BatchError, RunSetup, default_jobs, estimator_column, run_scenarios
from roadmu.cosim.variants import MODEL_BASED, MODEL_BASED_FMU_NAME, label, model_based_variant
from roadmu.estimator.estimator import INPUT_SETS
from roadmu.estimator.network import WEIGHTS_DIR
from roadmu.evaluation.catalogue import Evaluation, evaluate_records
from roadmu.evaluation.paper_results import load_paper_results
from roadmu.evaluation.scoring import WHEELS
from roadmu.evaluation.transfer import (
    TransferResult,
    family_rows,
    run_rows,
    score_suite,
    summary_text,
)
from roadmu.fmi import fmu_info
from roadmu.report.markdown import ReportContext, write_report
from roadmu.report.plots import EstimateSet, save_run_plot
from roadmu.report.tables import outlier_rows
from roadmu.report.targets import target_checks, target_sets
from roadmu.report.transfer_plot import save_transfer_plot
from roadmu.report.transfer_section import PLOT_PATH, markdown_section
from roadmu.scenarios import UnknownScenarioError, get_scenario, scenario_names
from roadmu.scenarios.catalogue import vehicle_default
from roadmu.scenarios.foreign import foreign_suite

INPUT_SET_LABELS = {
    4: r"4-input ($V_0, dV_x, \sigma_i, m_v$)",
    5: r"5-input ($V_0, dV_x, \sigma_i, m_v, P_i$)",
    6: r"6-input ($V_0, dV_x, \sigma_i, m_v, P_i, dP_i$)",
    7: r"7-input set (the 6 + $\mu_{used}$, $F_b/F_z$, force-slip slope, adapted slip)",
    MODEL_BASED: "model-based reference (wheel-spin balance, Burckhardt fit)",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "evaluate", "score every catalogue run against the paper's tables", __doc__
    )
    parser.add_argument(
        "--input-set",
        choices=(*map(str, INPUT_SETS), "all"),
        default="all",
        help="network(s) to evaluate: the paper's Fig. 1 (4, 5, 6) or the physics set 7 (default: %(default)s)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("out/report"), help="output folder (default: %(default)s)"
    )
    add_estimator_fmu_option(parser)
    parser.add_argument(
        "--model-based",
        type=Path,
        default=None,
        help=f"model-based reference estimator FMU (default: {MODEL_BASED_FMU_NAME} beside --fmu)",
    )
    parser.add_argument("--no-model-based", action="store_true", help="score the network's input sets only")
    add_vehicle_dynamics_option(parser)
    parser.add_argument(
        "--scenarios",
        default=None,
        help="comma-separated catalogue runs (default: all; see roadmu scenarios)",
    )
    parser.add_argument(
        "--jobs", type=positive_int, default=default_jobs(), help="worker processes (default: %(default)s)"
    )
    parser.add_argument(
        "--suite",
        choices=("catalogue", "foreign", "all"),
        default="catalogue",
        help="the paper's catalogue, the foreign-vehicle suite, or both (default: %(default)s)",
    )
    parser.add_argument(
        "--part",
        choices=("dev", "test", "all"),
        default="test",
        help="foreign suite part: dev for design decisions, test for reported figures (default: %(default)s)",
    )
    add_vehicle_fmu_options(parser)
    parser.set_defaults(func=run, parser=parser)


def selected_scenarios(text: str | None) -> list[str]:
    """Scenario names from a comma-separated list (None: the whole catalogue); unknown names raise."""
    if text is None:
        return scenario_names()
    names = [n.strip() for n in text.split(",") if n.strip()]
    for name in names:
        get_scenario(name)
    return names


def _plot_sets(kind: str, estimators: tuple) -> tuple:
    # Figs. 7-11 (normal braking) show the three classifiers; Figs. 12-19 the 6-input one only;
    # the model-based reference gets its own panel on every run.
    networks = tuple(n for n in estimators if isinstance(n, int))
    shown = networks if kind == "normal" or 6 not in networks else (6,)
    return (*shown, *(n for n in estimators if not isinstance(n, int)))


def write_figures(evaluation: Evaluation, records: dict, out: Path) -> dict[str, str]:
    """One PNG per scenario in OUT/figures; scenario -> path relative to OUT."""
    figures = {}
    for scenario in evaluation.scenarios:
        record = records[scenario.name]
        sets = [
            EstimateSet(
                INPUT_SET_LABELS[n],
                record["time"],
                {w: record[estimator_column(n, f"mu_hat_{w}")] for w in WHEELS},
            )
            for n in _plot_sets(scenario.kind, evaluation.estimators)
        ]
        path = save_run_plot(
            record,
            out / "figures" / f"{scenario.name}.png",
            sets,
            title=f"{scenario.name} ({scenario.paper}): {scenario.road}, {scenario.speed_kmh:g} km/h",
            wheel_radius=float(scenario.parameters.get("wheel_radius", vehicle_default("wheel_radius"))),
        )
        figures[scenario.name] = path.relative_to(out).as_posix()
    return figures


def write_tables(evaluation: Evaluation, out: Path) -> list[Path]:
    """OUT/outliers_<variant>.csv (the report's Tables 3-5 cells, per estimator) and OUT/scores.json."""
    paper = load_paper_results()
    written = []
    for n in evaluation.estimators:
        rows = outlier_rows(evaluation, n, paper)
        path = out / f"outliers_{label(n)}.csv"
        with path.open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        written.append(path)
    path = out / "scores.json"
    path.write_text(json.dumps(evaluation.as_dict(), indent=1) + "\n")
    written.append(path)
    return written


def write_foreign(result: TransferResult, part: str | None, out: Path) -> tuple[str, list[Path]]:
    """The foreign suite's section and CSV tables in OUT; returns (section, written paths)."""
    section = markdown_section(result, part)
    written = []
    for name, rows in (("foreign_runs.csv", run_rows(result)), ("foreign_families.csv", family_rows(result))):
        path = out / name
        with path.open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        written.append(path)
    written.append(save_transfer_plot(result, out / PLOT_PATH))
    path = out / "foreign.md"
    path.write_text(
        "# roadmu evaluation: vehicles not seen in training\n\n"
        + section.split("\n", 1)[1].lstrip("\n")
        + "\n"
    )
    return section, [*written, path]


def run_foreign(args: argparse.Namespace, input_sets: tuple[int, ...]) -> tuple[str, list[Path]] | int:
    """Simulate and score the foreign suite's part; its section and files, or an exit code."""
    part = None if args.part == "all" else args.part
    suite = foreign_suite().select(part)
    names = list(suite.scenarios)
    if args.scenarios is not None:
        names = [n.strip() for n in args.scenarios.split(",") if n.strip()]
        unknown = [n for n in names if n not in suite.scenarios]
        if unknown:
            print(
                f"roadmu evaluate: error: unknown foreign run(s) {', '.join(unknown)}; known: "
                f"{', '.join(suite.scenarios)}",
                file=sys.stderr,
            )
            return 2
    references = (model_based_variant(args.model_based),) if args.model_based else ()
    setup = RunSetup(args.vehicle_dynamics, args.fmu, input_sets, suite="foreign", references=references)
    try:
        records = run_scenarios(setup, names, jobs=args.jobs)
    except BatchError as error:
        print(f"roadmu evaluate: {error}", file=sys.stderr)
        return 1
    result = score_suite(records, [e.key for e in setup.estimators], suite)
    args.out.mkdir(parents=True, exist_ok=True)
    print(summary_text(result, part))
    return write_foreign(result, part, args.out)


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    input_sets = INPUT_SETS if args.input_set == "all" else (int(args.input_set),)
    foreign, _ = foreign_vehicle(args.parser, args)  # checks the map before any run
    vehicle = foreign or args.vehicle_dynamics
    default_model_based = args.fmu.parent / MODEL_BASED_FMU_NAME
    args.model_based = None if args.no_model_based else (args.model_based or default_model_based)
    misuse = _misuse(args, vehicle, foreign)
    if misuse is not None:
        print(f"roadmu evaluate: error: {misuse}", file=sys.stderr)
        return 2
    if args.suite == "foreign":
        outcome = run_foreign(args, input_sets)
        if isinstance(outcome, int):
            return outcome
        for path in outcome[1]:
            print(f"wrote {path}")
        print(f"evaluate: foreign suite in {time.perf_counter() - started:.1f} s wall time")
        return 0
    names = selected_scenarios(args.scenarios)  # checked by _misuse
    _note_stale_weights(args.fmu)
    references = (model_based_variant(args.model_based),) if args.model_based else ()
    signals = args.signals if foreign else None
    setup = RunSetup(vehicle, args.fmu, input_sets, vehicle_signals=signals, references=references)
    try:
        records = run_scenarios(setup, names, jobs=args.jobs)
    except BatchError as error:
        print(f"roadmu evaluate: {error}", file=sys.stderr)
        return 1
    simulated = time.perf_counter() - started
    estimators = tuple(e.key for e in setup.estimators)
    evaluation = evaluate_records([get_scenario(n) for n in names], records, estimators)
    args.out.mkdir(parents=True, exist_ok=True)
    figures = write_figures(evaluation, records, args.out)
    written = write_tables(evaluation, args.out)
    wall_time = time.perf_counter() - started
    context = _report_context(vehicle, args.fmu, setup.step, figures, wall_time)
    report = write_report(evaluation, load_paper_results(), context, args.out / "report.md")
    if args.suite == "all":
        outcome = run_foreign(args, input_sets)
        if isinstance(outcome, int):
            return outcome
        written += _insert_foreign(report, *outcome)
    print_scores(evaluation)
    for path in (*written, report):
        print(f"wrote {path}")
    print(f"wrote {len(figures)} figures to {args.out / 'figures'}")
    print(
        f"evaluate: {len(names)} runs x {len(estimators)} estimators in {wall_time:.1f} s wall time "
        f"({simulated:.1f} s co-simulation, {setup.step * 1e3:g} ms steps, {args.jobs} worker processes)"
    )
    return 0


def _misuse(args: argparse.Namespace, vehicle: Path, foreign: Path | None) -> str | None:
    """What is wrong with the command line (exit 2), or None."""
    if foreign is not None and args.suite != "catalogue":
        return "--vehicle-fmu runs the catalogue only (the foreign suite sets VehicleDynamics' own car parameters)"
    for fmu in (vehicle, args.fmu, *([args.model_based] if args.model_based else [])):
        if not default_fmu(fmu).exists():
            return f"{fmu} not found; build the FMUs with: python build.py"
    if args.suite == "all" and args.scenarios is not None:
        return "--scenarios picks runs of one suite; use --suite catalogue or foreign"
    if args.suite == "catalogue":
        try:
            selected_scenarios(args.scenarios)
        except UnknownScenarioError as error:
            return str(error)
    return None


def _note_stale_weights(fmu: Path) -> None:
    """Say so when ``fmu`` ships other weights than the repository's (an old build)."""
    stale = fmu_info.stale_weights(fmu, WEIGHTS_DIR)
    if stale:
        print(
            f"note: {fmu} ships other weights than {WEIGHTS_DIR} ({', '.join(stale)}): an old build? "
            "Rebuild with: python build.py"
        )


def _report_context(
    vehicle: Path, fmu: Path, step: float, figures: dict[str, str], wall_time: float
) -> ReportContext:
    """What the report states about the run: the FMUs, step [s], figures, wall time [s], weights."""
    card = fmu_info.model_card(fmu) or {}
    return ReportContext(
        vehicle_fmu=vehicle,
        estimator_fmu=fmu,
        step=step,
        figures=figures,
        wall_time=wall_time,
        weights_status=card.get("status"),
        weights_summary=card.get("summary"),
        weight_hashes=fmu_info.weight_hashes(fmu),
        weight_training=_weight_training(card),
    )


def _weight_training(card: dict) -> dict[str, str]:
    """Per weight file of a model card: its epochs, loss and target, as the card states them."""
    lines = {}
    for name, entry in sorted(card.get("files", {}).items()):
        if "loss" in entry and "target" in entry:
            lines[name] = f"{entry['epochs']} epochs, {entry['loss']} error, target: {entry['target']}"
    return lines


def _insert_foreign(report: Path, section: str, files: list[Path]) -> list[Path]:
    """Put the foreign suite's section into the report, before its figures; return its files."""
    text = report.read_text()
    head, marker, tail = text.partition("\n## Figures")
    report.write_text(head.rstrip() + "\n\n" + section + "\n" + marker + tail)
    return files


def print_scores(evaluation: Evaluation) -> None:
    """Each estimator's outliers, MAE and time to band per run beside the paper's, and the targets."""
    paper = load_paper_results()
    for n in evaluation.estimators:
        print(f"{label(n)}: outliers [%] per run (all wheels), paper, MAE, time to band [s]")
        for row in outlier_rows(evaluation, n, paper):
            print(
                f"  {row['run']:15s} {row['all wheels']:>30s}  paper {row['paper']:>22s}  MAE {row['MAE']}"
                f"  time to band (stays / first) {row['time to band: stays / first']}"
            )
    for n in target_sets(evaluation):
        print(f"targets, {label(n)}:")
        for check in target_checks(evaluation, paper, n):
            print(f"  {'met   ' if check.met else 'MISSED'} {check.target}: {check.measured}")
