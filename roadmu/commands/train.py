"""``roadmu train``: train the networks of every input set (the paper's 4, 5, 6 and the physics set 7)
and write them into the estimator; then score them on the foreign-vehicle suite's dev part.

``--vehicle my_car.toml --out DIR`` trains for your own car instead: the grid's fleet is drawn around
that car's VehicleDynamics parameters, and the weights and model card go to DIR, which
``python build.py --weights DIR`` packs into the estimator FMUs.
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path

from roadmu.commands.arguments import positive_int
from roadmu.commands.dataset import add_dataset_options, car_parameters, load_dataset


def register(subparsers: argparse._SubParsersAction) -> None:
    from roadmu.estimator.estimator import INPUT_SETS
    from roadmu.estimator.network import WEIGHTS_DIR
    from roadmu.training.config import CONFIG_PATH, LOSSES, TARGETS

    parser = subparsers.add_parser(
        "train", help="train the estimator's networks (needs the train extra: torch)", description=__doc__
    )
    add_dataset_options(parser)
    parser.add_argument(
        "--config", type=Path, default=CONFIG_PATH, help="training settings (default: %(default)s)"
    )
    parser.add_argument(
        "--input-set",
        type=int,
        choices=INPUT_SETS,
        action="append",
        help="train only this input set (repeatable; default: the config's)",
    )
    parser.add_argument("--epochs", type=positive_int, help="override the config's epochs")
    parser.add_argument("--target", choices=TARGETS, help="override the config's target")
    parser.add_argument("--loss", choices=LOSSES, help="override the config's loss, for every input set")
    parser.add_argument(
        "--train-jobs",
        type=positive_int,
        default=min(2, os.cpu_count() or 1),
        help="input sets fitted at once, one process each; the weights do not depend on it "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=WEIGHTS_DIR,
        help="where the weight files and model card go (default: the estimator's, %(default)s; "
        "required with --vehicle)",
    )
    parser.add_argument(
        "--no-foreign", action="store_true", help="skip the foreign-vehicle suite's summary after training"
    )
    parser.set_defaults(func=run, parser=parser)


def format_validation(input_set: int, table: list[dict]) -> str:
    lines = [f"{input_set}-input, held-out runs:  true mu   rows     outliers   MAE"]
    for row in table:
        mu = "all" if row["mu"] == "all" else f"{row['mu']:.2f}"
        lines.append(
            f"{'':33s}{mu:>6s}  {row['rows']:7d}  {100 * row['outlier_share']:7.1f} %  {row['mae']:.3f}"
        )
    return "\n".join(lines)


def foreign_summary_of(weights: Path, input_sets: tuple[int, ...], vehicle_fmu: Path, progress: bool) -> str:
    """The foreign suite's dev-part summary of the weights in ``weights``, scored through a native
    estimator FMU built with them (the Python FMU's outputs within 1e-6, and much faster)."""
    from roadmu import paths
    from roadmu.evaluation.transfer import foreign_summary
    from roadmu.fmi.native_estimator import build_native_estimator

    with tempfile.TemporaryDirectory(prefix="roadmu-train-") as tmp:
        source = paths.FMU_SOURCES / "FrictionEstimatorNative"
        fmu = build_native_estimator(source, Path(tmp), weights)
        return foreign_summary(vehicle_fmu, fmu, input_sets, part="dev", progress=progress)


def _refuse(args: argparse.Namespace) -> str | None:
    """Why these options cannot train, or None."""
    from roadmu.estimator.network import WEIGHTS_DIR

    if args.vehicle is not None and args.out.resolve() == WEIGHTS_DIR.resolve():
        return "--vehicle needs --out DIR (the shipped weights stay the default fleet's)"
    try:
        import torch  # noqa: F401
    except ImportError:
        return "torch is not installed; pip install -e '.[train]'"
    return None


def _train_all(args: argparse.Namespace, config, dataset) -> tuple[list, dict]:
    from roadmu.training.train import selected_rows, train_networks, validation_table

    trained, validation = [], {}
    for network in train_networks(dataset, config, args.train_jobs, progress=not args.no_progress):
        trained.append(network)
        held_out = selected_rows(dataset, config, network.input_set, validation=True)
        validation[network.input_set] = validation_table(dataset, network.arrays, held_out)
        print(f"{format_validation(network.input_set, validation[network.input_set])}")
        print(f"  trained on the {config.vehicles[network.input_set]} runs in {network.seconds:.1f} s")
    return trained, validation


def run(args: argparse.Namespace) -> int:
    from roadmu.estimator.network import WEIGHTS_DIR
    from roadmu.training.config import TrainConfig
    from roadmu.training.dataset import DatasetError
    from roadmu.training.export import export
    from roadmu.training.fleet import FleetError
    from roadmu.training.grid import GridError, load_grid

    problem = _refuse(args)
    if problem:
        print(f"roadmu train: error: {problem}")
        return 2
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    config = TrainConfig.load(
        args.config, epochs=args.epochs, target=args.target, loss=args.loss, input_sets=args.input_set
    )
    start = time.perf_counter()
    try:
        dataset = load_dataset(args)
        grid = load_grid(args.grid, car_parameters(args))
    except (DatasetError, FleetError, GridError) as error:
        print(f"roadmu train: error: {error}")
        return 2
    dataset_seconds = time.perf_counter() - start
    try:
        trained, validation = _train_all(args, config, dataset)
    except ValueError as error:  # e.g. no run of an input set's [vehicles] selection
        print(f"roadmu train: error: {error}")
        return 2
    card = export(trained, dataset, grid, config, validation, args.out)
    print(f"wrote {', '.join(f'input_set_{t.input_set}.npz' for t in trained)} and {card.name} to {args.out}")
    shipped = args.out.resolve() == WEIGHTS_DIR.resolve()
    build = "python build.py" + ("" if shipped else f" --weights {args.out}")
    total = time.perf_counter() - start
    print(f"dataset {dataset_seconds:.1f} s, total {total:.1f} s; run `{build}` to pack the new weights")
    if not args.no_foreign and args.vehicle_fmu is None:
        try:
            sets = tuple(t.input_set for t in trained)
            print(foreign_summary_of(args.out, sets, args.vehicle_dynamics, not args.no_progress))
        except ValueError as error:  # e.g. --out lacks one of the paper's sets: no FMU can be built
            print(f"foreign-suite summary skipped: {error}")
    return 0
