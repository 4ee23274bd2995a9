"""The co-simulation: FMUs connected by name and stepped at a fixed communication step.

Modules, one concern each:

- :mod:`.master`         the co-simulation master (``CoSimulation``, ``simulate_scenario``)
- :mod:`.slave`          one FMU of it: loaded once, instantiated per run, every status checked
- :mod:`.result_csv`     a run's recorded result as CSV and back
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

_EXPORTS = {
    "Component": "slave",
    "CoSimulation": "master",
    "FmiError": "slave",
    "read_csv": "result_csv",
    "simulate_scenario": "master",
    "write_csv": "result_csv",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> object:
    """The master's names, each imported from its module on first use."""
    module = _EXPORTS.get(name)
    if module == "master":
        from roadmu.cosim import master as module
    elif module == "slave":
        from roadmu.cosim import slave as module
    elif module == "result_csv":
        from roadmu.cosim import result_csv as module
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(module, name)
