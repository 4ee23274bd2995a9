"""One FMU of a co-simulation, loaded once and instantiated afresh for every run (roadmu.cosim.master).

A :class:`Slave` is an fmpy FMU2Slave with its value references grouped by FMI type into reusable
ctypes buffers, every FMI status checked (a warning logged, an error raising :class:`FmiError` that
quotes the instance's own log lines) and its per-step calls bound once for the step loop, in Python
or in C (roadmu.cosim.c_stepper). A foreign FMU under roadmu's names and units is a subclass
(roadmu.cosim.signal_adapter.AdaptedSlave).
"""

from __future__ import annotations

import ctypes
import logging
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackFunctions,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
)

from roadmu.cosim.c_stepper import StepCall
from roadmu.fmi.fmi_logging import FmuMessage, status_name
from roadmu.fmi.fmpy_raw import raw_functions, unconverted

log = logging.getLogger(__name__)

# FMI type -> (ctypes value type, getter, setter, numpy dtype of the recorded column)
FMI_TYPES = {
    "Real": (fmi2Real, "fmi2GetReal", "fmi2SetReal", np.float64),
    "Integer": (fmi2Integer, "fmi2GetInteger", "fmi2SetInteger", np.int32),
    "Boolean": (fmi2Boolean, "fmi2GetBoolean", "fmi2SetBoolean", np.bool_),
}

ParameterValue = float | int | bool


class FmiError(RuntimeError):
    """An FMI call returned error, fatal or discard; the message quotes the FMU's log."""


@dataclass(frozen=True)
class Component:
    """One FMU of a co-simulation: its file, instance name (default: model name) and parameters.
    ``signal_map`` (a roadmu.data.signal_map.SignalMap): a foreign FMU's names and units, adapted to
    roadmu's by roadmu.cosim.signal_adapter."""

    path: Path
    name: str | None = None
    parameters: Mapping[str, ParameterValue] = field(default_factory=dict)
    signal_map: object | None = None


def _consecutive(source: np.ndarray) -> bool:
    """True if the bus slots ``source`` are n consecutive slots in increasing order."""
    return len(source) > 0 and bool(np.all(np.diff(source) == 1))


def _bus_window(bus: np.ndarray, start: int, size: int) -> ctypes.Array:
    """The ctypes double array that is ``bus[start : start + size]`` (same memory, no copy)."""
    return (fmi2Real * size).from_buffer(bus, 8 * start)


class _Group:
    """Value references of one FMI type with a reusable ctypes value buffer and its numpy view."""

    def __init__(self, ctype: type, vrs: Sequence[int]):
        self.size = len(vrs)
        self.vr = (fmi2ValueReference * self.size)(*vrs)
        self.buffer = (ctype * self.size)()
        self.view = np.ctypeslib.as_array(self.buffer) if self.size else np.zeros(0)


def declared_unit(variable) -> str | None:
    """The unit a model variable declares, directly or through its declared type."""
    if variable.unit:
        return variable.unit
    return variable.declaredType.unit if variable.declaredType is not None else None


def check_units(slave: Slave, upstream_units: Mapping[str, str | None]) -> None:
    """Refuse to connect an input to an upstream output of the same name but another unit: FMUs
    connected by name must agree on what the number means (a speed in km/h is not one in m/s)."""
    for variable in slave.inputs:
        if variable.name not in upstream_units:
            continue
        source, target = upstream_units[variable.name], declared_unit(variable)
        if (source or "1") != (target or "1"):
            raise ValueError(
                f"{slave.name}.{variable.name} is declared in {target or 'no unit'} but the output it is "
                f"connected to is in {source or 'no unit'}: fix the unit in the FMU's interface, "
                "or convert it with a signal map"
            )


