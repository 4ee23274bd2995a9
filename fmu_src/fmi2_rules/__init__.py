"""The FMI 2 call rules a pythonfmu 0.7.0 slave can keep itself; shared by the project's Python FMUs.

pythonfmu 0.7.0's binary forwards every call to Python whatever state the instance is in, turns any
Python exception into fmi2Fatal, maps ``do_step``'s result to fmi2OK or fmi2Discard only, and does not
pass the GUID of fmi2Instantiate to Python. Within that, :class:`RuledSlave`

- tracks the FMI 2 state (instantiated, initializationMode, stepComplete, terminated);
- refuses fmi2DoStep outside stepComplete, and with a step size that is not positive and finite: it
  logs an fmi2Error message worded as the C runtime's and returns False (fmi2Discard), and the model
  does not advance;
- ignores a fixed parameter set after initialisation, with an fmi2Error message, so fmi2GetReal goes
  on reporting the value in use;
- ignores, with an fmi2Error message, a value set for an unknown value reference, a variable of
  another type or an output, and a truncated or foreign serialized state, instead of raising: an
  exception in pythonfmu 0.7.0 is not only fmi2Fatal, its handler (``cleanPyObject``) also drops
  the references to the Python instance and class, so any later call on any instance of the FMU in
  the process may crash;
- registers variables declaratively: every getter and setter is a named function bound with
  functools.partial (no lambdas).

The project's FMUs do not depend on these checks any more: their binary is a C guard in front of
pythonfmu's (roadmu/fmi/pythonfmu_guard.py) that refuses every such call with fmi2Error before it
reaches Python, so the checks here answer only for a bare pythonfmu binary. What each of the two does
is in the FrictionEstimator readme.
"""

import json
from functools import partial
from math import isfinite
from operator import getitem, setitem

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
CASTS = {"Real": float, "Integer": int, "Boolean": bool}
_BEFORE_INITIALIZATION_ENDS = ("instantiated", "initializationMode")
_REFUSED = "refused by roadmu_fmi2_rules"  # key of the state a refused fmi2DeSerializeFMUstate gives


def item_getter(values, key):
    """A getter reading ``values[key]`` (a list or dict the slave keeps and updates in place)."""
    return partial(getitem, values, key)


def item_setter(values, key):
    """A setter writing ``values[key]``."""
    return partial(setitem, values, key)


class RuledSlave(Fmi2Slave):
    """Fmi2Slave that keeps the FMI 2 state and refuses the calls it can (see the module doc)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.phase = "instantiated"

    def register(self, variable, getter, setter=None):
        """Register one interface.json entry with the given getter and setter."""
        self.register_variable(
            TYPES[variable["type"]](
                variable["name"],
                causality=Fmi2Causality[variable["causality"]],
                variability=Fmi2Variability[variable["variability"]],
                getter=getter,
                setter=setter,
            )
        )

    def parameter_setter(self, name, values, cast):
        """A setter for fixed parameter ``name`` stored as ``values[name] = cast(value)``: refused once
        initialised."""
        return partial(self._set_parameter, name, values, cast)

    def _set_parameter(self, name, values, cast, value):
        if self.phase in _BEFORE_INITIALIZATION_ENDS:
            values[name] = cast(value)
            return
        self.log(
            f"fmi2Set: parameter {name} is fixed: it can only be set before initialization ends; "
            f"{value!r} ignored, {values[name]!r} stays in use",
            Fmi2Status.error,
        )

    def set_real(self, vrs, values):
        self._set("fmi2SetReal", Real, vrs, values)

    def set_integer(self, vrs, values):
        self._set("fmi2SetInteger", Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set("fmi2SetBoolean", Boolean, vrs, values)

    def _set(self, function, kind, vrs, values):
        variables = self.vars
        for vr, value in zip(vrs, values, strict=True):
            variable = variables.get(vr)
            if variable is None:
                problem = f"no variable has value reference {vr}"
            elif not isinstance(variable, kind):
                problem = f"{variable.name} (value reference {vr}) is not of type {kind.__name__}"
            elif variable.setter is None:
                problem = f"{variable.name} is an output and cannot be set"
            else:
                variable.setter(value)
                continue
            self.log(f"{function}: {problem}; value ignored", Fmi2Status.error)

    @staticmethod
    def _fmu_state_from_bytes(state):
        # pythonfmu calls this on the class, so the refusal is logged by restorable() later.
        try:
            return json.loads(state.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as error:
            return {_REFUSED: f"the serialized state is not one of this FMU's ({error})"}

    def restorable(self, state):
        """False, after logging why, if ``state`` came from a serialized state that was refused."""
        if _REFUSED not in state:
            return True
        self.log(f"fmi2SetFMUstate: {state[_REFUSED]}; state not restored", Fmi2Status.error)
        return False

    def _set_fmu_state(self, state):
        if self.restorable(state):
            super()._set_fmu_state(state)

    def enter_initialization_mode(self):
        self.phase = "initializationMode"

    def exit_initialization_mode(self):
        self.phase = "stepComplete"

    def terminate(self):
        self.phase = "terminated"

    def step_refused(self, current_time, step_size):
        """True, after logging why, if this fmi2DoStep must not advance the model."""
        if self.phase != "stepComplete":
            reason = f"not allowed in state {self.phase}"
        elif not (step_size > 0.0 and isfinite(step_size) and isfinite(current_time)):
            reason = (
                "the communication step size must be positive and finite "
                f"(got h = {step_size:g} at t = {current_time:g})"
            )
        else:
            return False
        self.log(f"fmi2DoStep: {reason}; step refused", Fmi2Status.error)
        return True
