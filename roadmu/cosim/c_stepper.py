"""The co-simulation's step loop in C (c_stepper.c): one call runs thousands of communication
steps of every FMU, where the Python loop of roadmu.cosim pays the interpreter and ctypes for each
of some five FMI calls per FMU and step.

Why C: in the Python loop about three quarters of a closed-loop step's instructions are the loop
itself (CPython, libffi, ctypes, numpy), not the FMUs; in C a step costs about a quarter of the
Python loop's (``python benchmarks/bench_step_instructions.py --closed-loop``;
docs/decisions/2026-12-16-cosim-step-loop-in-c.md). The C loop makes
the same FMI calls in the same order with the same values (doubles copied, Integer/Boolean values
converted as numpy converts them), so a run's outputs are bit-identical to the Python loop's
(tests/test_cosim_c_stepper.py, every output at every step).

The loop stops at the first call that returns anything but fmi2OK and says where; this module then
calls the FMU's ``check`` with the same function name and time as the Python loop does (a warning is
logged and the loop resumes with the next call, anything worse raises FmiError quoting the FMU's
log). Every FMU CoSimulation loads is an FMI 2 shared library whose functions fmpy has bound, C or
pythonfmu alike, so the C loop calls them through their addresses. It runs in chunks of
:data:`CHUNK_STEPS` so that Ctrl-C is seen between chunks.

The library is compiled on first use with the flags of the project's C FMUs (roadmu.fmi.c_fmu) and
cached under the build folder (``build/cosim_stepper/`` in a checkout, the user cache folder of an
installed package; roadmu.paths) in a file named after a hash of the source and flags, so a changed
source is never run stale. Without a C compiler, or if the build fails, :func:`library` is None and
the co-simulation keeps its Python loop (said once in the log).
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from roadmu.fmi.c_fmu import CFLAGS, FMI2_HEADER_NAMES, FMI_HEADERS
from roadmu.paths import BUILD_DIR

log = logging.getLogger(__name__)

SOURCE = Path(__file__).resolve().with_name("c_stepper.c")
CACHE_DIR = BUILD_DIR / "cosim_stepper"
CHUNK_STEPS = 4096  # steps per C call: about 20 ms of a vehicle-plus-estimator run
# StepCall.kind in c_stepper.c, by (direction, FMI type)
KINDS = {
    ("set", "Real"): 0,
    ("set", "Integer"): 1,
    ("set", "Boolean"): 2,
    ("step", None): 3,
    ("get", "Real"): 4,
    ("get", "Integer"): 5,
    ("get", "Boolean"): 6,
}


class _StepCall(ctypes.Structure):
    _fields_ = [
        ("kind", ctypes.c_int),
        ("function", ctypes.c_void_p),
        ("component", ctypes.c_void_p),
        ("vr", ctypes.c_void_p),
        ("size", ctypes.c_size_t),
        ("source", ctypes.c_void_p),
        ("values", ctypes.c_void_p),
        ("target", ctypes.c_ssize_t),
    ]


class _StepPlan(ctypes.Structure):
    _fields_ = [
        ("calls", ctypes.POINTER(_StepCall)),
        ("n_calls", ctypes.c_size_t),
        ("bus", ctypes.c_void_p),
        ("n_bus", ctypes.c_size_t),
        ("times", ctypes.c_void_p),
        ("step", ctypes.c_double),
        ("external", ctypes.c_void_p),
        ("n_external", ctypes.c_size_t),
        ("record", ctypes.c_void_p),
        ("decimation", ctypes.c_ssize_t),
    ]


class _StepPosition(ctypes.Structure):
    _fields_ = [("step", ctypes.c_ssize_t), ("call", ctypes.c_ssize_t)]


@dataclass(frozen=True)
class StepCall:
    """One FMI call of every communication step, as the C loop makes it.

    ``direction``: "set" (inputs from the bus slots ``source``), "step" (fmi2DoStep) or "get"
    (outputs to the bus from slot ``target`` on). ``check(status, function name, time [s])`` reports
    a status other than fmi2OK as the Python loop does; gets report at the end of the step.
    """

    direction: str
    fmi_type: str | None
    function: Callable[..., int]  # the ctypes FMI function (roadmu.fmi.fmpy_raw.raw_functions)
    label: str  # its FMI name, for the message
    component: int
    check: Callable[[int, str, float], None]
    vr: ctypes.Array | None = None
    values: ctypes.Array | None = None  # the FMU-side value buffer (sets, Integer/Boolean gets)
    source: np.ndarray | None = None
    target: int = 0


def cache_key() -> str:
    """16 hex digits from the source, the FMI headers, the flags and the platform."""
    digest = hashlib.sha256(SOURCE.read_bytes())
    for header in FMI2_HEADER_NAMES:
        digest.update((FMI_HEADERS / header).read_bytes())
    digest.update(" ".join((*CFLAGS, sys.platform)).encode())
    return digest.hexdigest()[:16]


def _compile(target: Path) -> None:
    """Compile SOURCE into ``target``, atomically (parallel test workers may race for it)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-") as work:
        built = Path(work) / target.name
        command = ["gcc", *CFLAGS, f"-I{FMI_HEADERS}", str(SOURCE), "-o", str(built)]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"{' '.join(command)}\n{result.stderr.strip()}")
        os.replace(built, target)