class Slave:
    """One extracted and loaded FMU; instantiated afresh for every run.

    ``messages``: the co-simulation's recent FMU messages (shared by every slave, each quoting its
    own instance's lines when a call fails).
    """

    def __init__(
        self,
        component: Component,
        callbacks: fmi2CallbackFunctions,
        unzipdir: str,
        messages: Iterable[FmuMessage],
    ):
        self.path = Path(component.path)
        md = read_model_description(str(self.path))
        if md.coSimulation is None:
            raise ValueError(f"{self.path.name} is not a Co-Simulation FMU")
        self.name = component.name or md.modelName
        self.parameters = dict(component.parameters)
        self.messages = messages
        self.variables = {v.name: v for v in md.modelVariables}
        self.outputs = [v for v in md.modelVariables if v.causality == "output" and v.type in FMI_TYPES]
        self.inputs = [v for v in md.modelVariables if v.causality == "input" and v.type in FMI_TYPES]
        self._adapt(component)
        self.out_groups = {
            t: _Group(FMI_TYPES[t][0], [v.valueReference for v in self.outputs if v.type == t])
            for t in FMI_TYPES
        }
        self.out_groups = {t: g for t, g in self.out_groups.items() if g.size}
        self.in_groups: dict[str, tuple[_Group, np.ndarray]] = {}
        self.real_inputs: list[str] = []  # connected Real inputs, in input-buffer order
        self.input_hook: Callable[[float, np.ndarray], None] | None = None
        self.unzipdir = unzipdir
        self.callbacks = callbacks
        # Loading the library comes last: an FMU refused above leaves nothing loaded.
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        try:
            self.raw = raw_functions(self.fmu)  # every status, no wrapper frame (roadmu/fmi/fmpy_raw.py)
        except Exception:
            self.fmu.freeLibrary()
            raise

    def _adapt(self, component: Component) -> None:
        """Where a subclass renames ``variables``, ``outputs`` and ``inputs`` (roadmu.cosim.signal_adapter);
        called before the value-reference groups are made and the library is loaded."""

    def output_names(self) -> list[str]:
        return [v.name for t in self.out_groups for v in self.outputs if v.type == t]

    def wire_inputs(self, sources: Mapping[str, int]) -> list[str]:
        """Connect inputs to bus slots ``sources`` (name -> index); return the unconnected inputs."""
        self.in_groups = {}
        for t in FMI_TYPES:
            connected = [v for v in self.inputs if v.type == t and v.name in sources]
            if t == "Real":
                self.real_inputs = [v.name for v in connected]
            if connected:
                group = _Group(FMI_TYPES[t][0], [v.valueReference for v in connected])
                self.in_groups[t] = (group, np.array([sources[v.name] for v in connected], dtype=np.intp))
        return [v.name for v in self.inputs if v.name not in sources]

    def check(self, status: int, function: str, time: float) -> None:
        """Log a warning status; raise FmiError quoting this instance's log on error, fatal or discard."""
        if status == 0:
            return
        label = status_name(status)
        if status == 1:
            log.warning("%s: %s at t = %g s returned warning", self.name, function, time)
            return
        raise FmiError(
            f"{self.name}: {function} at t = {time:g} s returned {label}; FMU log:\n{self._own_log()}"
        )

    def _own_log(self, limit: int = 20) -> str:
        """This instance's last ``limit`` messages, one indented line each."""
        own = [f"  [{status_name(m.status)}] {m.message}" for m in self.messages if m.instance == self.name]
        return "\n".join(own[-limit:]) or "  (the FMU logged nothing)"

    def call(self, function: str, time: float, *arguments: object) -> None:
        """Call the FMI function ``function`` on this instance with ``arguments``; check its status."""
        status = self.raw[function](self.fmu.component, *arguments)
        if status:
            self.check(status, function, time)

    def instantiate(self) -> None:
        try:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=False)
        except Exception as error:
            self.fmu.component = None
            raise FmiError(
                f"{self.name}: fmi2Instantiate failed ({error}); FMU log:\n{self._own_log()}"
            ) from None

    def initialise(
        self, bus: np.ndarray, offset: int, parameters: Mapping[str, ParameterValue], stop: float
    ) -> None:
        """Instantiate, set up 0..``stop`` [s], set ``parameters`` over the Component's own, initialise
        with the inputs on ``bus`` at t = 0 and write the initial outputs to ``bus[offset:]``."""
        self.instantiate()
        self.call("fmi2SetupExperiment", 0.0, 0, 0.0, 0.0, 1, stop)
        self.set_values({**self.parameters, **parameters}, 0.0)
        self.call("fmi2EnterInitializationMode", 0.0)
        self.set_inputs(bus, 0.0)
        self.call("fmi2ExitInitializationMode", 0.0)
        self.get_outputs(bus, offset, 0.0)

    def set_values(self, values: Mapping[str, ParameterValue], time: float) -> None:
        for name, value in values.items():
            variable = self.variables.get(name)
            if variable is None or variable.causality not in ("parameter", "input"):
                raise ValueError(f"{self.name} has no parameter or input {name!r}")
            ctype, _, setter, _ = FMI_TYPES[variable.type]
            vr = (fmi2ValueReference * 1)(variable.valueReference)
            status = self.raw[setter](self.fmu.component, vr, 1, (ctype * 1)(value))
            self.check(status, f"{setter}({name})", time)

    def set_inputs(self, bus: np.ndarray, time: float) -> None:
        """Set the connected inputs from their bus slots, through the input hook (Real inputs)."""
        for t, (group, source) in self.in_groups.items():
            if t == "Real":
                np.take(bus, source, out=group.view)
                if self.input_hook is not None:
                    self.input_hook(time, group.view)
                self._to_fmu_units(group.view)
            else:
                group.view[:] = bus[source]
            self.call(FMI_TYPES[t][2], time, group.vr, group.size, group.buffer)

    def _to_fmu_units(self, values: np.ndarray) -> None:
        """Convert Real input values (in place) from the bus's units to the FMU's: the same here."""

    def get_outputs(self, bus: np.ndarray, offset: int, time: float) -> None:
        """Write the outputs to ``bus[offset:]``, group by group in ``out_groups`` order."""
        for t, group in self.out_groups.items():
            self.call(FMI_TYPES[t][1], time, group.vr, group.size, group.buffer)
            bus[offset : offset + group.size] = group.view
            offset += group.size

    def step_calls(self, bus: np.ndarray, offset: int) -> tuple[list, list]:
        """The per-step fmi2Set* and fmi2Get* calls of this instance, bound to ``bus`` for the step loop.

        Each entry is ``(function, arguments, before, after, label)``: ``before(t)`` (gather the
        inputs from the bus, apply the input hook) and ``after()`` (copy outputs into the bus) are
        None where no copy is needed. Real values need none when they are contiguous in the bus: a
        getter writes straight into the bus, and a setter whose inputs come from consecutive bus
        slots (the vehicle's first outputs are the estimator's inputs, in order) reads them there.
        Integer and Boolean outputs (both C ints) share one buffer, copied into the bus at once.
        Same values either way: only numpy calls per step are saved. The FMI functions are called
        without ctypes' argument conversion (_bound), about half the cost of a call.
        """
        return self._set_calls(bus), self._get_calls(bus, offset)

    def _set_calls(self, bus: np.ndarray) -> list:
        sets = []
        for t, (group, source) in self.in_groups.items():
            setter = FMI_TYPES[t][2]
            if t == "Real" and self.input_hook is None and _consecutive(source):
                values, before = _bus_window(bus, int(source[0]), group.size), None
            else:
                values, before = group.buffer, self._gather(bus, t, group, source)
            sets.append((*self._bound(setter, group, values), before, None, setter))
        return sets

    def _get_calls(self, bus: np.ndarray, offset: int) -> list:
        gets = []
        real = self.out_groups.get("Real")
        if real is not None:
            values = _bus_window(bus, offset, real.size)
            gets.append((*self._bound("fmi2GetReal", real, values), None, None, "fmi2GetReal"))
        integers = [(t, g) for t, g in self.out_groups.items() if t != "Real"]
        if not integers:
            return gets
        shared = np.zeros(sum(g.size for _, g in integers), dtype=np.int32)
        position = 0
        for t, group in integers:
            getter = FMI_TYPES[t][1]
            window = (fmi2Integer * group.size).from_buffer(shared, 4 * position)
            gets.append((*self._bound(getter, group, window), None, None, getter))
            position += group.size
        first = offset + (real.size if real is not None else 0)
        target = bus[first : first + len(shared)]
        gets[-1] = (*gets[-1][:3], lambda: target.__setitem__(slice(None), shared), gets[-1][4])
        return gets

    def _bound(self, function: str, group: _Group, values: ctypes.Array) -> tuple[Callable[..., int], tuple]:
        """fmi2Set*/fmi2Get* ``function`` for ``group`` and its ``values`` array, as an unconverted
        C call (roadmu/fmi/fmpy_raw.py) and its arguments in their C types."""
        arguments = (ctypes.c_void_p(self.fmu.component), group.vr, ctypes.c_size_t(group.size), values)
        return unconverted(self.raw[function]), arguments

    def c_step_calls(self, offset: int) -> tuple[list[StepCall], StepCall, list[StepCall]] | None:
        """This instance's per-step calls for the C step loop (roadmu.cosim.c_stepper): (sets, its
        fmi2DoStep, gets writing the outputs to the bus from ``offset`` on), in the Python loop's
        order; None where the Python loop must make them: an input hook (Python code on the way),
        or a subclass with its own step_calls (roadmu.cosim.signal_adapter's unit conversions)."""
        if self.input_hook is not None or type(self).step_calls is not Slave.step_calls:
            return None
        component, check = self.fmu.component, self.check
        sets = []
        for t, (group, source) in self.in_groups.items():
            setter = FMI_TYPES[t][2]
            sets.append(
                StepCall("set", t, self.raw[setter], setter, component, check, group.vr, group.buffer, source)
            )
        do_step = StepCall("step", None, self.raw["fmi2DoStep"], "fmi2DoStep", component, check)
        gets = []
        for t, group in self.out_groups.items():
            getter, values = FMI_TYPES[t][1], None if t == "Real" else group.buffer
            gets.append(
                StepCall(
                    "get", t, self.raw[getter], getter, component, check, group.vr, values, target=offset
                )
            )
            offset += group.size
        return sets, do_step, gets

    def _gather(
        self, bus: np.ndarray, kind: str, group: _Group, source: np.ndarray
    ) -> Callable[[float], None]:
        view, hook = group.view, self.input_hook
        if kind != "Real":
            return lambda time: view.__setitem__(slice(None), bus[source])
        if hook is None:
            return lambda time: np.take(bus, source, out=view)

        def before(time: float) -> None:
            np.take(bus, source, out=view)
            hook(time, view)

        return before

    def free_instance(self) -> None:
        if self.fmu.component is not None:
            self.raw["fmi2FreeInstance"](self.fmu.component)
            self.fmu.component = None

    def close(self) -> None:
        self.free_instance()
        self.fmu.freeLibrary()
