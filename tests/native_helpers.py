"""Shared pieces of the FrictionEstimatorNative tests: vehicle traces and output comparisons."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roadmu.cosim import simulate_scenario
from roadmu.estimator.inputs import WHEELS
from roadmu.scenarios import get_scenario

INPUT_NAMES = ("vx", *(f"omega_{w}" for w in WHEELS), *(f"p_{w}" for w in WHEELS), "mass")
TOLERANCE = 1e-6  # native and Python outputs agree within this at every step


def vehicle_trace(vehicle_fmu: Path, scenario: str, decimation: int = 1) -> np.ndarray:
    """The vehicle FMU's estimator inputs over a catalogue scenario (1 ms steps, every n-th kept):
    a structured array with ``time`` [s] and the INPUT_NAMES columns, as roadmu.evaluation.replay reads them."""
    result = simulate_scenario(get_scenario(scenario), vehicle_fmu, decimation=decimation)
    trace = np.zeros(len(result), dtype=[("time", float)] + [(n, float) for n in INPUT_NAMES])
    for name in ("time", *INPUT_NAMES):
        trace[name] = result[name]
    return trace


def max_differences(a: np.ndarray, b: np.ndarray, names: list[str], prefix_b: str = "") -> dict[str, float]:
    """Largest |a[name] - b[prefix_b + name]| per output name over all rows."""
    return {
        name: float(np.abs(np.asarray(a[name], float) - np.asarray(b[prefix_b + name], float)).max())
        for name in names
    }


def write_trace_csv(trace: np.ndarray, path: Path) -> Path:
    """The trace as CSV (time, then the inputs), full precision."""
    columns = ["time", *INPUT_NAMES]
    np.savetxt(
        path,
        np.column_stack([trace[c] for c in columns]),
        delimiter=",",
        header=",".join(columns),
        comments="",
        fmt="%.17g",
    )
    return path
