"""The pythonfmu facade both estimator FMUs share (FrictionEstimator, FrictionEstimatorModelBased).

The variables are registered from ``interface.json`` (the build's copy of the estimator's
interface.toml) in file order, so their value references are those of the generated
modelDescription.xml; the two estimators have one interface, so one facade. A subclass names its
estimator (``make_estimator``) and how one communication step runs it (``advance``); the call rules
are :class:`RuledSlave`'s. Bad input is logged with status fmi2Warning and flagged on
``input_fault``/``input_fault_code`` (pythonfmu 0.7.0's do_step returns only OK or Discard); an
impossible calibration raises at fmi2ExitInitializationMode with the message naming the parameter.

Outputs are served from a list of plain Python values (``_outputs``, in registration order), read
by the same kind of C-level item getter as the inputs and EmptyPython's variables. pythonfmu 0.7.0
calls one getter per value reference on every fmi2Get*, and converting numpy array elements there,
15 per step, cost more than the estimator's own step between sample-grid points. The list is
refreshed from the estimator (``_publish``) only when its outputs can have changed: when the
extractor's sample-grid index moves (every output changes only on a grid point), at
fmi2ExitInitializationMode and when a state is restored.

FMU state: pythonfmu's default ``_get_fmu_state`` saves only the registered variables; the overrides
below also save the estimator's whole state (buffers, braking state, held estimates, fitted curves)
as plain data, which pythonfmu's JSON serialisation stores exactly.
"""

import json
import os

from pythonfmu.enums import Fmi2Status
from roadmu_estimator.inputs import WHEELS
from roadmu_fmi2_rules import CASTS, RuledSlave, item_getter, item_setter

INPUT_NAMES = ("vx", *(f"omega_{w}" for w in WHEELS), *(f"p_{w}" for w in WHEELS), "mass")


# The per-wheel outputs (name prefix, estimator array attribute; the order of the estimator's
# wheel_lists), then the scalar outputs.
WHEEL_OUTPUTS = (
    ("mu_hat", "mu_hat"),
    ("mu_valid", "valid"),
    ("road_class", "road_class"),
    ("in_domain", "in_domain"),
)
OUTPUT_NAMES = (
    *(f"{prefix}_{w}" for prefix, _ in WHEEL_OUTPUTS for w in WHEELS),
    "braking",
    "input_fault",
    "input_fault_code",
)


def output_values(estimator):
    """The estimator's outputs in OUTPUT_NAMES order as plain Python values (float, bool, int)."""
    mu_hat, valid, road_class, in_domain = estimator.wheel_lists()  # WHEEL_OUTPUTS order
    code = estimator.fault_code
    return [*mu_hat, *valid, *road_class, *in_domain, estimator.extractor.braking, code != 0, code]


class EstimatorFacade(RuledSlave):
    """An estimator behind the shared interface; subclasses give ``make_estimator`` and ``advance``."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, "interface.json")) as stream:
            interface = json.load(stream)
        self.description = interface["description"]
        self._u = [0.0] * len(INPUT_NAMES)  # updated in place: the getters and setters hold it
        self._parameters = {}  # likewise
        self._outputs = [None] * len(OUTPUT_NAMES)  # OUTPUT_NAMES order, refreshed by _publish
        self._published = None  # extractor sample index the outputs belong to; None: stale
        for variable in interface["variables"]:
            self._register(variable)
        missing = set(INPUT_NAMES) - {v["name"] for v in interface["variables"]}
        if missing:
            raise RuntimeError(f"interface.json lacks the inputs {sorted(missing)}")
        self._estimator = self.make_estimator(self._parameters)
        self._publish()

    def make_estimator(self, parameters):
        """The estimator for these parameter values (raises on an impossible calibration)."""
        raise NotImplementedError

    def advance(self, estimator, current_time, step_size, u):
        """Run ``estimator`` over one communication step with the inputs ``u`` (INPUT_NAMES order);
        called only when ``estimator.between_grid_points`` has said the step may hold a grid point."""
        raise NotImplementedError

    def _register(self, variable):
        name, causality = variable["name"], variable["causality"]
        cast = CASTS[variable["type"]]
        if causality == "input":
            index = INPUT_NAMES.index(name)
            self._u[index] = cast(variable["start"])
            self.register(variable, item_getter(self._u, index), item_setter(self._u, index))
        elif causality == "parameter":
            self._parameters[name] = cast(variable["start"])
            self.register(
                variable,
                item_getter(self._parameters, name),
                self.parameter_setter(name, self._parameters, cast),
            )
        elif causality == "output":
            self.register(variable, item_getter(self._outputs, OUTPUT_NAMES.index(name)))
        else:
            raise RuntimeError(f"{name}: causality {causality} is not supported by this FMU")

    def _publish(self):
        """Copy the estimator's outputs into ``_outputs`` (in place: the getters hold the list)."""
        self._outputs[:] = output_values(self._estimator)
        self._published = self._estimator.extractor.sample_index

    def exit_initialization_mode(self):
        self._estimator = self.make_estimator(self._parameters)
        self._publish()
        super().exit_initialization_mode()
        self._log_messages()

    def _log_messages(self):
        for level, text in self._estimator.pop_messages():
            self.log(text, Fmi2Status.warning if level == "warning" else Fmi2Status.ok)

    def do_step(self, current_time, step_size):
        if self.step_refused(current_time, step_size):
            return False
        estimator = self._estimator
        if estimator.between_grid_points(current_time, step_size):
            return True  # nothing to sample: the outputs and messages stay as they are
        self.advance(estimator, current_time, step_size, self._u)
        if estimator.extractor.sample_index != self._published:
            self._publish()
        if estimator.messages:
            self._log_messages()
        return True

    def _get_fmu_state(self):
        return {
            "phase": self.phase,
            "inputs": list(self._u),
            "parameters": dict(self._parameters),
            "estimator": self._estimator.get_state(),
        }

    def _set_fmu_state(self, state):
        if not self.restorable(state):
            return
        self.phase = state["phase"]
        self._u[:] = [float(v) for v in state["inputs"]]
        if state["parameters"] != self._parameters:
            self._parameters.clear()
            self._parameters.update(state["parameters"])
            self._estimator = self.make_estimator(self._parameters)
        self._estimator.set_state(state["estimator"])
        self._publish()
