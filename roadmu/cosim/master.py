"""Fixed-step co-simulation of FMI 2.0 Co-Simulation FMUs on fmpy's FMU2Slave.

FMUs are connected by name: every input of an FMU whose name equals an output of an FMU earlier in
the list gets that output's value at each communication point (the nearest earlier FMU wins); the
remaining inputs take the run's external input signals of the same name (the driver inputs of a
scenario) or, failing that, stay at their start values and are reported in ``unconnected_inputs``.

The master is a Jacobi scheme: at communication point t every input is set from the outputs at t,
then every FMU steps t -> t + step. A downstream FMU therefore sees exactly what it would see when
replaying the recorded upstream outputs with ``fmpy.simulate_fmu(input=...)``.

``run(input_hooks=...)`` is the one place where a connection may change values on their way: a hook
(e.g. a roadmu.cosim.perturbations.Perturbation) bound to an instance sees that instance's Real inputs at
every communication point, after they are copied from the bus and before they are set.

The result is one structured array: ``time`` [s], the external inputs, then every output of every
FMU, in FMU order; an output whose name is already taken is prefixed ``<instance>.``.

Made for many runs: a ``CoSimulation`` extracts and loads each FMU once, resolves value references
once, and per run only instantiates, initialises and steps, with ctypes buffers reused across steps.
The steps run in C (roadmu.cosim.c_stepper: the same FMI calls in the same order, bit-identical
results), about 3x faster than the Python loop, which stays the fallback (no C compiler, an input
hook, a signal-mapped FMU) and the reference the C loop is tested against.
Every FMI status is checked: a warning is logged, an error raises ``FmiError`` quoting the FMU's log.
pythonfmu FMUs run inside this interpreter and share its sys.modules (see docs/toolchain.md): run a
co-simulation that holds one in a fresh process.
"""

from __future__ import annotations

import ctypes
import logging
import shutil
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackFunctions,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
)

from roadmu.cosim import c_stepper
from roadmu.cosim.c_stepper import CStepper, StepCall
from roadmu.fmi import fmi_logging, pythonfmu_exit
from roadmu.fmi.fmi_logging import FmuMessage, status_name
from roadmu.fmi.fmpy_raw import raw_functions, unconverted
from roadmu.scenarios.catalogue import Scenario
from roadmu.scenarios.signals import PiecewiseLinear, time_grid

log = logging.getLogger(__name__)

# FMI type -> (ctypes value type, getter, setter, numpy dtype of the recorded column)
_TYPES = {
    "Real": (fmi2Real, "fmi2GetReal", "fmi2SetReal", np.float64),
    "Integer": (fmi2Integer, "fmi2GetInteger", "fmi2SetInteger", np.int32),
    "Boolean": (fmi2Boolean, "fmi2GetBoolean", "fmi2SetBoolean", np.bool_),
}

ParameterValue = float | int | bool


class InputHookFactory(Protocol):
    """Binds to one instance's Real input names (buffer order) per run; returns the hook
    ``hook(time [s], values)`` that changes the values in place, or None to leave them alone."""

    def bind(self, names: Sequence[str]) -> Callable[[float, np.ndarray], None] | None: ...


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


def _declared_unit(variable) -> str | None:
    """The unit a model variable declares, directly or through its declared type."""
    if variable.unit:
        return variable.unit
    return variable.declaredType.unit if variable.declaredType is not None else None


def _check_units(slave: _Slave, upstream_units: Mapping[str, str | None]) -> None:
    """Refuse to connect an input to an upstream output of the same name but another unit: FMUs
    connected by name must agree on what the number means (a speed in km/h is not one in m/s)."""
    for variable in slave.inputs:
        if variable.name not in upstream_units:
            continue
        source, target = upstream_units[variable.name], _declared_unit(variable)
        if (source or "1") != (target or "1"):
            raise ValueError(
                f"{slave.name}.{variable.name} is declared in {target or 'no unit'} but the output it is "
                f"connected to is in {source or 'no unit'}: fix the unit in the FMU's interface, "
                "or convert it with a signal map"
            )


