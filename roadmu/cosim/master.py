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
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Protocol

import numpy as np
from fmpy import extract

from roadmu.cosim import c_stepper
from roadmu.cosim.c_stepper import CStepper
from roadmu.cosim.slave import (
    FMI_TYPES,
    Component,
    ParameterValue,
    Slave,
    check_units,
    declared_unit,
)
from roadmu.fmi import fmi_logging, pythonfmu_exit
from roadmu.fmi.fmi_logging import FmuMessage
from roadmu.fmi.fmpy_raw import unconverted
from roadmu.scenarios.catalogue import Scenario
from roadmu.scenarios.signals import PiecewiseLinear, time_grid

log = logging.getLogger(__name__)


class InputHookFactory(Protocol):
    """Binds to one instance's Real input names (buffer order) per run; returns the hook
    ``hook(time [s], values)`` that changes the values in place, or None to leave them alone."""

    def bind(self, names: Sequence[str]) -> Callable[[float, np.ndarray], None] | None: ...


def _slave_class(component: Component) -> type[Slave]:
    if component.signal_map is None:
        return Slave
    from roadmu.cosim.signal_adapter import AdaptedSlave  # only a foreign FMU pays for pint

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
        self.slaves: list[Slave] = []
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
            check_units(slave, upstream_units)
            # An upstream output overrides an external signal of the same name.
            missing = slave.wire_inputs({**sources, **upstream})
            if missing:
                self.unconnected_inputs[slave.name] = missing
            offsets.append(len(columns))
            for name, t in ((v.name, v.type) for t in slave.out_groups for v in slave.outputs if v.type == t):
                upstream[name] = len(columns)
                upstream_units[name] = declared_unit(slave.variables[name])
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
            dtype=[("time", np.float64)]
            + [(c, FMI_TYPES[t][3]) for c, t in zip(columns, types, strict=True)],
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
        or an instance needs the Python loop (Slave.c_step_calls)."""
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

        The hot loop of every simulation: in Python most of a step's cost is this loop, not the FMUs
        (docs/decisions/2026-12-16-cosim-step-loop-in-c.md). Here the calls are bound once, with
        their arguments in their C types, by Slave.step_calls, and called without ctypes' argument
        conversion (fmpy_raw.unconverted); the C loop makes the same calls.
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
