"""``roadmu replay FILE``: run the friction-estimator FMU over a measurement file, write the estimates.

FILE is a CSV, an MDF4 file (.mf4) or a CAN log (.blf, .asc; decoded with --dbc). Without --signals
its channels must carry roadmu's names and units: 'time' [s], vx [m/s], omega_fl..omega_rr [rad/s],
p_fl..p_rr [bar], mass [kg], optional ground truth mu_fl..mu_rr. A signal map (TOML; see
roadmu/examples/signal_map.toml) gives other names and units, or constants, per signal. Channels at
different rates are resampled onto the estimator's 10 ms grid by a zero-order hold (the latest
sample, as an ECU sees it). The estimates go to a CSV (time, mu_hat_*, mu_valid_*, ...) or, when
--out ends in .mf4, to MDF4.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from roadmu.commands.arguments import add_command, add_estimator_fmu_option, default_fmu
from roadmu.data.recordings import RecordingError
from roadmu.data.signal_map import SignalMapError, load_signal_map
from roadmu.estimator.estimator import INPUT_SETS
from roadmu.evaluation.replay import format_summary, replay


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "replay",
        "run the friction-estimator FMU over a measurement file (CSV, MDF4, BLF/ASC)",
        __doc__,
    )
    parser.add_argument("trace", type=Path, help="measurement file: .csv, .mf4, .blf or .asc")
    parser.add_argument(
        "--signals",
        type=Path,
        default=None,
        metavar="MAP.toml",
        help="signal map: source names and units of the roadmu signals (default: the file's own names)",
    )
    parser.add_argument(
        "--dbc",
        type=Path,
        default=None,
        metavar="FILE.dbc",
        help="DBC that decodes a CAN log's frames (required for .blf/.asc)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="estimates, CSV or .mf4 (default: TRACE_estimates.csv beside the file)",
    )
    parser.add_argument(
        "--input-set",
        type=int,
        choices=INPUT_SETS,
        default=None,
        help="network: the paper's Fig. 1 (4, 5, 6) or the physics set 7 (default: the FMU's input_set)",
    )
    add_estimator_fmu_option(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not default_fmu(args.fmu).exists():
        print(
            f"roadmu replay: error: {args.fmu} not found; build it with: python build.py FrictionEstimator",
            file=sys.stderr,
        )
        return 2
    out = args.out or args.trace.with_name(f"{args.trace.stem}_estimates.csv")
    parameters = {} if args.input_set is None else {"input_set": args.input_set}
    try:
        signal_map = load_signal_map(args.signals) if args.signals else None
        summary = replay(args.trace, args.fmu, out, parameters, signal_map=signal_map, dbc=args.dbc)
    except (RecordingError, SignalMapError) as error:
        print(f"roadmu replay: error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    print(format_summary(summary))
    return 0
