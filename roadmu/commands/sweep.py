"""``roadmu sweep SPEC.toml``: a robustness study of estimator FMUs, defined as data.

Runs every case of the spec (axis value x scenario x estimator; see roadmu/sweep/spec.py for the
format) that is not yet cached in OUT/cases, then writes OUT/cases.csv (and cases.parquet with
pyarrow), one degradation plot per axis in OUT/plots and OUT/summary.md. An interrupted sweep
resumes when rerun with the same OUT. ``--executor ray`` runs the cases on Ray: a local instance
with --jobs CPUs, or the cluster at --address (e.g. auto, or ray://head:10001).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from roadmu.commands.arguments import add_command, positive_int
from roadmu.cosim.executors import EXECUTORS


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "sweep", "robustness sweep of estimator FMUs (table, plots, summary)", __doc__
    )
    parser.add_argument("spec", type=Path, help="sweep specification (TOML), e.g. sweeps/smoke.toml")
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder (default: out/sweeps/<spec name>)"
    )
    add_executor_options(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def add_executor_options(parser: argparse.ArgumentParser) -> None:
    """--executor, --address and --jobs."""
    from roadmu.cosim.batch import default_jobs

    add_ray_options(parser)
    parser.add_argument(
        "--jobs",
        type=positive_int,
        default=default_jobs(),
        help="worker processes, or CPUs of a local Ray (default: %(default)s)",
    )


def add_ray_options(parser: argparse.ArgumentParser) -> None:
    """--executor and --address, shared by sweep and dataset (and train, through dataset's options)."""
    parser.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="local process pool or Ray (default: %(default)s)",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray cluster to join (e.g. auto, ray://head:10001); default: a local Ray",
    )


def run(args: argparse.Namespace) -> int:
    from roadmu.cosim.executors import ExecutorError, TaskError
    from roadmu.sweep.report import write_outputs
    from roadmu.sweep.runner import run_sweep
    from roadmu.sweep.spec import SpecError, load_sweep

    if args.jobs < 1:
        print(f"roadmu sweep: error: --jobs must be at least 1, got {args.jobs}", file=sys.stderr)
        return 2
    if args.address is not None and args.executor != "ray":
        print("roadmu sweep: error: --address needs --executor ray", file=sys.stderr)
        return 2
    try:
        sweep = load_sweep(args.spec)
    except SpecError as error:
        print(f"roadmu sweep: error: {error}", file=sys.stderr)
        return 2
    out = args.out or Path("out/sweeps") / args.spec.stem
    started = time.perf_counter()
    try:
        result = run_sweep(sweep, out, args.executor, args.jobs, args.address, progress=not args.no_progress)
    except (ExecutorError, TaskError) as error:
        print(f"roadmu sweep: {error}; rerun the same command to resume", file=sys.stderr)
        return 1
    seconds = time.perf_counter() - started
    where = args.address or f"{args.jobs} local CPUs"
    timing = f"{result.ran} cases run, {result.cached} cached, {seconds:.0f} s on {args.executor} ({where})"
    command = "roadmu sweep " + shlex.join([str(args.spec), "--out", str(out)])
    for path in write_outputs(sweep, result.rows, out, command, timing):
        print(f"wrote {path}")
    print(f"sweep {args.spec.stem}: {len(result.rows)} rows; {timing}")
    return 0
