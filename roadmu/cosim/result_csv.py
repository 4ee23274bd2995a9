"""A co-simulation's recorded result (a structured array, roadmu.cosim.master) as a CSV file and back."""

from __future__ import annotations

from pathlib import Path

import numpy as np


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
