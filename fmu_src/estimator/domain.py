"""The training domain of a weight file, and the checks against it (domain awareness).

A network only knows the region of feature space its training rows covered. ``roadmu train`` writes
that region into every weight file next to the weights (format of :mod:`.network`, optional arrays):

- ``domain_min`` / ``domain_max`` [n]: smallest and largest value of each of the n input features
  over the training rows (feature units of :mod:`.features`);
- ``calibration_min`` / ``calibration_max`` [7]: the range of each calibration parameter
  (:data:`.calibration.CALIBRATION_NAMES` order) over the training fleet's vehicles.

At initialisation a calibration outside its range gets a warning (the car is not one the network
saw; it is possible, so the estimator still runs). At run time a wheel is *in domain* while the
present mass and, once the wheel has an estimate, all of its current features lie inside the
feature ranges (bounds included); outside, the estimator clears ``in_domain_<wheel>`` and flags the
estimate not valid. A weight file without these arrays (trained before domain awareness) has an
unbounded domain: every wheel is always in domain and no calibration warns.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from operator import le
from pathlib import Path

import numpy as np

from .calibration import CALIBRATION_NAMES, CALIBRATION_UNITS
from .features import FEATURE_NAMES

MASS_INDEX = FEATURE_NAMES.index("mass")
# Per-wheel zips run over four-wheel lists without strict= (pyproject.toml's per-file-ignores says why).
DOMAIN_ARRAYS = ("domain_min", "domain_max", "calibration_min", "calibration_max")


@dataclass(frozen=True)
class Domain:
    """Feature ranges [n] and calibration ranges [7] of a weight file (infinite when unknown)."""

    feature_min: tuple[float, ...]
    feature_max: tuple[float, ...]
    calibration_min: tuple[float, ...]
    calibration_max: tuple[float, ...]

    @classmethod
    def of(cls, arrays: dict[str, np.ndarray], n_features: int) -> Domain:
        """The domain stored in weight-file ``arrays`` of an ``n_features``-input network."""

        def bounds(name: str, size: int, fill: float) -> tuple[float, ...]:
            if name not in arrays:
                return (fill,) * size
            values = np.asarray(arrays[name], dtype=float).reshape(-1)
            if values.size != size:
                raise ValueError(f"{name} has {values.size} entries, expected {size}")
            return tuple(float(v) for v in values)

        n_cal = len(CALIBRATION_NAMES)
        return cls(
            bounds("domain_min", n_features, -np.inf),
            bounds("domain_max", n_features, np.inf),
            bounds("calibration_min", n_cal, -np.inf),
            bounds("calibration_max", n_cal, np.inf),
        )

    @classmethod
    def load(cls, path: str | Path, n_features: int) -> Domain:
        with np.load(path, allow_pickle=False) as data:
            return cls.of({name: data[name] for name in DOMAIN_ARRAYS if name in data.files}, n_features)

    def calibration_warnings(self, values: dict[str, float], source: str) -> list[str]:
        """One warning per calibration value outside its training range (``source``: the weight file)."""
        warnings = []
        for i, name in enumerate(CALIBRATION_NAMES):
            low, high, value = self.calibration_min[i], self.calibration_max[i], float(values[name])
            if not low <= value <= high:
                unit = CALIBRATION_UNITS[i]
                warnings.append(
                    f"calibration {name} = {value:.6g} {unit} is outside the training domain "
                    f"[{low:.6g}, {high:.6g}] {unit} of {source}; the estimates extrapolate"
                )
        return warnings

    def in_domain(self, features: np.ndarray, mass: float, estimated: np.ndarray) -> np.ndarray:
        """[4] bool: the present ``mass`` [kg] and, for wheels already ``estimated``, their current
        ``features`` [4, >= n] (feature units) lie inside the ranges."""
        return np.array(self.in_domain_flags(np.asarray(features).tolist(), mass, list(estimated)))

    def in_domain_flags(self, rows: list[list[float]], mass: float, estimated: list[bool]) -> list[bool]:
        """:meth:`in_domain` on plain lists: the feature ``rows`` [4][>= n] and ``estimated`` [4];
        plain Python on the values, faster than numpy scalars at this size."""
        low, high = self.feature_min, self.feature_max
        mass_ok = low[MASS_INDEX] <= mass <= high[MASS_INDEX]
        if mass_ok and self._all_inside(rows, estimated):  # the common case: two passes, not eight
            return [True] * 4
        result = [mass_ok] * 4
        if mass_ok:
            for wheel, (row, done) in enumerate(zip(rows, estimated)):
                if done:  # map stops after the n features the ranges cover
                    result[wheel] = all(map(le, low, row)) and all(map(le, row, high))
        return result

    def _all_inside(self, rows: list[list[float]], estimated: list[bool]) -> bool:
        """True if every wheel is ``estimated`` and the first n features of all four ``rows`` lie inside
        the ranges, judged over the rows joined (False says nothing about a single wheel)."""
        if False in estimated:
            return False
        r0, r1, r2, r3 = rows
        n = len(self.feature_min)
        if len(r0) != n:  # rows with more columns than the ranges cover
            r0, r1, r2, r3 = r0[:n], r1[:n], r2[:n], r3[:n]
        joined = r0 + r1 + r2 + r3
        low, high = self._four_wheel_ranges
        return all(map(le, low, joined)) and all(map(le, joined, high))

    @cached_property
    def _four_wheel_ranges(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``feature_min`` and ``feature_max`` four times over, for rows of four wheels joined."""
        return self.feature_min * 4, self.feature_max * 4