class _Slave:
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
        self.outputs = [v for v in md.modelVariables if v.causality == "output" and v.type in _TYPES]
        self.inputs = [v for v in md.modelVariables if v.causality == "input" and v.type in _TYPES]
        self._adapt(component)
        self.out_groups = {
            t: _Group(_TYPES[t][0], [v.valueReference for v in self.outputs if v.type == t]) for t in _TYPES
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
        for t in _TYPES:
            connected = [v for v in self.inputs if v.type == t and v.name in sources]
            if t == "Real":
                self.real_inputs = [v.name for v in connected]
            if connected:
                group = _Group(_TYPES[t][0], [v.valueReference for v in connected])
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
            ctype, _, setter, _ = _TYPES[variable.type]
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
            self.call(_TYPES[t][2], time, group.vr, group.size, group.buffer)

    def _to_fmu_units(self, values: np.ndarray) -> None:
        """Convert Real input values (in place) from the bus's units to the FMU's: the same here."""

    def get_outputs(self, bus: np.ndarray, offset: int, time: float) -> None:
        """Write the outputs to ``bus[offset:]``, group by group in ``out_groups`` order."""
        for t, group in self.out_groups.items():
            self.call(_TYPES[t][1], time, group.vr, group.size, group.buffer)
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
            setter = _TYPES[t][2]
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
            getter = _TYPES[t][1]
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
        if self.input_hook is not None or type(self).step_calls is not _Slave.step_calls:
            return None
        component, check = self.fmu.component, self.check
        sets = []
        for t, (group, source) in self.in_groups.items():
            setter = _TYPES[t][2]
            sets.append(
                StepCall("set", t, self.raw[setter], setter, component, check, group.vr, group.buffer, source)
            )
        do_step = StepCall("step", None, self.raw["fmi2DoStep"], "fmi2DoStep", component, check)
        gets = []
        for t, group in self.out_groups.items():
            getter, values = _TYPES[t][1], None if t == "Real" else group.buffer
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


def _slave_class(component: Component) -> type[_Slave]:
    if component.signal_map is None:
        return _Slave
    from roadmu.cosim.signal_adapter import AdaptedSlave  # noqa: PLC0415 (it builds on this module)

    return AdaptedSlave


class CoSimulation:
    """A chain of FMUs connected by name, run at a fixed communication step.

    ``fmus``: FMU paths or Components, upstream first. ``step``: communication step [s].
    ``decimation``: record every n-th communication point (0, n, 2n, ... steps). ``c_stepper``:
    step in C where possible (roadmu.cosim.c_stepper; same results), False for the Python loop.
    ``stepped_in`` says which loop ran the last run's steps ("C" or "Python").
    Use as a context manager, or call ``close()``.
    """

    def __init__(
        self,
        fmus: Sequence[str | Path | Component],
        step: float = 1e-3,
        decimation: int = 1,
        c_stepper: bool = True,
    ):
        if step <= 0:
            raise ValueError(f"communication step must be positive, got {step}")
        if decimation < 1:
            raise ValueError(f"decimation must be a positive integer, got {decimation}")
        self.step = float(step)
        self.decimation = int(decimation)
        self.c_stepper = bool(c_stepper)
        self.stepped_in: str | None = None
        # The FMUs' recent messages, quoted when a call fails (see roadmu.fmi.fmi_logging).
        self.messages: deque[FmuMessage] = deque(maxlen=1000)
        fmi_logging.add_listener(self.messages)
        self._callbacks = fmi_logging.callbacks()
        self.slaves: list[_Slave] = []
        # One extraction (so one loaded library) per FMU file, however many instances use it: FMI's
        # model of several instances, and pythonfmu's embedded modules then keep one valid home.
        self._extracted: dict[Path, str] = {}
        try:
            for fmu in fmus:
                component = fmu if isinstance(fmu, Component) else Component(Path(fmu))
                path = Path(component.path).resolve()
                if not path.exists():
                    raise FileNotFoundError(f"FMU not found: {component.path}")
                if path not in self._extracted:
                    self._extracted[path] = extract(str(path))
                    pythonfmu_exit.note_loaded(self._extracted[path])
                slave_class = _slave_class(component)
                self.slaves.append(
                    slave_class(component, self._callbacks, self._extracted[path], self.messages)
                )
            names = [s.name for s in self.slaves]
            if len(set(names)) != len(names):
                raise ValueError(f"instance names must be unique, got {names}")
        except Exception:
            self.close()  # frees the loaded libraries, the extracted folders and the log listener
            raise
        self.unconnected_inputs: dict[str, list[str]] = {}

    def __enter__(self) -> CoSimulation:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        """Free every instance and library and remove the extracted FMUs."""
        for slave in self.slaves:
            slave.close()
        self.slaves = []
        for unzipdir in self._extracted.values():
            shutil.rmtree(unzipdir, ignore_errors=True)
        self._extracted = {}
        fmi_logging.remove_listener(self.messages)

    def _layout(self, external: Sequence[str]) -> tuple[list[str], list[int], list[str]]:
        """Wire every FMU; return (column names, bus offset of each FMU's outputs, column FMI types)."""
        columns = list(external)
        types = ["Real"] * len(external)
        sources = {name: i for i, name in enumerate(external)}
        offsets = []
        self.unconnected_inputs = {}
        upstream: dict[str, int] = {}
        upstream_units: dict[str, str | None] = {}
        for slave in self.slaves:
            _check_units(slave, upstream_units)
            # An upstream output overrides an external signal of the same name.
            missing = slave.wire_inputs({**sources, **upstream})
            if missing:
                self.unconnected_inputs[slave.name] = missing
            offsets.append(len(columns))
            for name, t in ((v.name, v.type) for t in slave.out_groups for v in slave.outputs if v.type == t):
                upstream[name] = len(columns)
                upstream_units[name] = _declared_unit(slave.variables[name])
                columns.append(f"{slave.name}.{name}" if name in columns or name == "time" else name)
                types.append(t)
        return columns, offsets, types

    def run(
        self,
        duration: float,
        inputs: Mapping[str, PiecewiseLinear] | None = None,
        parameters: Mapping[str, Mapping[str, ParameterValue]] | None = None,
        input_hooks: Mapping[str, InputHookFactory] | None = None,
    ) -> np.ndarray:
        """Simulate 0..duration [s]; return the recorded structured array (see the module doc).

        ``inputs``: external input signals by input name. ``parameters``: per instance name,
        parameter values applied on top of each Component's own. ``input_hooks``: per instance
        name, what changes its Real inputs on their way from the bus (see the module doc).
        """
        inputs, parameters, input_hooks = dict(inputs or {}), dict(parameters or {}), dict(input_hooks or {})
        unknown = (set(parameters) | set(input_hooks)) - {s.name for s in self.slaves}
        if unknown:
            raise ValueError(f"parameters or input hooks for unknown FMU instance(s) {sorted(unknown)}")
        times = time_grid(duration, self.step)
        external = list(inputs)
        columns, offsets, types = self._layout(external)
        self._bind_hooks(input_hooks)
        ext_values = np.column_stack([inputs[n](times) for n in external]) if external else None
        bus = np.zeros(len(columns))
        record = np.empty((len(range(0, len(times), self.decimation)), len(columns)))
        self.messages.clear()
        try:
            self._initialise(bus, offsets, ext_values, parameters, float(times[-1]))
            record[0] = bus
            self._step_loop(bus, offsets, times, ext_values, record)
            for slave in self.slaves:
                slave.call("fmi2Terminate", times[-1])
        finally:
            for slave in self.slaves:
                slave.free_instance()
        return self._collect(record, columns, types, times)

    def _bind_hooks(self, input_hooks: Mapping[str, InputHookFactory]) -> None:
        """Bind each instance's input hook to its connected Real inputs; log the unconnected inputs."""
        for slave in self.slaves:
            factory = input_hooks.get(slave.name)
            slave.input_hook = factory.bind(slave.real_inputs) if factory is not None else None
        for name, missing in self.unconnected_inputs.items():
            log.info("%s: unconnected inputs stay at their start values: %s", name, ", ".join(missing))

    def _initialise(
        self,
        bus: np.ndarray,
        offsets: list[int],
        ext: np.ndarray | None,
        parameters: Mapping[str, Mapping[str, ParameterValue]],
        stop: float,
    ) -> None:
        """Initialise the FMUs upstream first at t = 0, each from the outputs of those before it."""
        if ext is not None:
            bus[: ext.shape[1]] = ext[0]
        for slave, offset in zip(self.slaves, offsets, strict=True):
            slave.initialise(bus, offset, parameters.get(slave.name, {}), stop)

    def _collect(
        self, record: np.ndarray, columns: list[str], types: list[str], times: np.ndarray
    ) -> np.ndarray:
        """The recorded rows as the structured result array (``time``, then ``columns``)."""
        result = np.empty(
            len(record),
            dtype=[("time", np.float64)] + [(c, _TYPES[t][3]) for c, t in zip(columns, types, strict=True)],
        )
        result["time"] = times[:: self.decimation]
        for index, column in enumerate(columns):
            result[column] = record[:, index]
        return result

    def _bound_calls(self, bus: np.ndarray, offsets: list[int]) -> tuple[list, list, list]:
        """Every instance's per-step calls bound once per run: (sets, steppers, gets), upstream first."""
        sets, gets = [], []
        for slave, offset in zip(self.slaves, offsets, strict=True):
            slave_sets, slave_gets = slave.step_calls(bus, offset)
            sets += [(slave, *call) for call in slave_sets]
            gets += [(slave, *call) for call in slave_gets]
        steppers = [
            (s, unconverted(s.raw["fmi2DoStep"]), ctypes.c_void_p(s.fmu.component)) for s in self.slaves
        ]
        return sets, steppers, gets

    def _c_step_loop(
        self,
        bus: np.ndarray,
        offsets: list[int],
        times: np.ndarray,
        ext: np.ndarray | None,
        record: np.ndarray,
    ) -> CStepper | None:
        """The C loop for this run's steps (roadmu.cosim.c_stepper); None if it is off, did not build,
        or an instance needs the Python loop (_Slave.c_step_calls)."""
        steps = c_stepper.library() if self.c_stepper else None
        if steps is None:
            return None
        calls = [slave.c_step_calls(offset) for slave, offset in zip(self.slaves, offsets, strict=True)]
        if any(c is None for c in calls):
            return None
        sets = [call for slave_sets, _, _ in calls for call in slave_sets]
        gets = [call for _, _, slave_gets in calls for call in slave_gets]
        ordered = [*sets, *(do_step for _, do_step, _ in calls), *gets]
        return CStepper(steps, ordered, bus, times, self.step, ext, record, self.decimation)

    def _step_loop(
        self,
        bus: np.ndarray,
        offsets: list[int],
        times: np.ndarray,
        ext: np.ndarray | None,
        record: np.ndarray,
    ) -> None:
        """Steps 0 .. len(times) - 2 of the Jacobi scheme, recording every ``decimation``-th bus: in
        C where it can (_c_step_loop), else here in Python.

        The hot loop of every simulation. In Python most of what a step of vehicle plus native
        estimator costs is this loop, not the FMUs: callgrind
        (``python benchmarks/bench_step_instructions.py --closed-loop``, asphalt_80) counts
        44.2 k instructions a step the vehicle alone and 71.1 k with the native estimator, of which
        the two FMUs' own code is about 19 k; in the C loop 14.9 k and 18.3 k. Here the calls are bound once,
        with their arguments in their C types, by _Slave.step_calls, and called without ctypes'
        argument conversion (fmpy_raw.unconverted); the C loop makes the same calls.
        """
        stepper = self._c_step_loop(bus, offsets, times, ext, record)
        self.stepped_in = "Python" if stepper is None else "C"
        if stepper is not None:
            stepper.run()
            return
        h, decimation = self.step, self.decimation
        sets, steppers, gets = self._bound_calls(bus, offsets)
        step_size = ctypes.c_double(h)
        n_ext = 0 if ext is None else ext.shape[1]
        clock = times.tolist()
        row = 1
        for k in range(len(clock) - 1):
            t = clock[k]
            for slave, function, arguments, before, _, label in sets:
                if before is not None:
                    before(t)
                status = function(*arguments)
                if status:
                    slave.check(status, label, t)
            now = ctypes.c_double(t)
            for slave, do_step, component in steppers:
                status = do_step(component, now, step_size, 1)
                if status:
                    slave.check(status, "fmi2DoStep", t)
            for slave, function, arguments, _, after, label in gets:
                status = function(*arguments)
                if status:
                    slave.check(status, label, clock[k + 1])
                if after is not None:
                    after()
            if n_ext:
                bus[:n_ext] = ext[k + 1]
            if (k + 1) % decimation == 0:
                record[row] = bus
                row += 1


def write_csv(result: np.ndarray, path: str | Path) -> Path:
    """Write a recorded result as CSV with a header row (booleans as 0/1)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = result.dtype.names
    columns = [result[n].astype(np.float64) if result.dtype[n] == np.bool_ else result[n] for n in names]
    formats = ["%.6f" if n == "time" else ("%d" if result.dtype[n].kind in "biu" else "%.9g") for n in names]
    table = np.empty(len(result), dtype=[(n, np.float64) for n in names])
    for n, c in zip(names, columns, strict=True):
        table[n] = c
    np.savetxt(
        path,
        np.column_stack([table[n] for n in names]),
        delimiter=",",
        header=",".join(names),
        comments="",
        fmt=formats,
    )
    return path


def read_csv(path: str | Path) -> np.ndarray:
    """Read a CSV written by ``write_csv`` back into a structured float64 array."""
    return np.genfromtxt(path, delimiter=",", names=True, deletechars="", dtype=np.float64)


def simulate_scenario(
    scenario: Scenario,
    vehicle_fmu: str | Path,
    downstream: Sequence[str | Path | Component] = (),
    step: float = 1e-3,
    decimation: int = 1,
) -> np.ndarray:
    """Run one scenario: the vehicle FMU with its parameters and driver inputs, plus downstream FMUs
    (e.g. the friction estimator) connected by name. Returns the recorded structured array.

    For many runs, keep one ``CoSimulation`` open and call ``run`` per scenario instead.
    """
    vehicle = Component(Path(vehicle_fmu), name="VehicleDynamics")
    with CoSimulation([vehicle, *downstream], step=step, decimation=decimation) as cosim:
        return cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
