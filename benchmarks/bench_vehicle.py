"""Benchmark VehicleDynamics.fmu against the do-nothing EmptyC.fmu in the same fmpy loop.

    python benchmarks/bench_vehicle.py [--repeats 5]

Runs a 10 s braking run at 1 ms communication steps with fmpy.simulate_fmu, and the same number
of steps of EmptyC.fmu, alternating the two so that both see the same machine load; prints the
median wall time per simulated second and the cost ratio. Absolute times on a shared machine are
noisy: quote the ratio.
"""

from __future__ import annotations

import argparse
import statistics
import time

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

from roadmu.fmi import fmi_logging
from roadmu.paths import FMU_DIR

STOP_TIME = 10.0
STEP = 1e-3


def _time_run(fmu: str, **kwargs) -> float:
    start = time.perf_counter()
    fmpy.simulate_fmu(fmu, stop_time=STOP_TIME, output_interval=STEP, **kwargs)
    return time.perf_counter() - start


def _time_raw_loop(fmu: str, input_name: str, output_name: str, values: dict[str, float]) -> float:
    """Set one input, step, get one output per 1 ms step: the FMU's own cost plus a minimal master."""
    description = fmpy.read_model_description(fmu)
    refs = {v.name: v.valueReference for v in description.modelVariables}
    slave = FMU2Slave(
        guid=description.guid,
        unzipDirectory=fmpy.extract(fmu),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="bench",
    )
    slave.instantiate(callbacks=fmi_logging.callbacks())
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in values.items():
        slave.setReal([refs[name]], [value])
    slave.exitInitializationMode()
    vr_in, vr_out = [refs[input_name]], [refs[output_name]]
    steps = int(round(STOP_TIME / STEP))
    start = time.perf_counter()
    for k in range(steps):
        slave.setReal(vr_in, [150.0 if k > 500 else 0.0])
        slave.doStep(k * STEP, STEP)
        slave.getReal(vr_out)
    elapsed = time.perf_counter() - start
    slave.terminate()
    slave.freeInstance()
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    vehicle, empty = str(FMU_DIR / "VehicleDynamics.fmu"), str(FMU_DIR / "EmptyC.fmu")
    braking = np.array(
        [(0.0, 0.0, 0.0, 0.0), (0.5, 0.0, 0.0, 0.0), (0.6, 150.0, 0.0, 0.0), (STOP_TIME, 150.0, 0.0, 0.0)],
        dtype=[("time", float), ("p_demand", float), ("throttle", float), ("steer", float)],
    )
    constant = np.array([(0.0, 1.0), (STOP_TIME, 1.0)], dtype=[("time", float), ("u", float)])
    snow = {"mu_left": 0.35, "mu_right": 0.35, "mu_left_after": 0.35, "mu_right_after": 0.35}
    times: dict[str, list[float]] = {
        key: [] for key in ("sim_vehicle", "sim_empty", "raw_vehicle", "raw_empty")
    }
    for _ in range(args.repeats):
        times["sim_vehicle"].append(_time_run(vehicle, input=braking, start_values=snow))
        times["sim_empty"].append(_time_run(empty, input=constant))
        times["raw_vehicle"].append(_time_raw_loop(vehicle, "p_demand", "vx", snow))
        times["raw_empty"].append(_time_raw_loop(empty, "u", "y", {}))
    median = {key: statistics.median(values) for key, values in times.items()}
    steps = STOP_TIME / STEP
    print(f"10 s braking run (ABS on snow), 1 ms communication steps, median of {args.repeats}")
    print(f"{'loop':<44}{'FMU':<18}{'wall s / sim s':>15}{'us / step':>11}")
    rows = [
        ("fmpy.simulate_fmu (records every output)", "EmptyC", "sim_empty"),
        ("fmpy.simulate_fmu (records every output)", "VehicleDynamics", "sim_vehicle"),
        ("FMU2Slave loop (1 set, doStep, 1 get)", "EmptyC", "raw_empty"),
        ("FMU2Slave loop (1 set, doStep, 1 get)", "VehicleDynamics", "raw_vehicle"),
    ]
    for loop, name, key in rows:
        print(f"{loop:<44}{name:<18}{median[key] / STOP_TIME:>15.4f}{median[key] / steps * 1e6:>11.1f}")
    print(
        f"ratio VehicleDynamics / EmptyC in fmpy.simulate_fmu: {median['sim_vehicle'] / median['sim_empty']:.2f}"
    )
    print(
        f"ratio VehicleDynamics / EmptyC in the FMU2Slave loop: {median['raw_vehicle'] / median['raw_empty']:.2f}"
    )
    physics = (median["raw_vehicle"] - median["raw_empty"]) / steps * 1e6
    print(f"physics alone: {physics:.1f} us per 1 ms step (4 internal sub-steps)")


if __name__ == "__main__":
    main()
