"""The FMI 3.0 driver of :mod:`roadmu.fmi.conformance`: the FMI 2 call-rule table
``fmi2_call_rules.toml`` run against an FMI 3.0 Co-Simulation FMU.

The FMI 3 variants of the C FMUs share the runtime core with their FMI 2 variants (fmu_instance.c:
phase masks, error state, value checks), so they must answer the same table: each FMI 2 call is
made as its FMI 3 counterpart (the methods of :class:`Driver3`: fmi2GetReal -> fmi3GetFloat64,
fmi2DoStep -> fmi3DoStep, ...) in the state of the same name (stepComplete is FMI 3's Step Mode). Rules with no
FMI 3 counterpart are left out: fmi2SetupExperiment (FMI 3 gives the start time to
fmi3EnterInitializationMode), fmi2GetRealStatus (fmi3DoStep returns lastSuccessfulTime) and
fmi2CancelStep (no asynchronous steps in FMI 3).

    python -m roadmu.fmi.conformance build/fmus/fmi3/VehicleDynamics.fmu
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from pathlib import Path

from fmpy.fmi3 import FMU3Slave, fmi3IntermediateUpdateCallback, fmi3LogMessageCallback

from roadmu.fmi.conformance_driver import DriverBase

# The table's calls that FMI 3 has no counterpart of (see the module docstring; Driver3 has None).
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


class Driver3(DriverBase):
    """One loaded FMI 3 binary; makes instances in a given state and calls raw FMI 3 functions (the
    methods of conformance._Driver, each as its FMI 3 counterpart)."""

    state_functions = (
        "fmi3GetFMUState",
        "fmi3FreeFMUState",
        "fmi3SerializedFMUStateSize",
        "fmi3SerializeFMUState",
        "fmi3DeserializeFMUState",
    )
    byte = ctypes.c_uint8

    null_calls = _NULL_CALLS
    wrong_token_cell = "fmi3InstantiateCoSimulation with a wrong instantiationToken"
    setup_experiment = last_successful_time = cancel_step = None  # no FMI 3 counterpart

    def __init__(self, unzipdir: str) -> None:
        self.load(unzipdir, FMU3Slave, "instantiationToken")
        self.resources = (str(Path(unzipdir) / "resources") + "/").encode()
        self.log = fmi3LogMessageCallback(_ignore_message)  # kept alive with the driver
        self.no_update = fmi3IntermediateUpdateCallback()
        self.pick_variables("Float64", "Int32")

    def raw(self, name: str) -> Callable:
        return getattr(self.slave.dll, name)  # fmpy set argtypes/restype when it loaded the FMU

    def instantiate(self, guid: str | None = None) -> int | None:
        return self.raw("fmi3InstantiateCoSimulation")(
            b"conformance",
            (guid or self.md.instantiationToken).encode(),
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

    def enter_initialization(self, c: int) -> int:
        return self.raw("fmi3EnterInitializationMode")(c, False, 0.0, 0.0, False, 0.0)

    def exit_initialization(self, c: int) -> int:
        return self.raw("fmi3ExitInitializationMode")(c)

    def do_step(self, c: int, h: float, start: float | None = None) -> int:
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        t = self.step if start is None else start
        return self.raw("fmi3DoStep")(c, t, h, True, *map(ctypes.byref, flags), ctypes.byref(last))

    def terminate(self, c: int) -> int:
        return self.raw("fmi3Terminate")(c)

    def reset(self, c: int) -> int:
        return self.raw("fmi3Reset")(c)

    def set_debug_logging(self, c: int) -> int:
        return self.raw("fmi3SetDebugLogging")(c, False, 0, None)

    def first_step(self, c: int) -> int:
        return self.do_step(c, self.step, start=0.0)

    def get_real(self, c: int, vr: int) -> int:
        value = (ctypes.c_double * 1)()
        return self.raw("fmi3GetFloat64")(c, (ctypes.c_uint32 * 1)(vr), 1, value, 1)

    def set_real(self, c: int, vr: int, value: float) -> int:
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
