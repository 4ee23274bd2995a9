"""ForeignCar FMU (tests only): VehicleDynamics.fmu behind other names and units, as a vehicle exported
from another tool would speak: speeds in km/h, wheel speeds in rpm, pressures in MPa.

It registers the variables of ``interface.json`` and runs the VehicleDynamics.fmu it carries in
``resources/adapter/`` through fmpy; ``adapter.json`` maps each of its variables to the inner one
(``outer = inner * scale``). Parameters and initial inputs reach the inner FMU on leaving
initialisation, then every step passes the inputs in and the outputs out.
"""

import json
import os
import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
CASTS = {"Real": float, "Integer": int, "Boolean": bool}


class ForeignCar(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, "interface.json")) as stream:
            self._interface = json.load(stream)["variables"]
        with open(os.path.join(self.resources, "adapter", "adapter.json")) as stream:
            self._adapter = json.load(stream)
        self._values = {}
        for variable in self._interface:
            name, cast = variable["name"], CASTS[variable["type"]]
            self._values[name] = cast(variable["start"]) if variable.get("start") is not None else cast(0)
            setter = None
            if variable["causality"] in ("input", "parameter"):
                setter = (lambda n: lambda value: self._values.__setitem__(n, value))(name)
            self.register_variable(
                TYPES[variable["type"]](
                    name,
                    causality=Fmi2Causality[variable["causality"]],
                    variability=Fmi2Variability[variable["variability"]],
                    getter=(lambda n: lambda: self._values[n])(name),
                    setter=setter,
                )
            )
        self._inner = None
        self._unzipped = None

    def _by_causality(self, causalities):
        return [v for v in self._interface if v["causality"] in causalities]

    def _push(self, causalities):
        for variable in self._by_causality(causalities):
            inner, scale = self._adapter[variable["name"]]
            vr = [self._vr[inner]]
            value = self._values[variable["name"]]
            if variable["type"] == "Real":
                self._inner.setReal(vr, [value / scale])
            elif variable["type"] == "Integer":
                self._inner.setInteger(vr, [int(value)])
            else:
                self._inner.setBoolean(vr, [bool(value)])

    def _pull(self):
        for variable in self._by_causality(("output",)):
            inner, scale = self._adapter[variable["name"]]
            getter = {
                "Real": self._inner.getReal,
                "Integer": self._inner.getInteger,
                "Boolean": self._inner.getBoolean,
            }
            value = getter[variable["type"]]([self._vr[inner]])[0]
            self._values[variable["name"]] = value * scale if variable["type"] == "Real" else value

    def exit_initialization_mode(self):
        path = os.path.join(self.resources, "adapter", "VehicleDynamics.fmu")
        description = read_model_description(path)
        self._vr = {v.name: v.valueReference for v in description.modelVariables}
        self._unzipped = extract(path)
        self._inner = FMU2Slave(
            guid=description.guid,
            unzipDirectory=self._unzipped,
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="inner",
        )
        self._inner.instantiate()
        self._inner.setupExperiment(startTime=0.0)
        self._push(("parameter",))
        self._inner.enterInitializationMode()
        self._push(("input",))
        self._inner.exitInitializationMode()
        self._pull()
        return True

    def do_step(self, current_time, step_size):
        self._push(("input",))
        self._inner.doStep(currentCommunicationPoint=current_time, communicationStepSize=step_size)
        self._pull()
        return True

    def terminate(self):
        if self._inner is not None:
            self._inner.terminate()
            self._inner.freeInstance()
            self._inner = None
            shutil.rmtree(self._unzipped, ignore_errors=True)
