"""``roadmu sweep``: how the estimator degrades, as a parameter study defined as data.

spec.py reads a sweep specification and expands it into cases; case.py is one case (content key,
run and score in a worker); runner.py runs the missing cases on an executor (roadmu.cosim.executors:
local processes or Ray) with the resumable cache; report.py writes the table, plots and summary.
The perturbations themselves live in roadmu.cosim.perturbations, usable by any co-simulation.
"""

__all__ = ["case", "report", "runner", "spec"]
