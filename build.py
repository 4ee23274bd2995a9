"""Build every FMU of the project into build/fmus/.

    python build.py              # all FMUs
    python build.py VehicleDynamics
    python build.py fmi3/VehicleDynamics   # the FMI 3.0 variant, into <dest>/fmi3/
    python build.py --weights DIR           # the estimators with the weights of `roadmu train --out DIR`

Each FMU's variables come from the interface.toml beside its sources; see roadmu/fmi/ (the list of
FMUs is roadmu/fmi/builders.py, which the command line also uses to build a missing FMU on first use).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from roadmu.fmi.builders import BUILDERS
from roadmu.paths import FMU_DIR


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("names", nargs="*", help=f"FMUs to build (default: all of {', '.join(BUILDERS)})")
    parser.add_argument("--dest", type=Path, default=FMU_DIR, help="output folder (default: %(default)s)")
    parser.add_argument(
        "--weights",
        type=Path,
        metavar="DIR",
        help="weight folder of `roadmu train --out DIR` to pack into the estimator FMUs (default: the shipped)",
    )
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in BUILDERS]
    if unknown:
        parser.error(f"unknown FMU {', '.join(unknown)}; known: {', '.join(BUILDERS)}")
    if args.weights is not None and not sorted(args.weights.glob("input_set_*.npz")):
        parser.error(f"--weights {args.weights}: no input_set_<n>.npz weight files there")
    for name in args.names or BUILDERS:
        path = BUILDERS[name](args.dest, weights_dir=args.weights)
        print(f"built {path.relative_to(Path.cwd()) if path.is_relative_to(Path.cwd()) else path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
