"""``roadmu bench``: the estimator FMUs' run-time cost, side by side on one trace.

Modules, one concern each:

- :mod:`.trace`       the benchmark trace: the vehicle FMU's recorded outputs over the catalogue
- :mod:`.fmu_loop`    per-step cost of several FMUs in one fmpy FMU2Slave master loop
- :mod:`.bare_step`   the native estimator's step called directly from C (step_timer.c)
- :mod:`.closed_loop` wall time per simulated second of the vehicle co-simulated with an estimator
- :mod:`.stack_usage` the native step's worst-case stack, from gcc's call-graph information
- :mod:`.memory`      resident set growth of a C FMU over instantiate/free cycles and many steps
- :mod:`.report`      the whole benchmark and its table
"""

__all__ = ["bare_step", "closed_loop", "fmu_loop", "memory", "report", "stack_usage", "trace"]