@cache
def library() -> Callable[..., int] | None:
    """The compiled ``cosim_steps`` function, built on first use; None without gcc or if the build
    fails (then the co-simulation steps in Python; logged once)."""
    if shutil.which("gcc") is None:
        log.info("no gcc: the co-simulation steps in Python (slower, same results)")
        return None
    target = CACHE_DIR / f"cosim_stepper-{cache_key()}.so"
    try:
        if not target.exists():
            _compile(target)
        function = ctypes.CDLL(str(target)).cosim_steps
    except (OSError, RuntimeError) as error:
        log.warning("the C step loop did not build, the co-simulation steps in Python: %s", error)
        return None
    function.argtypes = [
        ctypes.POINTER(_StepPlan),
        *(ctypes.c_ssize_t,) * 3,
        ctypes.POINTER(_StepPosition),
    ]
    function.restype = ctypes.c_int
    return function


def _address(array: ctypes.Array | np.ndarray | None) -> int | None:
    if array is None:
        return None
    return array.ctypes.data if isinstance(array, np.ndarray) else ctypes.addressof(array)


class CStepper:
    """The communication steps of one run: ``calls`` (sets, steps, gets, upstream first) on ``bus``,
    the external inputs ``external`` (row k at ``times[k]``) and every ``decimation``-th bus into
    ``record`` (row 0 is the caller's), as roadmu.cosim.CoSimulation._step_loop does them."""

    def __init__(
        self,
        steps: Callable[..., int],
        calls: Sequence[StepCall],
        bus: np.ndarray,
        times: np.ndarray,
        step: float,
        external: np.ndarray | None,
        record: np.ndarray,
        decimation: int,
    ):
        self._steps, self.calls = steps, list(calls)
        self._sources = [None if c.source is None else np.ascontiguousarray(c.source, np.intp) for c in calls]
        self._call_table = (_StepCall * len(self.calls))(
            *(self._c_call(call, source) for call, source in zip(self.calls, self._sources, strict=True))
        )
        # Kept alive here: the plan holds raw pointers to them.
        self._arrays = (bus, np.ascontiguousarray(times, np.float64), record)
        self._external = None if external is None else np.ascontiguousarray(external, np.float64)
        for array in (bus, record):
            if array.dtype != np.float64 or not array.flags.c_contiguous:
                raise ValueError("bus and record must be C-contiguous float64 arrays")
        self._plan = _StepPlan(
            self._call_table,
            len(self.calls),
            bus.ctypes.data,
            len(bus),
            self._arrays[1].ctypes.data,
            step,
            _address(self._external),
            0 if self._external is None else self._external.shape[1],
            record.ctypes.data,
            decimation,
        )
        self._clock = self._arrays[1].tolist()

    @staticmethod
    def _c_call(call: StepCall, source: np.ndarray | None) -> _StepCall:
        size = 0 if call.vr is None else len(call.vr)
        return _StepCall(
            KINDS[call.direction, call.fmi_type],
            ctypes.cast(call.function, ctypes.c_void_p).value,
            call.component,
            _address(call.vr),
            size,
            _address(source),
            _address(call.values),
            call.target,
        )

    def run(self) -> None:
        """Steps 0 .. len(times) - 2; a status other than fmi2OK goes to its call's ``check`` (which
        raises on error), and after a warning the loop goes on with the next call."""
        clock, n_steps = self._clock, len(self._clock) - 1
        where = _StepPosition()
        k, first_call = 0, 0
        while k < n_steps:
            end = min(k + CHUNK_STEPS, n_steps)
            status = self._steps(ctypes.byref(self._plan), k, first_call, end, ctypes.byref(where))
            if status == 0:
                k, first_call = end, 0
                continue
            call = self.calls[where.call]
            call.check(
                status, call.label, clock[where.step + 1] if call.direction == "get" else clock[where.step]
            )
            k, first_call = where.step, where.call + 1
