"""Drive an FMI 2.0 (or 3.0) Co-Simulation FMU through the call-rule table ``fmi2_call_rules.toml``.

For every rule and every state the table names, a fresh instance is brought into that state and the
call is made through the FMU's raw C functions (fmpy's wrappers raise on fmi2Error and hide the
status); the status it returns is recorded next to the one the table expects. The same table is
run against the C FMUs and the pythonfmu FMUs, so the two kinds of FMU are held to the same rules,
and against the FMI 3 variants of the C FMUs, each call made as its FMI 3 counterpart
(:mod:`roadmu.fmi.conformance_fmi3`).

    python -m roadmu.fmi.conformance build/fmus/FrictionEstimatorNative.fmu

prints one line per cell (``call | state | expected | got``) and exits 1 if any cell differs.
A process that loads a pythonfmu FMU must end through :mod:`roadmu.fmi.pythonfmu_exit`.
"""

from __future__ import annotations

import argparse
import ctypes
import shutil
import sys
import tempfile
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave, fmi2CoSimulation, fmi2LastSuccessfulTime

from roadmu.fmi import fmi_logging, pythonfmu_exit
from roadmu.fmi.conformance_driver import UNKNOWN_VR, DriverBase, status_name
from roadmu.fmi.pythonfmu_guard import is_guarded

RULES_PATH = Path(__file__).with_name("fmi2_call_rules.toml")
STATES = ("instantiated", "initializationMode", "stepComplete", "terminated", "error")
# Every FMI 2 Co-Simulation function that takes an instance, with arguments after it that are
# harmless whatever the function does with them.
_NULL_CALLS: dict[str, tuple] = {
    "fmi2SetDebugLogging": (0, 0, None),
    "fmi2SetupExperiment": (0, 0.0, 0.0, 0, 0.0),
    "fmi2EnterInitializationMode": (),
    "fmi2ExitInitializationMode": (),
    "fmi2Terminate": (),
    "fmi2Reset": (),
    "fmi2GetReal": (None, 0, None),
    "fmi2GetInteger": (None, 0, None),
    "fmi2GetBoolean": (None, 0, None),
    "fmi2GetString": (None, 0, None),
    "fmi2SetReal": (None, 0, None),
    "fmi2SetInteger": (None, 0, None),
    "fmi2SetBoolean": (None, 0, None),
    "fmi2SetString": (None, 0, None),
    "fmi2GetFMUstate": (None,),
    "fmi2SetFMUstate": (None,),
    "fmi2FreeFMUstate": (None,),
    "fmi2SerializedFMUstateSize": (None, None),
    "fmi2SerializeFMUstate": (None, None, 0),
    "fmi2DeSerializeFMUstate": (None, 0, None),
    "fmi2GetDirectionalDerivative": (None, 0, None, 0, None, None),
    "fmi2SetRealInputDerivatives": (None, 0, None, None),
    "fmi2GetRealOutputDerivatives": (None, 0, None, None),
    "fmi2DoStep": (0.0, 1e-3, 1),
    "fmi2CancelStep": (),
    "fmi2GetStatus": (0, None),
    "fmi2GetRealStatus": (0, None),
    "fmi2GetIntegerStatus": (0, None),
    "fmi2GetBooleanStatus": (0, None),
    "fmi2GetStringStatus": (0, None),
}


# Cells a bare pythonfmu 0.7.0 binary cannot be put through without crashing the process: the call
# raises in Python (Fmi2Slave.get_real has no other way to refuse), and pythonfmu's exception handler
# answers fmi2Fatal and drops its references to the Python instance and class (cleanPyObject), so later
# calls use freed objects. The error state is only reached through such a call. The project's own
# pythonfmu FMUs have the C guard in front of that binary (roadmu/fmi/pythonfmu_guard.py), which
# refuses these calls itself: they run every cell, the NULL-instance ones too.
PYTHONFMU_NOT_RUN = {
    "fmi2GetReal of an unknown value reference": "Fmi2Slave.get_real raises; pythonfmu 0.7.0 then frees the instance",
    "fmi2GetReal of an Integer variable": "Fmi2Slave.get_real raises; pythonfmu 0.7.0 then frees the instance",
}
PYTHONFMU_UNREACHABLE_STATES = {
    "error": "no call of a pythonfmu 0.7.0 FMU returns fmi2Error, so the error state does not exist",
}
NOT_RUN = "not run"


@dataclass(frozen=True)
class Cell:
    """One checked call: the table's expectation and what the FMU returned."""

    call: str
    state: str
    expected: str
    got: str

    @property
    def passed(self) -> bool:
        return self.expected == self.got


