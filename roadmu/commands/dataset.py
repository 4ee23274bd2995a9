"""``roadmu dataset``: simulate the training grid through VehicleDynamics.fmu and cache the samples."""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from pathlib import Path

from roadmu.commands.arguments import (
    add_vehicle_dynamics_option,
    add_vehicle_fmu_options,
    default_fmu,
    foreign_vehicle,
    positive_int,
)
from roadmu.commands.sweep import add_ray_options


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "dataset", help="build (or load from the cache) the training dataset", description=__doc__
    )
    add_dataset_options(parser)
    parser.add_argument("--rebuild", action="store_true", help="ignore the cache and simulate again")
    parser.set_defaults(func=run, parser=parser)


def add_dataset_options(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``roadmu dataset`` and ``roadmu train``."""
    from roadmu.training.dataset import CACHE_DIR
    from roadmu.training.grid import GRID_PATH

    parser.add_argument("--grid", type=Path, default=GRID_PATH, help="training grid (default: %(default)s)")
    add_vehicle_dynamics_option(parser)
    parser.add_argument(
        "--vehicle",
        type=Path,
        metavar="CAR.toml",
        help="your car's VehicleDynamics parameters (name = value lines, its data sheet): the grid's "
        "fleet is drawn around it instead of the default fleet (README: 'Retrain for your own car')",
    )
    parser.add_argument(
        "--jobs",
        type=positive_int,
        default=os.cpu_count() or 1,
        help="parallel simulation processes (default: all cores, %(default)s)",
    )
    parser.add_argument(
        "--cache-dir", type=Path, default=CACHE_DIR, help="dataset cache (default: %(default)s)"
    )
    add_ray_options(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_vehicle_fmu_options(parser)


def car_parameters(args: argparse.Namespace) -> dict[str, float] | None:
    """The ``--vehicle`` car's VehicleDynamics parameters, or None (FleetError names a faulty entry)."""
    from roadmu.training.fleet import read_vehicle_file

    return None if args.vehicle is None else read_vehicle_file(args.vehicle)


def load_dataset(args: argparse.Namespace, rebuild: bool = False):
    """The dataset for the command-line options (cached, unless ``rebuild``)."""
    from roadmu.training.dataset import get_dataset

    around = car_parameters(args)
    foreign, _ = foreign_vehicle(args.parser, args)
    vehicle = foreign or default_fmu(args.vehicle_dynamics)
    return get_dataset(
        args.grid,
        vehicle,
        args.jobs,
        args.cache_dir,
        not args.no_progress,
        around=around,
        executor=args.executor,
        address=args.address,
        signals=args.signals if foreign else None,
        rebuild=rebuild,
    )


def run(args: argparse.Namespace) -> int:
    from roadmu.training.dataset import DatasetError
    from roadmu.training.fleet import FleetError
    from roadmu.training.grid import GridError

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    if args.address is not None and args.executor != "ray":
        print("roadmu dataset: error: --address needs --executor ray", file=sys.stderr)
        return 2
    start = time.perf_counter()
    try:
        dataset = load_dataset(args, rebuild=args.rebuild)
    except (DatasetError, FleetError, GridError, ValueError) as error:
        print(f"roadmu dataset: error: {error}")
        return 2
    seconds = time.perf_counter() - start
    runs = dataset.run_names.size
    print(
        f"dataset {dataset.key}: {runs} runs ({int(dataset.validation.sum())} held out), "
        f"{dataset.features.shape[0]} rows, {seconds:.1f} s ({runs / seconds:.1f} runs/s)"
    )
    print(f"cache: {args.cache_dir / f'dataset-{dataset.key}.npz'}")
    return 0
