"""EmptyPython FMU: does nothing (benchmark baseline for the pythonfmu FMUs).

Registers the variables of ``interface.json`` (the build's copy of interface.toml) in file order,
with the same kind of getters and setters and the same call rules (roadmu_fmi2_rules.RuledSlave) as
FrictionEstimator.py, so that a benchmark of the two measures the estimator's own work and not a
difference in FMI plumbing.
"""

import json
import os

from roadmu_fmi2_rules import CASTS, RuledSlave, item_getter, item_setter


class EmptyPython(RuledSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, "interface.json")) as stream:
            interface = json.load(stream)
        # Inputs and outputs in lists (registration order), parameters in a dict by name, each
        # updated in place (the getters and setters hold them): the containers of the estimator
        # facade (roadmu_fmi2_rules.estimator_facade), whose list items cost pythonfmu's getters less
        # than a dict's (some 0.2 us a step in roadmu bench's loop), so that the ratio is the
        # estimator's work and not a difference in containers.
        self._inputs, self._outputs, self._parameters = [], [], {}
        for variable in interface["variables"]:
            self._register(variable)

    def _register(self, variable):
        causality, cast = variable["causality"], CASTS[variable["type"]]
        start = variable.get("start")
        value = cast(start) if start is not None else cast(0)
        if causality == "input":
            self._inputs.append(value)
            index = len(self._inputs) - 1
            self.register(variable, item_getter(self._inputs, index), item_setter(self._inputs, index))
        elif causality == "parameter":
            name = variable["name"]
            self._parameters[name] = value
            setter = self.parameter_setter(name, self._parameters, cast)
            self.register(variable, item_getter(self._parameters, name), setter)
        else:  # outputs: read only
            self._outputs.append(value)
            self.register(variable, item_getter(self._outputs, len(self._outputs) - 1))

    def do_step(self, current_time, step_size):
        return not self.step_refused(current_time, step_size)