class _Driver(DriverBase):
    """One loaded FMU binary; makes instances in a given state and calls raw FMI functions."""

    state_functions = (
        "fmi2GetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
    )

    def __init__(self, unzipdir: str) -> None:
        self.load(unzipdir, FMU2Slave, "guid")
        self.resources = (Path(unzipdir) / "resources").as_uri().encode()
        self.pick_variables("Real", "Integer")

    null_calls = _NULL_CALLS
    wrong_token_cell = "fmi2Instantiate with a wrong GUID"

    def raw(self, name: str) -> Callable:
        # fmpy sets argtypes/restype on the library's function objects when it loads the FMU.
        return getattr(self.slave.dll, name)

    # The table's lifecycle calls (the FMI 3 driver has the same methods).
    def setup_experiment(self, c: int) -> int:
        return self.raw("fmi2SetupExperiment")(c, 0, 0.0, 0.0, 0, 0.0)

    def enter_initialization(self, c: int) -> int:
        return self.raw("fmi2EnterInitializationMode")(c)

    def exit_initialization(self, c: int) -> int:
        return self.raw("fmi2ExitInitializationMode")(c)

    def do_step(self, c: int, h: float) -> int:
        return self.raw("fmi2DoStep")(c, self.step, h, 1)

    def terminate(self, c: int) -> int:
        return self.raw("fmi2Terminate")(c)

    def reset(self, c: int) -> int:
        return self.raw("fmi2Reset")(c)

    def set_debug_logging(self, c: int) -> int:
        return self.raw("fmi2SetDebugLogging")(c, 0, 0, None)

    def last_successful_time(self, c: int) -> int:
        value = ctypes.c_double()
        return self.raw("fmi2GetRealStatus")(c, fmi2LastSuccessfulTime, ctypes.byref(value))

    def cancel_step(self, c: int) -> int:
        return self.raw("fmi2CancelStep")(c)

    def instantiate(self, guid: str | None = None) -> int | None:
        return self.raw("fmi2Instantiate")(
            b"conformance",
            fmi2CoSimulation,
            (guid or self.md.guid).encode(),
            self.resources,
            ctypes.byref(fmi_logging.callbacks()),
            0,
            0,
        )

    def free(self, c: int | None) -> None:
        if c:
            self.raw("fmi2FreeInstance")(c)

    def first_step(self, c: int) -> int:
        return self.raw("fmi2DoStep")(c, 0.0, self.step, 1)

    def get_real(self, c: int, vr: int) -> int:
        value = (ctypes.c_double * 1)()
        return self.raw("fmi2GetReal")(c, (ctypes.c_uint * 1)(vr), 1, value)

    def set_real(self, c: int, vr: int, value: float) -> int:
        return self.raw("fmi2SetReal")(c, (ctypes.c_uint * 1)(vr), 1, (ctypes.c_double * 1)(value))

    def set_start(self, c: int, variable) -> int:
        """Set ``variable`` to its start value through the setter of its type."""
        vr = (ctypes.c_uint * 1)(variable.valueReference)
        if variable.type == "Real":
            return self.raw("fmi2SetReal")(c, vr, 1, (ctypes.c_double * 1)(float(variable.start)))
        value = (
            int(variable.start in (True, "true", 1, "1"))
            if variable.type == "Boolean"
            else int(variable.start)
        )
        function = "fmi2SetInteger" if variable.type == "Integer" else "fmi2SetBoolean"
        return self.raw(function)(c, vr, 1, (ctypes.c_int * 1)(value))


def _calls(d) -> dict[str, Callable[[int], int] | None]:
    """The table's call names -> what they do to an instance of driver ``d`` (FMI 2 or FMI 3; None:
    the FMU has no such variable, or FMI 3 has no such call)."""
    return {
        "fmi2SetupExperiment": d.setup_experiment,
        "fmi2EnterInitializationMode": d.enter_initialization,
        "fmi2ExitInitializationMode": d.exit_initialization,
        "fmi2DoStep": partial(_step, d, d.step),
        "fmi2DoStep with h = 0": partial(_step, d, 0.0),
        "fmi2DoStep with h < 0": partial(_step, d, -d.step),
        "fmi2Terminate": d.terminate,
        "fmi2Reset": d.reset,
        "fmi2SetDebugLogging": d.set_debug_logging,
        "fmi2GetReal of an output": partial(_get, d, d.output),
        "fmi2GetReal of an unknown value reference": partial(_get, d, None),
        "fmi2GetReal of an Integer variable": partial(_get, d, d.integer) if d.integer else None,
        "fmi2SetReal of an input": partial(_set, d, d.input, float(d.input.start or 0.0))
        if d.input
        else None,
        "fmi2SetReal of an output": partial(_set, d, d.output, 0.0),
        "fmi2SetReal of an unknown value reference": partial(_set, d, None, 0.0),
        "setting a fixed parameter": partial(d.set_start, variable=d.fixed) if d.fixed else None,
        "fmi2GetFMUstate": d.get_fmu_state,
        "fmi2DeSerializeFMUstate of a truncated state": d.truncated_state,
        "fmi2GetRealStatus of fmi2LastSuccessfulTime": d.last_successful_time,
        "fmi2CancelStep": d.cancel_step,
    }


