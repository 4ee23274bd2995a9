"""The one place roadmu reaches into fmpy's private API: the ctypes FMI functions of a slave.

fmpy's ``FMU2Slave`` wraps every FMI function in a Python method that raises on fmi2Error and
fmi2Fatal, drops fmi2Warning and fmi2Discard, and costs a Python call frame per call. The
co-simulation's step loop and the step benchmarks need every status and no extra frame, so they
call the ctypes functions fmpy has already bound (argument and result types set), which fmpy 0.3.32
keeps in the private dict ``FMU2Slave._functions`` (FMI function name -> ctypes function, filled when the slave
is constructed). Should fmpy rename it, this module is the only place to change
(docs/toolchain.md, fmpy).
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Mapping

import fmpy
from fmpy.fmi2 import FMU2Slave


def raw_functions(slave: FMU2Slave) -> Mapping[str, Callable[..., int]]:
    """The ctypes FMI functions fmpy bound for ``slave``, by FMI name (e.g. ``"fmi2DoStep"``).

    Each returns the fmi2Status as an int; the caller checks it.
    """
    try:
        return slave._functions
    except AttributeError:
        raise RuntimeError(
            f"fmpy {fmpy.__version__} keeps no FMU2Slave._functions; update roadmu/fmi/fmpy_raw.py"
        ) from None


def unconverted(function: Callable[..., int]) -> Callable[..., int]:
    """The C function behind ``function`` (one of :func:`raw_functions`) called without ctypes'
    per-call argument conversion, for hot loops: about half the cost of a call (0.36 against
    0.78 us for an fmi2GetReal of four values, measured here).

    The caller must pass ctypes objects of exactly the C parameter types (``c_void_p`` for the
    component, ``c_size_t`` for a count, ``c_double`` for a time, ctypes arrays for pointers); only
    Python ints may stand for C ``int`` parameters such as fmi2Boolean. The result is the fmi2Status
    as an int.
    """
    return ctypes.CFUNCTYPE(ctypes.c_int)(ctypes.cast(function, ctypes.c_void_p).value)
