"""Drive an FMI 3.0 Co-Simulation FMU through the FMI 2 call-rule table ``fmi2_call_rules.toml``.

The FMI 3 variants of the C FMUs share the runtime core with their FMI 2 variants (fmu_instance.c:
phase masks, error state, value checks), so they must answer the same table: each FMI 2 call is
made as its FMI 3 counterpart (:data:`FMI3_CALLS`: fmi2GetReal -> fmi3GetFloat64, fmi2DoStep ->
fmi3DoStep, ...) in the state of the same name (stepComplete is FMI 3's Step Mode). Rules with no
FMI 3 counterpart are left out: fmi2SetupExperiment (FMI 3 gives the start time to
fmi3EnterInitializationMode), fmi2GetRealStatus (fmi3DoStep returns lastSuccessfulTime) and
fmi2CancelStep (no asynchronous steps in FMI 3).

    python -m roadmu.fmi.conformance_fmi3 build/fmus/fmi3/VehicleDynamics.fmu
"""

from __future__ import annotations

import argparse
import ctypes
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import fmpy
from fmpy.fmi3 import FMU3Slave, fmi3IntermediateUpdateCallback, fmi3LogMessageCallback

from roadmu.fmi.conformance import STATES, UNKNOWN_VR, Cell, load_rules, status_name

# The table's calls that FMI 3 has no counterpart of (see the module docstring).
NO_FMI3_COUNTERPART = ("fmi2SetupExperiment", "fmi2GetRealStatus of fmi2LastSuccessfulTime", "fmi2CancelStep")
# Every FMI 3 function of the layer that takes an instance, with harmless arguments after it.
_NULL_CALLS: dict[str, tuple] = {
    "fmi3SetDebugLogging": (False, 0, None),
    "fmi3EnterInitializationMode": (False, 0.0, 0.0, False, 0.0),
    "fmi3ExitInitializationMode": (),
    "fmi3Terminate": (),
    "fmi3Reset": (),
    "fmi3GetFloat64": (None, 0, None, 0),
    "fmi3GetInt32": (None, 0, None, 0),
    "fmi3GetBoolean": (None, 0, None, 0),
    "fmi3SetFloat64": (None, 0, None, 0),
    "fmi3SetInt32": (None, 0, None, 0),
    "fmi3SetBoolean": (None, 0, None, 0),
    "fmi3GetFMUState": (None,),
    "fmi3SetFMUState": (None,),
    "fmi3FreeFMUState": (None,),
    "fmi3SerializedFMUStateSize": (None, None),
    "fmi3SerializeFMUState": (None, None, 0),
    "fmi3DeserializeFMUState": (None, 0, None),
    "fmi3EnterStepMode": (),
    "fmi3DoStep": (0.0, 1e-3, True, None, None, None, None),
}


def _ignore_message(environment, status, category, message) -> None:
    """The conformance run judges statuses; the FMU's messages are not needed."""


