"""``roadmu ssp SCENARIO --out X.ssp``: write a catalogue scenario as an SSP 1.0 archive.

The archive couples DriverInputs (the scenario's driver inputs as breakpoint parameters),
VehicleDynamics (the scenario's parameters) and FrictionEstimatorNative, connected by name; libcosim
and other SSP importers run it as it is (see roadmu/cosim/ssp.py).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from roadmu import paths
from roadmu.commands.arguments import default_fmu, positive_float
from roadmu.cosim.ssp import write_ssp
from roadmu.scenarios import UnknownScenarioError, get_scenario


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("ssp", help="write a scenario as an SSP 1.0 archive", description=__doc__)
    parser.add_argument("scenario", help="scenario name (see roadmu scenarios)")
    parser.add_argument("--out", type=Path, required=True, help="the .ssp file to write")
    parser.add_argument(
        "--step", type=positive_float, default=1e-3, help="communication step [s] (default: %(default)s)"
    )
    parser.add_argument(
        "--fmu-dir", type=Path, default=paths.FMU_DIR, help="built FMUs (default: %(default)s)"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        scenario = get_scenario(args.scenario)
    except UnknownScenarioError as error:
        print(f"roadmu ssp: error: {error}", file=sys.stderr)
        return 2
    if args.out.suffix != ".ssp":
        print(f"roadmu ssp: error: --out must end in .ssp, got {args.out}", file=sys.stderr)
        return 2
    for name in ("DriverInputs", "VehicleDynamics", "FrictionEstimatorNative"):
        default_fmu(args.fmu_dir / f"{name}.fmu")
    try:
        path = write_ssp(scenario, args.out, args.fmu_dir, step=args.step)
    except (FileNotFoundError, ValueError) as error:
        print(f"roadmu ssp: error: {error}", file=sys.stderr)
        return 1
    print(f"wrote {path} ({scenario.name}: {scenario.duration:g} s at {args.step:g} s steps)")
    return 0
