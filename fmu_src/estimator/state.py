"""Plain-data snapshots of an object's state, for FMU get/set state.

A snapshot holds only Python scalars and (nested) lists, so it is a deep copy that JSON serialises
exactly (floats round-trip through ``repr``) and restoring it twice gives the same object twice.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


class ListArray:
    """An attribute kept as a plain (nested) list in ``_<name>``, read and set as a numpy array of
    ``dtype`` (a new array per read).

    The per-sample code updates the list, cheaper than numpy's calls on 4-element arrays; the code
    that reads the attribute, and :func:`snapshot` / :func:`restore`, see the array.
    """

    def __init__(self, dtype: type) -> None:
        self.dtype = dtype

    def __set_name__(self, owner: type, name: str) -> None:
        self.slot = "_" + name

    def __get__(self, obj: object, objtype: type | None = None) -> Any:
        if obj is None:
            return self
        return np.array(getattr(obj, self.slot), dtype=self.dtype)

    def __set__(self, obj: object, value: Any) -> None:
        setattr(obj, self.slot, np.asarray(value, dtype=self.dtype).tolist())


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
