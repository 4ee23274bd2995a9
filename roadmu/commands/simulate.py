"""``roadmu simulate SCENARIO``: co-simulate a catalogue scenario, write its CSV and PNG, print a summary."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from roadmu import paths
from roadmu.commands.arguments import (
    add_vehicle_dynamics_option,
    add_vehicle_fmu_options,
    default_fmu,
    foreign_vehicle,
    positive_float,
    positive_int,
)
from roadmu.cosim import Component, CoSimulation, FmiError, write_csv
from roadmu.cosim.signal_adapter import constant_signals
from roadmu.data.signal_map import SignalMapError
from roadmu.evaluation.summary import format_summary, summarise
from roadmu.report.plots import estimates_from_result, save_run_plot
from roadmu.scenarios import UnknownScenarioError, get_scenario, load_catalogue
from roadmu.scenarios.catalogue import Scenario, vehicle_default


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "simulate", help="co-simulate a scenario of the catalogue", description=__doc__
    )
    parser.add_argument("scenario", nargs="?", help="scenario name (see --list)")
    parser.add_argument("--list", action="store_true", help="list the scenario catalogue and exit")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: %(default)s)")
    parser.add_argument(
        "--step", type=positive_float, default=1e-3, help="communication step [s] (default: %(default)s)"
    )
    parser.add_argument(
        "--decimation",
        type=positive_int,
        default=1,
        help="record every n-th communication point (default: %(default)s)",
    )
    add_vehicle_dynamics_option(parser)
    estimator = parser.add_mutually_exclusive_group()
    estimator.add_argument(
        "--estimator",
        type=Path,
        default=None,
        help=f"friction-estimator FMU (default: {paths.ESTIMATOR_FMU}, built on first use)",
    )
    estimator.add_argument("--no-estimator", action="store_true", help="run the vehicle FMU alone")
    add_vehicle_fmu_options(parser)
    parser.set_defaults(func=run, parser=parser)


def list_scenarios() -> str:
    """One line per catalogue scenario: name, kind, paper reference, description."""
    lines = []
    for scenario in load_catalogue().values():
        lines.append(f"{scenario.name:15s} {scenario.kind:7s} {scenario.paper:22s} {scenario.description}")
    return "\n".join(lines)


def _estimator_path(args: argparse.Namespace) -> Path | None:
    if args.no_estimator:
        return None
    if args.estimator is not None:
        return args.estimator
    return default_fmu(paths.ESTIMATOR_FMU)


def run(args: argparse.Namespace) -> int:
    if args.list:
        print(list_scenarios())
        return 0
    scenario = _chosen_scenario(args.scenario)
    if scenario is None:
        return 2
    foreign, signal_map = foreign_vehicle(args.parser, args)
    vehicle = foreign or default_fmu(args.vehicle_dynamics)
    estimator = _estimator_path(args)
    missing = [fmu for fmu in (vehicle, estimator) if fmu is not None and not Path(fmu).exists()]
    if missing:
        print(
            f"roadmu simulate: error: {missing[0]} not found; build the FMUs first with `python build.py`",
            file=sys.stderr,
        )
        return 1
    components = [Component(vehicle, name="VehicleDynamics", signal_map=signal_map)]
    if estimator is not None:
        components.append(Component(estimator))
    try:
        with CoSimulation(components, step=args.step, decimation=args.decimation) as cosim:
            signals = {**scenario.signals, **constant_signals(signal_map)}
            result = cosim.run(scenario.duration, signals, {"VehicleDynamics": scenario.parameters})
            unconnected = dict(cosim.unconnected_inputs)
    except FmiError as error:
        print(f"roadmu simulate: FMU error in {scenario.name}:\n{error}", file=sys.stderr)
        return 1
    except SignalMapError as error:
        print(f"roadmu simulate: error: {error}", file=sys.stderr)
        return 2
    written = _write_run(result, scenario, estimator, args.out)
    print(f"{scenario.name}: {scenario.description}")
    print(
        f"road {scenario.road}; {scenario.duration:g} s at {args.step * 1e3:g} ms steps"
        f"; estimator: {estimator if estimator else 'none'}"
    )
    for name, inputs in unconnected.items():
        print(f"unconnected inputs of {name} (held at their start values): {', '.join(inputs)}")
    print(format_summary(summarise(result, scenario.brake_start)))
    for path in written:
        print(f"wrote {path}")
    return 0


def _chosen_scenario(name: str | None) -> Scenario | None:
    """The catalogue scenario ``name``; None (after saying why on stderr) when there is none."""
    if not name:
        print(
            "roadmu simulate: error: give a scenario name; known scenarios:\n" + list_scenarios(),
            file=sys.stderr,
        )
        return None
    try:
        return get_scenario(name)
    except UnknownScenarioError as error:
        print(f"roadmu simulate: error: {error}", file=sys.stderr)
        return None


def _write_run(result: np.ndarray, scenario: Scenario, estimator: Path | None, out: Path) -> list[Path]:
    """OUT/<scenario>.csv (every recorded signal) and OUT/<scenario>.png (the run's plot)."""
    csv_path = write_csv(result, out / f"{scenario.name}.csv")
    radius = float(scenario.parameters.get("wheel_radius", vehicle_default("wheel_radius")))
    png_path = save_run_plot(
        result,
        out / f"{scenario.name}.png",
        estimates_from_result(result, label=Path(estimator).stem if estimator else ""),
        title=f"{scenario.name} ({scenario.paper}): {scenario.road}, {scenario.speed_kmh:g} km/h",
        wheel_radius=radius,
    )
    return [csv_path, png_path]
