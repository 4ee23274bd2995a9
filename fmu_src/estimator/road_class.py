"""Road classes of a friction estimate, after the paper's three reference roads (section II).

The paper's classes are icy (mu < 0.2), snowy (0.2 < mu < 0.5) and asphalt (mu > 0.8); the gap
between 0.5 and 0.8 (wet asphalt, gravel) is its own class here so that no estimate is forced into
a class it does not fit. Integer coding of the FMU's ``road_class_*`` outputs:

====  =========  ==================
code  class      estimate
====  =========  ==================
0     unknown    no estimate yet
1     ice        mu < 0.2
2     snow       0.2 <= mu < 0.5
3     wet        0.5 <= mu < 0.8
4     asphalt    mu >= 0.8
====  =========  ==================
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np

UNKNOWN, ICE, SNOW, WET, ASPHALT = 0, 1, 2, 3, 4
CLASS_NAMES = {UNKNOWN: "unknown", ICE: "ice", SNOW: "snow", WET: "wet", ASPHALT: "asphalt"}
# Lower mu bound of classes 2, 3 and 4.
BOUNDARIES = np.array([0.2, 0.5, 0.8])
# The paper's reference mu of its three roads: input set 7's training targets (training/train.py) and
# the friction floor's values (friction_floor.py).
REFERENCE_MU = {ICE: 0.1, SNOW: 0.35, ASPHALT: 0.9}
_BOUNDARY_LIST = BOUNDARIES.tolist()
ICE_MAX, SNOW_MAX = _BOUNDARY_LIST[0], _BOUNDARY_LIST[1]  # 1, upper edges of the ice and snow classes


def road_class(mu: np.ndarray) -> np.ndarray:
    """Class code (1-4) of each estimate in ``mu`` [1]."""
    return np.searchsorted(BOUNDARIES, np.asarray(mu, dtype=float), side="right") + ICE


def road_class_of(mu: float) -> int:
    """Class code (1-4) of one estimate ``mu`` [1], as :func:`road_class` gives it (NaN: asphalt)."""
    return bisect_right(_BOUNDARY_LIST, mu) + ICE


def road_classes(mu: list[float], estimated: list[bool]) -> list[int]:
    """Per wheel the class code of its estimate ``mu`` [1] (:func:`road_class_of`) if it is
    ``estimated``, else UNKNOWN: one call for the four wheels."""
    return [bisect_right(_BOUNDARY_LIST, m) + ICE if e else UNKNOWN for m, e in zip(mu, estimated)]
