"""Per-step cost of FrictionEstimator.fmu against the do-nothing EmptyPython.fmu (target: <= 1.5x).

    python benchmarks/bench_estimator_step.py [--steps 100000] [--step 0.001] [--fmu-dir build/fmus]

One fmpy FMU2Slave master loop steps both FMUs side by side on the same synthetic trace (brake and
accelerate cycles, so the estimator spends part of the time in its braking window); each
communication step of each FMU (set the 10 inputs, doStep, get every output) is timed separately,
in alternating order. The two FMUs have the same inputs and outputs (checked), so the difference is
the estimator's own work. Build the FMUs first: python build.py FrictionEstimator EmptyPython.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

from roadmu.fmi import fmi_logging
from roadmu.paths import FMU_DIR

RADIUS = 0.334  # m


def synthetic_trace(steps: int, step: float) -> np.ndarray:
    """[steps, 10] inputs: 10 s cycles of cruising at 25 m/s, braking at 6 m/s2 for 3 s, re-accelerating."""
    t = np.arange(steps) * step
    phase = t % 10.0
    braking = (phase >= 2.0) & (phase < 5.0)
    vx = np.where(phase < 2.0, 25.0, np.where(braking, 25.0 - 6.0 * (phase - 2.0), 7.0 + 3.6 * (phase - 5.0)))
    omega = vx * (1.0 - np.where(braking, 0.05, 0.0)) / RADIUS
    pressure = np.where(braking, np.minimum((phase - 2.0) * 600.0, 70.0), 0.0)
    columns = [vx, *([omega] * 4), *([pressure] * 4), np.full(steps, 2150.0)]
    return np.column_stack(columns)


class Timed:
    """One FMU instance in the master loop."""

    def __init__(self, path: Path, instance: str) -> None:
        md = fmpy.read_model_description(str(path))
        self.inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        self.outputs = {
            kind: [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == kind]
            for kind in ("Real", "Integer", "Boolean")
        }
        self.output_names = sorted(v.name for v in md.modelVariables if v.causality == "output")
        refs = {v.name: v.valueReference for v in md.modelVariables}
        self.input_refs = [refs[n] for n in self.inputs]
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=fmpy.extract(str(path)),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=instance,
        )
        self.slave.instantiate(callbacks=fmi_logging.callbacks())
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.elapsed = 0.0

    def step(self, t: float, h: float, values: list[float]) -> None:
        slave, outputs = self.slave, self.outputs
        start = time.perf_counter()
        slave.setReal(self.input_refs, values)
        slave.doStep(t, h)
        slave.getReal(outputs["Real"])
        slave.getInteger(outputs["Integer"])
        slave.getBoolean(outputs["Boolean"])
        self.elapsed += time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    parser.add_argument("--fmu-dir", type=Path, default=FMU_DIR)
    args = parser.parse_args(argv)

    empty = Timed(args.fmu_dir / "EmptyPython.fmu", "empty")
    estimator = Timed(args.fmu_dir / "FrictionEstimator.fmu", "estimator")
    if (empty.inputs, empty.output_names) != (estimator.inputs, estimator.output_names):
        print(
            "EmptyPython and FrictionEstimator interfaces differ: the comparison would be unfair",
            file=sys.stderr,
        )
        return 1
    rows = synthetic_trace(args.steps, args.step).tolist()
    pair = (empty, estimator)
    for k, values in enumerate(rows):
        t = k * args.step
        first, second = pair if k % 2 == 0 else pair[::-1]
        first.step(t, args.step, values)
        second.step(t, args.step, values)
    per_step = {fmu.slave.instanceName: 1e6 * fmu.elapsed / args.steps for fmu in pair}
    ratio = per_step["estimator"] / per_step["empty"]
    print(f"{args.steps} steps of {args.step * 1e3:g} ms, set 10 inputs + doStep + get all outputs:")
    print(f"  EmptyPython.fmu        {per_step['empty']:6.2f} us/step")
    print(f"  FrictionEstimator.fmu  {per_step['estimator']:6.2f} us/step")
    print(f"  ratio                  {ratio:6.2f}  (target <= 1.5)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
