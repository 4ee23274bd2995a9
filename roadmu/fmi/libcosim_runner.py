"""Run one FMU in libcosim (Open Simulation Platform, via libcosimpy): the second importer.

Every FMU of the project must give the same results here as in fmpy; the tests compare both.
Inputs are overridden through libcosim's override manipulator before each step, like an fmpy
master that sets inputs at each communication point.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import fmpy
import numpy as np

NANOSECONDS = 1_000_000_000


def run_libcosim(
    fmu: Path,
    stop_time: float,
    step: float,
    outputs: Sequence[str],
    parameters: Mapping[str, float | int | bool] | None = None,
    inputs: Mapping[str, Callable[[float], float]] | None = None,
) -> dict[str, np.ndarray]:
    """Simulate ``fmu`` from 0 to ``stop_time`` [s] with communication step ``step`` [s].

    ``inputs`` maps input names to functions of time [s]; they are applied at the start of each
    step. Returns ``time`` (the communication points after each step) and each named output.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    description = fmpy.read_model_description(str(fmu))
    variables = {v.name: v for v in description.modelVariables}
    execution = CosimExecution.from_step_size(step_size=int(round(step * NANOSECONDS)))
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="fmu"))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)

    for name, value in (parameters or {}).items():
        variable = variables[name]
        if variable.type == "Real":
            execution.real_initial_value(index, variable.valueReference, float(value))
        elif variable.type == "Integer":
            execution.integer_initial_value(index, variable.valueReference, int(value))
        else:
            execution.boolean_initial_value(index, variable.valueReference, bool(value))

    input_refs = {name: variables[name].valueReference for name in (inputs or {})}
    output_refs = {
        kind: [variables[n].valueReference for n in outputs if variables[n].type == kind]
        for kind in ("Real", "Integer", "Boolean")
    }
    readers = {
        "Real": observer.last_real_values,
        "Integer": observer.last_integer_values,
        "Boolean": observer.last_boolean_values,
    }
    steps = int(round(stop_time / step))
    recorded: dict[str, list] = {name: [] for name in outputs}
    times = []
    for k in range(steps):
        t = k * step
        for name, signal in (inputs or {}).items():
            manipulator.slave_real_values(index, [input_refs[name]], [float(signal(t))])
        if not execution.step():
            raise RuntimeError(f"libcosim failed to step {fmu.name} at t = {t} s")
        times.append(t + step)
        for kind, refs in output_refs.items():
            if refs:
                values = readers[kind](index, refs)
                for name, value in zip(
                    [n for n in outputs if variables[n].type == kind], values, strict=True
                ):
                    recorded[name].append(value)
    result = {"time": np.array(times)}
    result.update({name: np.array(values) for name, values in recorded.items()})
    return result
