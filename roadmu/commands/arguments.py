"""What the subcommands' command lines share: the subcommand itself (its --help shows the module
docstring as written), the --vehicle-dynamics option, numbers checked by argparse itself (so a bad
value exits with status 2 and a usage line instead of a traceback), and FMU defaults built on first use."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from roadmu import paths


def add_command(
    subparsers: argparse._SubParsersAction, name: str, summary: str, doc: str
) -> argparse.ArgumentParser:
    """The subcommand ``name``: ``summary`` in roadmu's --help, ``doc`` (its module docstring) laid out as
    written in its own --help."""
    return subparsers.add_parser(
        name, help=summary, description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )


def add_estimator_fmu_option(
    parser: argparse.ArgumentParser,
    default: Path | None = paths.ESTIMATOR_FMU,
    summary: str = "friction-estimator FMU (default: %(default)s, built on first use)",
) -> None:
    """--fmu X.fmu: the friction-estimator FMU a command runs."""
    parser.add_argument("--fmu", type=Path, default=default, metavar="X.fmu", help=summary)


def add_vehicle_dynamics_option(
    parser: argparse.ArgumentParser,
    default: Path | None = paths.VEHICLE_FMU,
    summary: str = "the VehicleDynamics FMU to run (default: %(default)s)",
) -> None:
    """--vehicle-dynamics X.fmu: the VehicleDynamics FMU a command runs."""
    parser.add_argument("--vehicle-dynamics", type=Path, default=default, metavar="X.fmu", help=summary)


def positive_float(text: str) -> float:
    """A finite number > 0 (e.g. a step in seconds)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def positive_int(text: str) -> int:
    """A whole number >= 1 (a count)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text}")
    return value


def default_fmu(path: Path) -> Path:
    """``path``, built first if it is one of the project's default FMUs and missing (see roadmu.paths)."""
    from roadmu.fmi.builders import ensure_fmu

    return ensure_fmu(path)


def add_vehicle_fmu_options(parser: argparse.ArgumentParser) -> None:
    """--vehicle-fmu and --signals: a foreign vehicle FMU driven through a signal map."""
    parser.add_argument(
        "--vehicle-fmu",
        type=Path,
        default=None,
        metavar="X.fmu",
        help="your own vehicle FMU instead of VehicleDynamics (needs --signals)",
    )
    parser.add_argument(
        "--signals",
        type=Path,
        default=None,
        metavar="MAP.toml",
        help="signal map of --vehicle-fmu: its names and units of p_demand, v0, mu_left/mu_right, "
        "vx, omega_*, p_*, mass, mu_* (see roadmu/examples/signal_map.toml)",
    )


def foreign_vehicle(parser: argparse.ArgumentParser, args: argparse.Namespace):
    """(vehicle FMU path, signal map or None) from --vehicle-fmu/--signals; misuse exits 2 via the parser,
    a bad map prints its one-line error and exits 2."""
    from roadmu.data.signal_map import SignalMapError, load_signal_map

    if args.vehicle_fmu is None:
        if args.signals is not None:
            parser.error("--signals belongs to --vehicle-fmu (roadmu replay takes its own --signals)")
        return None, None
    if args.signals is None:
        parser.error("--vehicle-fmu needs --signals MAP.toml: the map of its names and units to roadmu's")
    if not args.vehicle_fmu.is_file():
        parser.error(f"--vehicle-fmu {args.vehicle_fmu}: no such file")
    try:
        return args.vehicle_fmu, load_signal_map(args.signals)
    except SignalMapError as error:
        parser.exit(2, f"{parser.prog}: error: {error}\n")
