"""roadmu: road-friction estimation during braking on an open FMI co-simulation toolchain.

Subpackages, lowest layer first (a module imports only from its own package and the layers below;
tools/import_order.py checks it, docs/architecture.md draws it):

- :mod:`roadmu.estimator`  the estimator in numpy (fmu_src/estimator), the FrictionEstimator FMU's code
- :mod:`roadmu.paths`      where sources, FMUs and caches live, in a checkout or an installed package
- :mod:`roadmu.fmi`        FMUs: interfaces, building, modelDescription, conformance, logging
- :mod:`roadmu.scenarios`  braking scenarios as data, the foreign-vehicle suite, vehicle calibration
- :mod:`roadmu.data`       measurement files and signal maps, to the estimator's input trace
- :mod:`roadmu.cosim`      the co-simulation of vehicle and estimator FMUs, batches, executors
- :mod:`roadmu.evaluation` scores of the estimates against the true mu, and the studies built on them
- :mod:`roadmu.report`, :mod:`roadmu.training`  the Markdown report and figures; the network's training
- :mod:`roadmu.bench`, :mod:`roadmu.sweep`      run-time cost; robustness studies defined as data
- :mod:`roadmu.commands`, :mod:`roadmu.cli`     the ``roadmu`` command line

Importing the package imports none of them.
"""

__all__ = [
    "bench",
    "cli",
    "commands",
    "cosim",
    "data",
    "estimator",
    "evaluation",
    "fmi",
    "paths",
    "report",
    "scenarios",
    "sweep",
    "training",
]
