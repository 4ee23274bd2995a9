"""Plain-data snapshots of an object's state, for FMU get/set state.

A snapshot holds only Python scalars and (nested) lists, so it is a deep copy that JSON serialises
exactly (floats round-trip through ``repr``) and restoring it twice gives the same object twice.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def snapshot(obj: object, fields: Iterable[str]) -> dict[str, Any]:
    """Copy ``obj``'s ``fields`` into a dict of plain Python values."""
    data: dict[str, Any] = {}
    for name in fields:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, list):
            value = list(value)  # flat lists of scalars only
        data[name] = value
    return data


def restore(obj: object, fields: Iterable[str], data: dict[str, Any]) -> None:
    """Set ``obj``'s ``fields`` from a :func:`snapshot`, keeping each array's dtype and shape."""
    for name in fields:
        current = getattr(obj, name)
        value = data[name]
        if isinstance(current, np.ndarray):
            array = np.array(value, dtype=current.dtype)
            if array.shape != current.shape:
                raise ValueError(f"state field {name!r} has shape {array.shape}, expected {current.shape}")
            setattr(obj, name, array)
        elif isinstance(current, list):
            setattr(obj, name, [type(current[0])(v) for v in value] if current else list(value))
        else:
            setattr(obj, name, type(current)(value) if current is not None else value)
