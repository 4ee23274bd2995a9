"""EmptyPython FMU: does nothing (benchmark baseline for the pythonfmu FMUs).

Registers the variables of ``interface.json`` (the build's copy of interface.toml) in file order,
with the same kind of getters and setters as FrictionEstimator.py, so that a benchmark of the two
measures the estimator's own work and not a difference in FMI plumbing.
"""

import json
import os

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
CASTS = {"Real": float, "Integer": int, "Boolean": bool}


class EmptyPython(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, "interface.json")) as stream:
            interface = json.load(stream)
        self._values = []
        for index, variable in enumerate(interface["variables"]):
            cast = CASTS[variable["type"]]
            start = variable.get("start")
            self._values.append(cast(start) if start is not None else cast(0))
            getter = (lambda i: lambda: self._values[i])(index)
            setter = None
            if variable["causality"] in ("input", "parameter"):
                setter = (lambda i: lambda value: self._values.__setitem__(i, value))(index)
            self.register_variable(
                TYPES[variable["type"]](
                    variable["name"],
                    causality=Fmi2Causality[variable["causality"]],
                    variability=Fmi2Variability[variable["variability"]],
                    getter=getter,
                    setter=setter,
                )
            )

    def do_step(self, current_time, step_size):
        return True
