"""What the conformance drivers of FMI 2 and FMI 3 share (roadmu.fmi.conformance, conformance_fmi3):
loading the binary, the way into each state of the call-rule table, the variables its calls use and
its FMU-state cells. Kept apart so that both drivers import it and neither imports the other.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable

import fmpy

from roadmu.fmi.fmi_logging import STATUS_NAMES

UNKNOWN_VR = 1_000_000  # no FMU of the project has this many variables


def status_name(status: int) -> str:
    """The FMI status' name (fmi2OK ...), or ``status <n>`` for a number no FMI version defines."""
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"status {status}"


class DriverBase:
    """What the drivers of both FMI versions share: loading the binary, the way into each state, the
    variables the table's calls use and its FMU-state cells (``state_functions`` names the version's
    get, free, serialized-size, serialize and deserialize functions, ``byte`` its byte type). A
    driver adds instantiate, free and one method per lifecycle call (None: no such call)."""

    state_functions: tuple[str, str, str, str, str]
    byte: type = ctypes.c_char

    def raw(self, name: str) -> Callable:
        raise NotImplementedError

    def load(self, unzipdir: str, slave_class: type, token: str) -> None:
        """Read the modelDescription and load the binary with fmpy's ``slave_class`` (FMU2Slave or
        FMU3Slave); ``token`` names the description's attribute that holds the GUID."""
        self.md = fmpy.read_model_description(unzipdir)
        self.slave = slave_class(
            guid=getattr(self.md, token),
            unzipDirectory=unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="conformance",
        )

    def enter(self, state: str) -> int:
        """A new instance in ``state`` (every call on the way must succeed)."""
        c = self.instantiate()
        if not c:
            raise RuntimeError("instantiating with the modelDescription's token returned NULL")
        setup = [self.setup_experiment] if self.setup_experiment else []  # FMI 2 only
        path = {"instantiated": [], "initializationMode": [*setup, self.enter_initialization]}
        path["stepComplete"] = [*path["initializationMode"], self.exit_initialization, self.first_step]
        path["terminated"] = [*path["stepComplete"], self.terminate]
        path["error"] = path["stepComplete"]
        for call in path[state]:
            status = call(c)
            if status > 1:
                raise RuntimeError(f"{call.__name__} returned {status_name(status)} on the way to {state}")
        if state == "error":
            self.get_real(c, UNKNOWN_VR)
        return c

    def pick_variables(self, real: str, integer: str) -> None:
        """The step and the variables the table's calls use, from ``self.md`` (``real`` and
        ``integer``: the version's type names); None where the FMU has no such variable."""
        self.step = float(self.md.defaultExperiment.stepSize or 1e-3)
        variables = self.md.modelVariables
        self.output = next(v for v in variables if v.causality == "output" and v.type == real)
        self.input = next((v for v in variables if v.causality == "input" and v.type == real), None)
        self.integer = next((v for v in variables if v.type == integer), None)
        self.fixed = next(
            (v for v in variables if v.causality == "parameter" and v.variability == "fixed"), None
        )

    def get_fmu_state(self, c: int) -> int:
        get, free = self.state_functions[:2]
        state = ctypes.c_void_p()
        status = self.raw(get)(c, ctypes.byref(state))
        if status <= 1:
            self.raw(free)(c, ctypes.byref(state))
        return status

    def truncated_state(self, c: int) -> int:
        get, free, size_of, serialize, deserialize = self.state_functions
        state = ctypes.c_void_p()
        self.raw(get)(c, ctypes.byref(state))
        size = ctypes.c_size_t()
        self.raw(size_of)(c, state, ctypes.byref(size))
        buffer = (self.byte * size.value)()
        self.raw(serialize)(c, state, buffer, size)
        self.raw(free)(c, ctypes.byref(state))
        copy = ctypes.c_void_p()
        return self.raw(deserialize)(c, buffer, size.value // 2, ctypes.byref(copy))