class _Driver3:
    """One loaded FMI 3 binary; makes instances in a given state and calls raw FMI 3 functions."""

    def __init__(self, unzipdir: str) -> None:
        self.md = fmpy.read_model_description(unzipdir)
        self.slave = FMU3Slave(
            guid=self.md.instantiationToken,
            unzipDirectory=unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="conformance",
        )
        self.resources = (str(Path(unzipdir) / "resources") + "/").encode()
        self.step = float(self.md.defaultExperiment.stepSize or 1e-3)
        self.log = fmi3LogMessageCallback(_ignore_message)  # kept alive with the driver
        self.no_update = fmi3IntermediateUpdateCallback()
        variables = self.md.modelVariables
        self.output = next(v for v in variables if v.causality == "output" and v.type == "Float64")
        self.input = next((v for v in variables if v.causality == "input" and v.type == "Float64"), None)
        self.integer = next((v for v in variables if v.type == "Int32"), None)
        self.fixed = next(
            (v for v in variables if v.causality == "parameter" and v.variability == "fixed"), None
        )

    def raw(self, name: str) -> Callable:
        return getattr(self.slave.dll, name)  # fmpy set argtypes/restype when it loaded the FMU

    def instantiate(self, token: str | None = None) -> int | None:
        return self.raw("fmi3InstantiateCoSimulation")(
            b"conformance",
            (token or self.md.instantiationToken).encode(),
            self.resources,
            *(False, False, False, False),
            None,
            0,
            None,
            self.log,
            self.no_update,
        )

    def free(self, c: int | None) -> None:
        if c:
            self.raw("fmi3FreeInstance")(c)

    def do_step(self, c: int, h: float) -> int:
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        return self.raw("fmi3DoStep")(c, self.step, h, True, *map(ctypes.byref, flags), ctypes.byref(last))

    def enter(self, state: str) -> int:
        """A new instance in ``state`` (every call on the way must succeed)."""
        c = self.instantiate()
        if not c:
            raise RuntimeError("fmi3InstantiateCoSimulation returned NULL with the modelDescription's token")
        path = [
            lambda: self.raw("fmi3EnterInitializationMode")(c, False, 0.0, 0.0, False, 0.0),
            lambda: self.raw("fmi3ExitInitializationMode")(c),
            lambda: self.raw("fmi3DoStep")(c, 0.0, self.step, True, None, None, None, None),
            lambda: self.raw("fmi3Terminate")(c),
        ]
        length = {"instantiated": 0, "initializationMode": 1, "stepComplete": 3, "terminated": 4, "error": 3}
        for call in path[: length[state]]:
            if call() > 1:
                raise RuntimeError(f"a call on the way to {state} failed")
        if state == "error":
            self.get_float64(c, UNKNOWN_VR)
        return c

    def get_float64(self, c: int, vr: int) -> int:
        value = (ctypes.c_double * 1)()
        return self.raw("fmi3GetFloat64")(c, (ctypes.c_uint32 * 1)(vr), 1, value, 1)

    def set_float64(self, c: int, vr: int, value: float) -> int:
        return self.raw("fmi3SetFloat64")(c, (ctypes.c_uint32 * 1)(vr), 1, (ctypes.c_double * 1)(value), 1)

    def set_start(self, c: int, variable) -> int:
        """Set ``variable`` to its start value through the setter of its type."""
        vr = (ctypes.c_uint32 * 1)(variable.valueReference)
        if variable.type == "Float64":
            return self.raw("fmi3SetFloat64")(c, vr, 1, (ctypes.c_double * 1)(float(variable.start)), 1)
        if variable.type == "Boolean":
            value = variable.start in (True, "true", 1, "1")
            return self.raw("fmi3SetBoolean")(c, vr, 1, (ctypes.c_bool * 1)(value), 1)
        return self.raw("fmi3SetInt32")(c, vr, 1, (ctypes.c_int32 * 1)(int(variable.start)), 1)

    def get_fmu_state(self, c: int) -> int:
        state = ctypes.c_void_p()
        status = self.raw("fmi3GetFMUState")(c, ctypes.byref(state))
        if status <= 1:
            self.raw("fmi3FreeFMUState")(c, ctypes.byref(state))
        return status

    def truncated_state(self, c: int) -> int:
        state = ctypes.c_void_p()
        self.raw("fmi3GetFMUState")(c, ctypes.byref(state))
        size = ctypes.c_size_t()
        self.raw("fmi3SerializedFMUStateSize")(c, state, ctypes.byref(size))
        buffer = (ctypes.c_uint8 * size.value)()
        self.raw("fmi3SerializeFMUState")(c, state, buffer, size)
        self.raw("fmi3FreeFMUState")(c, ctypes.byref(state))
        copy = ctypes.c_void_p()
        return self.raw("fmi3DeserializeFMUState")(c, buffer, size.value // 2, ctypes.byref(copy))


def _calls(d: _Driver3) -> dict[str, Callable[[int], int] | None]:
    """The table's FMI 2 call names -> the FMI 3 call (None: the FMU has no such variable)."""
    return {
        "fmi2EnterInitializationMode": lambda c: d.raw("fmi3EnterInitializationMode")(
            c, False, 0.0, 0.0, False, 0.0
        ),
        "fmi2ExitInitializationMode": lambda c: d.raw("fmi3ExitInitializationMode")(c),
        "fmi2DoStep": lambda c: d.do_step(c, d.step),
        "fmi2DoStep with h = 0": lambda c: d.do_step(c, 0.0),
        "fmi2DoStep with h < 0": lambda c: d.do_step(c, -d.step),
        "fmi2Terminate": lambda c: d.raw("fmi3Terminate")(c),
        "fmi2Reset": lambda c: d.raw("fmi3Reset")(c),
        "fmi2SetDebugLogging": lambda c: d.raw("fmi3SetDebugLogging")(c, False, 0, None),
        "fmi2GetReal of an output": lambda c: d.get_float64(c, d.output.valueReference),
        "fmi2GetReal of an unknown value reference": lambda c: d.get_float64(c, UNKNOWN_VR),
        "fmi2GetReal of an Integer variable": (lambda c: d.get_float64(c, d.integer.valueReference))
        if d.integer
        else None,
        "fmi2SetReal of an input": (
            lambda c: d.set_float64(c, d.input.valueReference, float(d.input.start or 0.0))
        )
        if d.input
        else None,
        "fmi2SetReal of an output": lambda c: d.set_float64(c, d.output.valueReference, 0.0),
        "fmi2SetReal of an unknown value reference": lambda c: d.set_float64(c, UNKNOWN_VR, 0.0),
        "setting a fixed parameter": (lambda c: d.set_start(c, d.fixed)) if d.fixed else None,
        "fmi2GetFMUstate": d.get_fmu_state,
        "fmi2DeSerializeFMUstate of a truncated state": d.truncated_state,
    }


def check_fmu3(fmu: str | Path, rules: dict | None = None) -> list[Cell]:
    """Run every rule of the table that has an FMI 3 counterpart on ``fmu``; one Cell per (call,
    state) under the table's FMI 2 call name, plus the wrong token and the NULL-instance cells."""
    rules = rules or load_rules()
    unzipdir = fmpy.extract(str(fmu), tempfile.mkdtemp(prefix="roadmu-conformance3-"))
    try:
        driver = _Driver3(unzipdir)
        calls = _calls(driver)
        cells = []
        for rule in rules["rule"]:
            action = None if rule["call"] in NO_FMI3_COUNTERPART else calls[rule["call"]]
            for state in STATES if action else ():
                if state in rule["expect"]:
                    c = driver.enter(state)
                    cells.append(Cell(rule["call"], state, rule["expect"][state], status_name(action(c))))
                    driver.free(c)
        c = driver.instantiate(token="{00000000-0000-0000-0000-000000000000}")
        cells.append(
            Cell(
                "instantiate with a wrong token",
                "-",
                rules["instantiate_wrong_guid"]["expect"],
                "null" if not c else "an instance",
            )
        )
        driver.free(c)
        for name, args in _NULL_CALLS.items():
            got = status_name(driver.raw(name)(None, *args))
            cells.append(Cell(f"{name} with a NULL instance", "-", rules["null_instance"]["expect"], got))
        driver.slave.freeLibrary()
        return cells
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Check an FMI 3 FMU against roadmu's call-rule table.")
    parser.add_argument("fmu", type=Path)
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        parser.error(f"{args.fmu} is not a file")
    cells = check_fmu3(args.fmu)
    for cell in cells:
        print(
            f"{'  ' if cell.passed else 'XX'} {cell.call} | {cell.state} | expected {cell.expected} | got {cell.got}"
        )
    failed = sum(not cell.passed for cell in cells)
    print(f"{len(cells) - failed} of {len(cells)} cells as the table expects")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
