"""SI definitions of every unit the project's FMUs declare (FMI 2 UnitDefinitions).

Each entry maps a unit name to its SI base-unit exponents and a factor to SI, as the
FMI 2.0 ``<BaseUnit>`` element expresses them.
"""

from __future__ import annotations

UNITS: dict[str, dict[str, float]] = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "1/m": {"m": -1},
    "N/rad": {"kg": 1, "m": 1, "s": -2, "rad": -1},
    "N.s2/m2": {"kg": 1, "m": -1},
    "bar": {"kg": 1, "m": -1, "s": -2, "factor": 1e5},
    "bar/s": {"kg": 1, "m": -1, "s": -3, "factor": 1e5},
    "N.m/bar": {"m": 3, "factor": 1e-5},
    "km/h": {"m": 1, "s": -1, "factor": 1 / 3.6},
    # Units of foreign FMUs (a vehicle's own interface, adapted by a signal map: roadmu.cosim.signal_adapter).
    "rpm": {"rad": 1, "s": -1, "factor": 2 * 3.141592653589793 / 60},
    "MPa": {"kg": 1, "m": -1, "s": -2, "factor": 1e6},
}
