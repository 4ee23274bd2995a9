"""Where the Python estimator's work goes: bytecodes per grid sample, by part of the estimator.

The Python FMU's cost over EmptyPython is almost all in its grid samples (one step in ten at 1 ms);
a grid sample is some 2.5 k bytecodes of plain Python and, when the features are refreshed, ten
numpy calls (the buffer sums and their list, and eq. 5's four products, three tanh and one list).
This counts the bytecodes, which unlike time do not depend on the machine's load: the estimator
runs, as the FMU's facade drives it, over the benchmark trace (the catalogue, as ``roadmu bench``
builds it) under ``sys.settrace`` with opcode events, and each bytecode is charged to the part of
the estimator whose function it runs in (``PARTS``: the innermost enclosing function named there;
a comprehension belongs to the function it is written in).

    python benchmarks/grid_sample_bytecodes.py [--input-set 7] [--start 0] [--steps 100000]

(the defaults are ``roadmu bench``'s trace: its first 100 000 steps; about 30 s).

Bytecodes are not time either: a numpy call or a list allocation costs far more than a comparison.
Use it to see which part a change touches and by how much; `roadmu bench` says what it is worth.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path
from types import CodeType, FrameType

from roadmu.bench.trace import catalogue_trace
from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator

REPO = Path(__file__).resolve().parents[1]
STEP = 1e-3  # s, the communication step of roadmu bench
# (module, function qualname prefix) -> part; the first match from the innermost frame outward wins,
# None: charged to its caller's part (a helper that two parts share)
PARTS = (
    ("friction_floor", "age_blocks", None),
    ("per_wheel", "PerWheelEstimator.between_grid_points", "quiet-step check (every step)"),
    ("inputs", "", "input guard"),
    ("features", "FeatureExtractor._push", "buffer push, gradients"),
    ("features", "FeatureExtractor._count_clean", "buffer push, gradients"),
    ("features", "FeatureExtractor._refresh", "buffer means, feature rows"),
    ("physics", "", "physics features (set 7)"),
    ("features", "FeatureExtractor._adapt_radius", "free-rolling slip (set 7)"),
    ("free_rolling", "", "free-rolling slip (set 7)"),
    ("features", "", "sample grid, braking window"),
    ("network", "", "eq. 5 (numpy)"),
    ("friction_floor", "", "friction floor (set 7)"),
    ("friction_ceiling", "", "friction ceiling (set 7)"),
    ("road_memory", "", "road memory (set 7)"),
    ("domain", "", "domain check"),
    ("road_class", "", "road classes"),
    ("per_wheel", "valid_flags", "validity flags"),
    ("per_wheel", "", "estimator bookkeeping"),
    ("estimator", "", "estimator bookkeeping"),
)


def own_part(code: CodeType) -> str | None:
    """The part of the function ``code`` belongs to (None: none, or charged to its caller)."""
    module = Path(code.co_filename).stem
    for part_module, prefix, part in PARTS:
        if module == part_module and code.co_qualname.startswith(prefix):
            return part
    return None


def count_bytecodes(estimator: FrictionEstimator, trace: list[list[float]], start: int) -> Counter:
    """Bytecodes by part while the facade's two calls drive ``estimator`` over ``trace`` (rows of the
    ten inputs, 1 ms apart, the first at step ``start``); "outside the estimator" for a function
    that neither it nor any caller up the stack belongs to a part."""
    counts: Counter = Counter()
    parts: dict[CodeType, str | None] = {}  # own_part by code object

    def part_of(frame: FrameType | None) -> str:
        while frame is not None:
            code = frame.f_code
            if code not in parts:
                parts[code] = own_part(code)
            if parts[code]:
                return parts[code]
            frame = frame.f_back
        return "outside the estimator"

    def trace_opcodes(frame: FrameType, event: str, arg: object):
        frame.f_trace_opcodes = True
        frame.f_trace_lines = False
        if event == "opcode":
            counts[part_of(frame)] += 1
        return trace_opcodes

    sys.settrace(trace_opcodes)  # the loop below is this frame's, so not traced itself
    try:
        for k, u in enumerate(trace, start=start):
            t = k * STEP
            if not estimator.between_grid_points(t, STEP):
                estimator.advance_over_grid(t, STEP, u[0], u[1:5], u[5:9], u[9])
    finally:
        sys.settrace(None)
    return counts


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--input-set", type=int, default=EstimatorParams().input_set)
    parser.add_argument("--start", type=int, default=0, help="first trace step (default: %(default)s)")
    parser.add_argument(
        "--steps", type=int, default=100_000, help="trace steps counted (default: %(default)s)"
    )
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "build" / "fmus")
    args = parser.parse_args()
    if args.steps < 10 or args.start < 0:
        parser.error("--steps must be >= 10 and --start >= 0")
    print(f"benchmark trace steps {args.start}-{args.start + args.steps} at 1 ms ...", flush=True)
    rows = catalogue_trace(args.fmu_dir / "VehicleDynamics.fmu", STEP, max_steps=args.start + args.steps)
    trace = rows[args.start :].tolist()
    estimator = FrictionEstimator(EstimatorParams(input_set=args.input_set))
    counts = count_bytecodes(estimator, trace, args.start)
    grid_samples = len(trace) * STEP / estimator.params.sample_time
    total = sum(counts.values())
    print(f"input set {args.input_set}: {total / grid_samples:.0f} bytecodes per grid sample")
    for part, count in counts.most_common():
        print(f"  {part:<36}{count / grid_samples:>8.0f}  {100 * count / total:5.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
