"""``roadmu regress``: re-run the golden results of the friction-estimator FMU and report any drift.

Runs every catalogue scenario in closed loop (VehicleDynamics.fmu + one estimator instance per input
set, in fresh worker processes) with the settings of the reference folder, and compares every
estimator output with its reference CSV in a tolerance tube (see roadmu/evaluation/regression.py). Prints each
drift (run, variable, time of the first violation, largest deviation) and exits 1 on any drift,
2 on a usage error, 0 otherwise.

After a deliberate change of the estimator, its weights, the vehicle or the catalogue, regenerate the
references and commit them with the change:

    python build.py && roadmu regress --update
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from roadmu import paths
from roadmu.commands.arguments import (
    add_command,
    add_estimator_fmu_option,
    add_vehicle_dynamics_option,
    default_fmu,
    positive_int,
)
from roadmu.cosim.batch import BatchError, RunSetup, default_jobs, run_scenarios
from roadmu.estimator.network import WEIGHTS_DIR
from roadmu.evaluation.regression import (
    REFERENCE_DIR,
    SETTINGS_NAME,
    UPDATE_COMMAND,
    Drift,
    Settings,
    Tolerance,
    compare,
    read_reference,
    read_settings,
    reference_path,
    reference_table,
    write_reference,
    write_settings,
)
from roadmu.fmi import fmu_info
from roadmu.scenarios import UnknownScenarioError, get_scenario, scenario_names


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(subparsers, "regress", "compare the estimator FMU with its golden results", __doc__)
    parser.add_argument(
        "--update",
        action="store_true",
        help="regenerate the references from the given FMUs instead of comparing",
    )
    parser.add_argument(
        "--fmu-dir",
        type=Path,
        default=paths.FMU_DIR,
        help="folder with VehicleDynamics.fmu and FrictionEstimator.fmu (default: %(default)s)",
    )
    add_estimator_fmu_option(parser, None, "estimator FMU to test instead of FMU_DIR/FrictionEstimator.fmu")
    add_vehicle_dynamics_option(
        parser, None, "the VehicleDynamics FMU instead of FMU_DIR/VehicleDynamics.fmu"
    )
    parser.add_argument(
        "--references", type=Path, default=REFERENCE_DIR, help="reference folder (default: %(default)s)"
    )
    parser.add_argument(
        "--scenarios",
        default=None,
        help="comma-separated runs to compare (default: every run of the references)",
    )
    parser.add_argument(
        "--jobs", type=positive_int, default=default_jobs(), help="worker processes (default: %(default)s)"
    )
    parser.set_defaults(func=run)


def _fmus(args: argparse.Namespace) -> tuple[Path, Path]:
    vehicle = args.vehicle_dynamics or default_fmu(args.fmu_dir / "VehicleDynamics.fmu")
    estimator = args.fmu or default_fmu(args.fmu_dir / "FrictionEstimator.fmu")
    return vehicle, estimator


def _notes(settings: Settings, vehicle: Path, estimator: Path) -> list[str]:
    """Why outputs may have drifted: the FMUs differ from those the references were made with."""
    notes = []
    hashes = fmu_info.weight_hashes(estimator)
    changed = sorted(k for k in settings.weights_sha256 if hashes.get(k) != settings.weights_sha256[k])
    if hashes and changed:
        notes.append(f"the estimator's weights differ from the references' ({', '.join(changed)})")
    elif fmu_info.guid(estimator) != settings.estimator_guid:
        notes.append("the estimator FMU differs from the references' (GUID)")
    if fmu_info.guid(vehicle) != settings.vehicle_guid:
        notes.append(
            "the vehicle FMU differs from the references' (GUID): its changes move the estimates too"
        )
    return notes


def update(args: argparse.Namespace, vehicle: Path, estimator: Path) -> int:
    if args.scenarios:
        print("roadmu regress: error: --update regenerates every run; drop --scenarios", file=sys.stderr)
        return 2
    stale = fmu_info.stale_weights(estimator, WEIGHTS_DIR)
    if stale:
        print(
            f"roadmu regress: error: {estimator} ships other weights than {WEIGHTS_DIR} ({', '.join(stale)}); "
            f"rebuild it first: {UPDATE_COMMAND}",
            file=sys.stderr,
        )
        return 2
    settings_path = args.references / SETTINGS_NAME
    old = read_settings(settings_path) if settings_path.exists() else Settings()
    card = fmu_info.model_card(estimator) or {}
    settings = Settings(
        step=old.step,
        decimation=old.decimation,
        input_sets=old.input_sets,
        scenarios=tuple(scenario_names()),
        tolerance=old.tolerance,
        estimator_guid=fmu_info.guid(estimator),
        vehicle_guid=fmu_info.guid(vehicle),
        weights_status=str(card.get("status", "")),
        weights_sha256=fmu_info.weight_hashes(estimator),
    )
    records = run_scenarios(
        RunSetup(vehicle, estimator, settings.input_sets, settings.step, settings.decimation),
        settings.scenarios,
        jobs=args.jobs,
    )
    for stale in args.references.glob("*_ref.csv"):
        if stale.name.removesuffix("_ref.csv") not in settings.scenarios:
            stale.unlink()
            print(f"removed {stale} (no such run in the catalogue)")
    size = 0
    for name, record in records.items():
        path = write_reference(
            reference_path(args.references, name), reference_table(record, settings.input_sets)
        )
        size += path.stat().st_size
    write_settings(settings_path, settings)
    print(f"wrote {len(records)} references ({size / 1e6:.1f} MB) and {settings_path}")
    print(f"weights: {settings.weights_status or 'no model card'}; commit the references with the change")
    return 0


def _run_names(args: argparse.Namespace, settings: Settings) -> list[str] | None:
    """The runs to compare: ``--scenarios`` or every run of the references; None (error printed) if unknown."""
    if not args.scenarios:
        return list(settings.scenarios)
    names = [n.strip() for n in args.scenarios.split(",") if n.strip()]
    unknown = [n for n in names if n not in settings.scenarios]
    if unknown:
        print(f"roadmu regress: error: no reference for {', '.join(unknown)}", file=sys.stderr)
        return None
    return names


def _compare_runs(
    args: argparse.Namespace, settings: Settings, names: list[str], records: dict
) -> tuple[list[Drift], int]:
    """The drifts of every run against its reference file, and the number of outputs compared."""
    problems: list[Drift] = []
    variables = 0
    for name in names:
        path = reference_path(args.references, name)
        if not path.exists():
            problems.append(
                Drift(name, "-", None, float("nan"), 0, 0, reason=f"{path.name} missing; {UPDATE_COMMAND}")
            )
            continue
        reference = read_reference(path)
        variables += len(reference.dtype.names) - 1
        problems += compare(
            name, reference_table(records[name], settings.input_sets), reference, settings.tolerance
        )
    return problems, variables


def check(args: argparse.Namespace, vehicle: Path, estimator: Path) -> int:
    settings_path = args.references / SETTINGS_NAME
    if not settings_path.exists():
        print(
            f"roadmu regress: error: no {settings_path}; make the references with: {UPDATE_COMMAND}",
            file=sys.stderr,
        )
        return 2
    settings = read_settings(settings_path)
    names = _run_names(args, settings)
    if names is None:
        return 2
    problems: list[Drift] = []
    if not args.scenarios:
        reason = f"catalogue run without a reference; regenerate: {UPDATE_COMMAND}"
        for name in sorted(set(scenario_names()) - set(names)):
            problems.append(Drift(name, "-", None, float("nan"), outside=0, samples=0, reason=reason))
    try:
        for name in names:
            get_scenario(name)
    except UnknownScenarioError:
        print(
            f"roadmu regress: error: the references hold runs the catalogue lacks; {UPDATE_COMMAND}",
            file=sys.stderr,
        )
        return 1
    tolerance: Tolerance = settings.tolerance
    print(
        f"regress: {len(names)} runs x input sets {', '.join(map(str, settings.input_sets))} against "
        f"{args.references} (tube: {tolerance.describe(settings.interval)})"
    )
    setup = RunSetup(vehicle, estimator, settings.input_sets, settings.step, settings.decimation)
    records = run_scenarios(setup, names, jobs=args.jobs)
    drifts, variables = _compare_runs(args, settings, names, records)
    problems += drifts
    if not problems:
        print(f"regress: passed, no drift in {len(names)} runs ({variables} outputs compared)")
        return 0
    for note in _notes(settings, vehicle, estimator):
        print(f"note: {note}")
    for drift in problems:
        print(drift)
    runs = len({d.scenario for d in problems})
    print(
        f"regress: FAILED, {len(problems)} outputs drifted in {runs} of {len(names)} runs. If the change is "
        f"deliberate, regenerate the references: {UPDATE_COMMAND}"
    )
    return 1


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    vehicle, estimator = _fmus(args)
    for fmu in (vehicle, estimator):
        if not fmu.exists():
            print(
                f"roadmu regress: error: {fmu} not found; build the FMUs with: python build.py",
                file=sys.stderr,
            )
            return 2
    try:
        status = update(args, vehicle, estimator) if args.update else check(args, vehicle, estimator)
    except BatchError as error:
        print(f"roadmu regress: {error}", file=sys.stderr)
        return 1
    if status != 2:
        print(f"regress: {time.perf_counter() - started:.1f} s wall time")
    return status
