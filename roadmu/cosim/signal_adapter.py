"""A foreign FMU in a roadmu co-simulation: its variables under roadmu's names and units, through a
signal map (roadmu.data.signal_map).

``Component(path, signal_map=...)`` makes roadmu.cosim load the FMU as an :class:`AdaptedSlave`: every
variable the map names is renamed to its roadmu signal and converted linearly (pint's scale and
offset) on the way: outputs after they are read, inputs and parameters before they are set. Thus the
catalogue's parameters (``v0`` [m/s], ``mu_left`` ...) and driver inputs (``p_demand`` [bar]) reach a
vehicle that calls them ``InitSpeed`` [km/h] and ``BrakeDemand`` [MPa], and the estimator is connected
by name to its ``VehSpd`` [km/h] as to ``vx`` [m/s]. Variables the map leaves out keep their own names
and values. The FMU's declared units must agree with the map (SignalMap.check_fmu_units), and the
co-simulation's own unit check then sees roadmu's units on the renamed variables.

Kept apart from roadmu.cosim (which knows only that such a slave class exists) so the co-simulation's
hot loop of our own FMUs is untouched: only an adapted slave pays for the conversions.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from roadmu.cosim.slave import Slave
from roadmu.data.signal_map import SignalMap


class AdaptedSlave(Slave):
    """A ``Slave`` whose mapped variables carry roadmu names and units (see the module doc)."""

    def _adapt(self, component) -> None:
        """Rename the mapped variables and note their conversions; refuse a map that disagrees with
        the FMU (before cosim loads its library, so a refused FMU leaves nothing loaded)."""
        signal_map: SignalMap = component.signal_map
        from fmpy import read_model_description

        signal_map.check_fmu_units(read_model_description(str(component.path)), Path(component.path).name)
        by_source = {e.name: e for e in signal_map.signals.values() if e.name is not None}
        renamed = {}
        self.conversion: dict[str, tuple[float, float]] = {}  # roadmu name -> (scale, offset)
        for variable in self.variables.values():
            entry = by_source.get(variable.name)
            if entry is None:
                renamed.setdefault(variable.name, variable)
                continue
            if variable.type != "Real":
                raise ValueError(
                    f"{signal_map.where()}: signal {entry.signal}: {variable.name} is {variable.type}, not Real"
                )
            twin = copy.copy(variable)
            twin.name, twin.unit, twin.declaredType = entry.signal, entry.roadmu_unit, None
            renamed[entry.signal] = twin
            self.conversion[entry.signal] = (entry.scale, entry.offset)
        self.variables = renamed
        self.outputs = [self.variables[_roadmu_name(v, by_source)] for v in self.outputs]
        self.inputs = [self.variables[_roadmu_name(v, by_source)] for v in self.inputs]
        real_outputs = [v.name for v in self.outputs if v.type == "Real"]
        self._out_scale, self._out_offset = self._affine(real_outputs)
        self._in_scale = self._in_offset = None

    def _affine(self, names: Iterable[str]) -> tuple[np.ndarray, np.ndarray]:
        pairs = [self.conversion.get(n, (1.0, 0.0)) for n in names]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])

    def wire_inputs(self, sources: Mapping[str, int]) -> list[str]:
        missing = super().wire_inputs(sources)
        self._in_scale, self._in_offset = self._affine(self.real_inputs)
        return missing

    def set_values(self, values, time: float) -> None:
        converted = {}
        for name, value in values.items():
            scale, offset = self.conversion.get(name, (1.0, 0.0))
            converted[name] = (value - offset) / scale if name in self.conversion else value
        super().set_values(converted, time)

    def _to_fmu_units(self, values: np.ndarray) -> None:
        values[:] = (values - self._in_offset) / self._in_scale

    def step_calls(self, bus: np.ndarray, offset: int) -> tuple[list, list]:
        """The per-step calls for CoSimulation's loop, through this slave's converting ``set_inputs``
        and ``get_outputs``: the bound fast path of ``Slave.step_calls`` reads and writes the bus
        directly and would skip the unit conversion."""
        clock = [0.0]

        def converted_inputs(time: float) -> None:
            clock[0] = time
            self.set_inputs(bus, time)

        def converted_outputs() -> None:
            self.get_outputs(bus, offset, clock[0])

        return (
            [(_no_call, (), converted_inputs, None, "fmi2SetReal")],
            [(_no_call, (), None, converted_outputs, "fmi2GetReal")],
        )

    def get_outputs(self, bus: np.ndarray, offset: int, time: float) -> None:
        super().get_outputs(bus, offset, time)
        if "Real" in self.out_groups:  # the Real group comes first on the bus (slave.FMI_TYPES order)
            real = bus[offset : offset + self.out_groups["Real"].size]
            real *= self._out_scale
            real += self._out_offset


def _no_call() -> int:
    """A step call whose work is done in its before/after hook: status fmi2OK."""
    return 0


def _roadmu_name(variable, by_source: Mapping[str, object]) -> str:
    entry = by_source.get(variable.name)
    return entry.signal if entry is not None else variable.name


def constant_signals(signal_map: SignalMap | None) -> dict:
    """The map's constants (``value = ...``) as external input signals in roadmu units: what the
    vehicle FMU does not output (e.g. ``mass``) reaches the estimator by name all the same."""
    from roadmu.scenarios.signals import PiecewiseLinear

    if signal_map is None:
        return {}
    return {
        e.signal: PiecewiseLinear.constant(float(e.to_roadmu(e.value)))
        for e in signal_map.signals.values()
        if e.value is not None
    }
