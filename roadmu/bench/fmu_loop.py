"""Per-step cost of several FMUs in one fmpy FMU2Slave master loop, on the same trace.

Every FMU gets, per communication step, the same five FMI calls (fmi2SetReal of the 10 estimator
inputs, fmi2DoStep, fmi2GetReal, fmi2GetInteger and fmi2GetBoolean of all its outputs), each FMU's
calls are timed separately, and the order of the FMUs rotates from step to step so that all see the
same machine load. An FMU without the estimator inputs
(EmptyC has one input, ``u``) gets its first input set 10 times.

The calls go to the FMU's C functions without ctypes' argument conversion, with value-reference and
value buffers built once, as roadmu/cosim/master.py does (roadmu/fmi/fmpy_raw.py, ``unconverted``): fmpy's
convenience wrappers (``slave.getBoolean(...)``) build ctypes arrays and Python lists per call, a
cost that grows with the number of values and would make an FMU with 15 outputs look dearer than
EmptyC with one for reasons that are not its own.
"""

from __future__ import annotations

import ctypes
import shutil
import time
from collections.abc import Mapping
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave, fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference

from roadmu.bench.trace import INPUT_NAMES
from roadmu.fmi import fmi_logging, pythonfmu_exit
from roadmu.fmi.fmpy_raw import raw_functions, unconverted

KINDS = ("Real", "Integer", "Boolean")
_CTYPES = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean}
_GETTERS = tuple(f"fmi2Get{kind}" for kind in KINDS)


def _refs(values: list[int]) -> ctypes.Array:
    return (fmi2ValueReference * len(values))(*values)


class TimedFmu:
    """One instance of an FMU in the loop, with its accumulated step time [s]."""

    def __init__(self, path: Path, instance: str, parameters: Mapping[str, int] | None = None) -> None:
        """``parameters``: Integer parameter values set before initialisation (e.g. input_set)."""
        md = fmpy.read_model_description(str(path))
        refs = {v.name: v.valueReference for v in md.modelVariables}
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        if set(INPUT_NAMES) <= set(inputs):
            input_refs = [refs[name] for name in INPUT_NAMES]
        else:
            input_refs = [refs[inputs[0]]] * len(INPUT_NAMES)
        self.input_refs = _refs(input_refs)
        self.input_values = (fmi2Real * len(input_refs))()
        self.outputs = []
        for kind in KINDS:
            vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == kind]
            self.outputs.append((f"fmi2Get{kind}", _refs(vrs), len(vrs), (_CTYPES[kind] * len(vrs))()))
        self.name = md.modelName
        self.unzipdir = fmpy.extract(str(path))
        pythonfmu_exit.note_loaded(self.unzipdir)
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=instance,
        )
        self.slave.instantiate(callbacks=fmi_logging.callbacks())
        self.slave.setupExperiment(startTime=0.0)
        if parameters:
            self.slave.setInteger([refs[name] for name in parameters], list(parameters.values()))
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        raw = raw_functions(self.slave)
        functions = {name: unconverted(raw[name]) for name in ("fmi2SetReal", "fmi2DoStep", *_GETTERS)}
        component = ctypes.c_void_p(self.slave.component)
        count = ctypes.c_size_t(len(input_refs))
        self._set = (functions["fmi2SetReal"], component, self.input_refs, count, self.input_values)
        self._do_step = functions["fmi2DoStep"]
        self._gets = [
            (functions[name], component, vrs, ctypes.c_size_t(n), buffer)
            for name, vrs, n, buffer in self.outputs
        ]
        self.elapsed = 0.0
        self.worst_status = 0

    def step(self, t: float, h: float, values: list[float]) -> None:
        set_real, component, vrs, n, buffer = self._set
        start = time.perf_counter()
        buffer[:] = values
        status = set_real(component, vrs, n, buffer)
        status |= self._do_step(component, ctypes.c_double(t), ctypes.c_double(h), 1)
        for get, component, vrs, n, buffer in self._gets:
            status |= get(component, vrs, n, buffer)
        self.elapsed += time.perf_counter() - start
        if status > self.worst_status:
            self.worst_status = status

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def per_step_costs(
    fmus: Mapping[str, Path | tuple[Path, Mapping[str, int]]], trace: np.ndarray, step: float
) -> dict[str, float]:
    """Mean cost [us] of one communication step of each FMU over ``trace`` [T, 10], by the names of
    ``fmus`` (label -> FMU file, or (FMU file, Integer parameters))."""
    timed = []
    for index, fmu in enumerate(fmus.values()):
        path, parameters = (fmu, None) if isinstance(fmu, (str, Path)) else fmu
        timed.append(TimedFmu(Path(path), f"bench{index}", parameters))
    try:
        rows = np.asarray(trace, dtype=float).tolist()
        count = len(timed)
        for k, values in enumerate(rows):
            t = k * step
            for offset in range(count):
                timed[(k + offset) % count].step(t, step, values)
        failed = [label for label, fmu in zip(fmus, timed, strict=True) if fmu.worst_status > 1]
        if failed:
            raise RuntimeError(f"FMI calls of {', '.join(failed)} failed during the benchmark")
        return {label: 1e6 * fmu.elapsed / len(rows) for label, fmu in zip(fmus, timed, strict=True)}
    finally:
        for fmu in timed:
            fmu.close()