def _step(d, h: float, c: int) -> int:
    return d.do_step(c, h)


def _get(d, variable, c: int) -> int:
    """Get ``variable`` as a Real (FMI 3: Float64); None: an unknown value reference."""
    return d.get_real(c, UNKNOWN_VR if variable is None else variable.valueReference)


def _set(d, variable, value: float, c: int) -> int:
    return d.set_real(c, UNKNOWN_VR if variable is None else variable.valueReference, value)


def load_rules(path: Path = RULES_PATH) -> dict:
    with path.open("rb") as stream:
        return tomllib.load(stream)


def _driver(unzipdir: str):
    """The driver of the FMU's FMI version (FMI 3: roadmu.fmi.conformance_fmi3)."""
    if fmpy.read_model_description(unzipdir).fmiVersion.startswith("3"):
        from roadmu.fmi.conformance_fmi3 import Driver3

        return Driver3(unzipdir)
    return _Driver(unzipdir)


def check_fmu(fmu: str | Path, rules: dict | None = None, null_instance: bool = True) -> list[Cell]:
    """Run every rule of the table on ``fmu`` (FMI 2 or FMI 3: calls the FMI 3 API has no counterpart
    of are left out); one Cell per (call, state), plus the GUID (token) and, if
    ``null_instance``, the NULL-instance cells. On a pythonfmu FMU without the guard the cells of
    PYTHONFMU_NOT_RUN and PYTHONFMU_UNREACHABLE_STATES and the NULL-instance cells (its binary
    dereferences a NULL instance and crashes the process) are recorded as "not run"."""
    rules = rules or load_rules()
    unzipdir = fmpy.extract(str(fmu), tempfile.mkdtemp(prefix="roadmu-conformance-"))
    try:
        pythonfmu_exit.note_loaded(unzipdir)
        bare_pythonfmu = pythonfmu_exit.is_pythonfmu(unzipdir) and not is_guarded(unzipdir)
        driver = _driver(unzipdir)
        calls = _calls(driver)
        cells = []
        for rule in rules["rule"]:
            action = calls[rule["call"]]
            if action is None:
                continue
            for state in STATES:
                if state not in rule["expect"]:
                    continue
                if bare_pythonfmu and (
                    rule["call"] in PYTHONFMU_NOT_RUN or state in PYTHONFMU_UNREACHABLE_STATES
                ):
                    got = NOT_RUN
                else:
                    c = driver.enter(state)
                    got = status_name(action(c))
                    driver.free(c)
                cells.append(Cell(rule["call"], state, rule["expect"][state], got))
        c = driver.instantiate(guid="{00000000-0000-0000-0000-000000000000}")
        got = "null" if not c else "an instance"
        driver.free(c)
        cells.append(Cell(driver.wrong_token_cell, "-", rules["instantiate_wrong_guid"]["expect"], got))
        if null_instance:
            expected = rules["null_instance"]["expect"]
            for name, args in driver.null_calls.items():
                got = NOT_RUN if bare_pythonfmu else status_name(driver.raw(name)(None, *args))
                cells.append(Cell(f"{name} with a NULL instance", "-", expected, got))
        return cells
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Check an FMU against roadmu's FMI 2 call-rule table.")
    parser.add_argument("fmu", type=Path)
    parser.add_argument("--no-null-instance", action="store_true", help="skip the NULL-instance calls")
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        parser.error(f"{args.fmu} is not a file")
    cells = check_fmu(args.fmu, null_instance=not args.no_null_instance)
    for cell in cells:
        mark = "  " if cell.passed else "XX"
        print(f"{mark} {cell.call} | {cell.state} | expected {cell.expected} | got {cell.got}")
    failed = sum(not cell.passed for cell in cells)
    print(f"{len(cells) - failed} of {len(cells)} cells as the table expects")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(pythonfmu_exit.finish(main()))
