"""Instructions per communication step, counted by callgrind: the estimator FMUs against their empty
twins in the fmpy loop, and the closed co-simulation with and without an estimator.

Wall-clock figures on a shared machine swing with its load; instruction counts do not. Every
measurement runs in a fresh interpreter under ``valgrind --tool=callgrind``, once for N and once for
2N steps; the difference divided by N is the cost of one step without the start-up.

- fmpy loop: each FMU gets the five FMI calls per step of ``roadmu bench``'s loop
  (roadmu/bench/fmu_loop.py) over the benchmark trace, the FMUs of its table (roadmu.bench.report.loop_fmus:
  the Python FMU also at input set 6 or 7, whichever is not its default);
- closed loop (``--closed-loop``): roadmu/cosim/master.py's CoSimulation of asphalt_80 at 1 ms (each run
  made CLOSED_RUNS times in the process, so the difference is CLOSED_RUNS * N steps), the vehicle alone, with EmptyC and with FrictionEstimatorNative (N steps = N ms simulated), in the
  C step loop (roadmu.cosim.c_stepper), and the vehicle alone and with the native estimator in the
  Python loop.

    python benchmarks/bench_step_instructions.py [--steps N] [--start S] [--closed-loop] [--fmu-dir build/fmus]

``--start S`` begins the loop's trace at catalogue-trace step S (its counts are then those of steps
S + N to S + 2N; braking starts some seconds into the catalogue).

Each callgrind run takes about a minute (valgrind runs Python some 50x slower), so the default
(N = 2000, loop only) takes about 10 minutes, ``--closed-loop`` adds ten runs. Instructions are not
time (a cache miss or a division costs more than an add, and the estimator's grid steps run on cold
caches between the FMI calls), but they are the load-free check of the ratios `roadmu bench` times.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np

from roadmu.bench.report import loop_fmus
from roadmu.bench.trace import catalogue_trace

REPO = Path(__file__).resolve().parents[1]
PAIRS = (("FrictionEstimator", "EmptyPython"), ("FrictionEstimatorNative", "EmptyC"))
# label -> (step loop, downstream FMUs); "C" is CoSimulation's default (roadmu.cosim.c_stepper)
CLOSED_LOOPS = {
    "VehicleDynamics alone": ("C", ()),
    "+ EmptyC": ("C", ("EmptyC",)),
    "+ FrictionEstimatorNative": ("C", ("FrictionEstimatorNative",)),
    "VehicleDynamics alone, Python loop": ("Python", ()),
    "+ FrictionEstimatorNative, Python loop": ("Python", ("FrictionEstimatorNative",)),
}

_LOOP_DRIVER = textwrap.dedent(
    """
    import os, sys
    from pathlib import Path
    import numpy as np
    from roadmu.bench.fmu_loop import TimedFmu
    trace = np.load(sys.argv[2])[: int(sys.argv[3])]
    parameters = {"input_set": int(sys.argv[4])} if len(sys.argv) > 4 else None
    fmu = TimedFmu(Path(sys.argv[1]), "count", parameters)
    for k, values in enumerate(trace.tolist()):
        fmu.step(k * 1e-3, 1e-3, values)
    sys.stdout.flush()
    os._exit(0)
    """
)

# Runs of each closed loop in one process: the C loop's steps are so cheap that the start-up's jitter
# between processes (some 3 M instructions) would swamp N = 2000 of them; 5 runs make it 0.3 k a step.
CLOSED_RUNS = 5
_CLOSED_DRIVER = textwrap.dedent(
    """
    import os, sys
    from pathlib import Path
    from roadmu.cosim import Component, CoSimulation
    from roadmu.scenarios import load_catalogue
    scenario = load_catalogue()["asphalt_80"]
    fmus = [Component(Path(sys.argv[1]), name="VehicleDynamics")] + [Component(Path(p)) for p in sys.argv[5:]]
    with CoSimulation(fmus, step=1e-3, c_stepper=sys.argv[4] == "C") as cosim:
        for _ in range(int(sys.argv[3])):
            cosim.run(int(sys.argv[2]) * 1e-3, scenario.signals, {"VehicleDynamics": scenario.parameters})
    sys.stdout.flush()
    os._exit(0)
    """
)


def instructions(driver: str, arguments: list[str], work: Path) -> int:
    """Instructions callgrind counts for a whole run of ``driver`` (Python source) with ``arguments``."""
    script = work / "driver.py"
    script.write_text(driver)
    command = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable, str(script)]
    result = subprocess.run([*command, *arguments], capture_output=True, text=True, cwd=REPO)
    match = re.search(r"Collected : (\d+)", result.stderr)
    if result.returncode != 0 or match is None:
        raise RuntimeError(f"callgrind failed for {arguments}:\n{result.stderr[-2000:]}")
    return int(match.group(1))


def per_step(driver: str, arguments: list[str], steps: int, work: Path) -> float:
    """Instructions of one step: the runs of 2N and N steps (``arguments`` with {steps}) differ by N."""
    once, twice = (
        instructions(driver, [a.format(steps=n) for a in arguments], work) for n in (steps, 2 * steps)
    )
    return (twice - once) / steps


def loop_rows(fmu_dir: Path, steps: int, work: Path, start: int = 0) -> dict[str, float]:
    trace = work / "trace.npy"
    np.save(
        trace, catalogue_trace(fmu_dir / "VehicleDynamics.fmu", 1e-3, max_steps=start + 2 * steps)[start:]
    )
    counts = {}
    for name, fmu in loop_fmus(fmu_dir).items():
        path, parameters = (fmu, {}) if isinstance(fmu, Path) else fmu
        extra = [str(parameters["input_set"])] if parameters else []
        counts[name] = per_step(_LOOP_DRIVER, [str(path), str(trace), "{steps}", *extra], steps, work)
        print(f"  fmpy loop: {name:<44}{counts[name]:>10.0f}", flush=True)
    return counts


def closed_rows(fmu_dir: Path, steps: int, work: Path) -> dict[str, float]:
    counts = {}
    for label, (loop, downstream) in CLOSED_LOOPS.items():
        fmus = [str(fmu_dir / f"{name}.fmu") for name in downstream]
        arguments = [str(fmu_dir / "VehicleDynamics.fmu"), "{steps}", str(CLOSED_RUNS), loop, *fmus]
        counts[label] = per_step(_CLOSED_DRIVER, arguments, steps, work) / CLOSED_RUNS
        print(f"  closed loop: {label:<42}{counts[label]:>10.0f}", flush=True)
    return counts


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=2000, help="N (default: %(default)s)")
    parser.add_argument(
        "--start", type=int, default=0, help="first trace step of the loop (default: %(default)s)"
    )
    parser.add_argument("--closed-loop", action="store_true", help="also count the closed co-simulations")
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "build" / "fmus")
    args = parser.parse_args()
    if args.steps < 1 or args.start < 0:
        parser.error("--steps must be >= 1 and --start >= 0")
    print("instructions per step (callgrind)")
    with tempfile.TemporaryDirectory(prefix="roadmu-instructions-") as tmp:
        loop = loop_rows(args.fmu_dir, args.steps, Path(tmp), args.start)
        closed = closed_rows(args.fmu_dir, args.steps, Path(tmp)) if args.closed_loop else {}
    print("ratios")
    others = tuple((name, "EmptyPython") for name in loop if name.startswith("FrictionEstimator, input set"))
    for estimator, empty in (*PAIRS, *others):
        print(f"  {estimator} / {empty}: {loop[estimator] / loop[empty]:.3f}")
    for label, count in closed.items():
        loop = "VehicleDynamics alone" + (", Python loop" if label.endswith("Python loop") else "")
        if label != loop:
            print(f"  closed loop, VehicleDynamics {label} / {loop}: {count / closed[loop]:.3f}")
    for c_loop in ("VehicleDynamics alone", "+ FrictionEstimatorNative"):
        if c_loop in closed:
            print(
                f"  closed loop, {c_loop}: Python / C loop: {closed[c_loop + ', Python loop'] / closed[c_loop]:.3f}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
