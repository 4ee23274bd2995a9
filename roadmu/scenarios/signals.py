"""Driver input signals as piecewise-linear breakpoints, and their sampling for a co-simulation."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PiecewiseLinear:
    """A signal through breakpoints (``times`` [s], ``values`` [signal unit]).

    Linear between breakpoints, held constant before the first and after the last one.
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __call__(self, t: float | np.ndarray) -> float | np.ndarray:
        """Value at time(s) ``t`` [s]."""
        result = np.interp(t, self.times, self.values)
        return float(result) if np.ndim(result) == 0 else result

    @classmethod
    def constant(cls, value: float) -> PiecewiseLinear:
        return cls((0.0,), (float(value),))


def time_grid(duration: float, step: float) -> np.ndarray:
    """Communication points 0, step, ..., duration [s] (duration rounded to whole steps)."""
    n_steps = int(round(duration / step))
    return np.arange(n_steps + 1) * step


def sample_signals(signals: Mapping[str, PiecewiseLinear], times: np.ndarray) -> np.ndarray:
    """An fmpy-style structured input array: field ``time`` then one float64 field per signal."""
    dtype = [("time", np.float64)] + [(name, np.float64) for name in signals]
    array = np.zeros(len(times), dtype=dtype)
    array["time"] = times
    for name, signal in signals.items():
        array[name] = signal(times)
    return array
