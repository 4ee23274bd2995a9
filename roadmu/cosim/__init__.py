"""The co-simulation: FMUs connected by name and stepped at a fixed communication step.

Modules, one concern each:

- :mod:`.master`         the co-simulation master (``CoSimulation``, ``simulate_scenario``)
- :mod:`.c_stepper`      its step loop in C (c_stepper.c), bit-identical to the Python loop
- :mod:`.signal_adapter` a foreign FMU under roadmu's names and units, through a signal map
- :mod:`.perturbations`  sensor and calibration errors applied between the vehicle and an estimator
- :mod:`.variants`       the estimator variants (input sets, model-based reference) of one run
- :mod:`.batch`          catalogue runs of every variant in fresh worker processes
- :mod:`.executors`      where independent tasks run: local processes or Ray
- :mod:`.ssp`            a scenario as an SSP 1.0 archive for libcosim

The master's names are importable from here (``from roadmu.cosim import CoSimulation``), loaded on
first use (PEP 562) so that importing the package costs nothing.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Component": "master",
    "CoSimulation": "master",
    "FmiError": "master",
    "read_csv": "master",
    "simulate_scenario": "master",
    "write_csv": "master",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> object:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)
