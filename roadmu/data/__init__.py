"""Measured data: from a measurement file's channels to the estimator's input trace.

Modules, one concern each:

- :mod:`.recordings`   measurement files as channels: CSV, MDF4 (asammdf), CAN logs with a DBC
- :mod:`.signal_map`   which channel (or foreign FMU variable) carries each roadmu signal, in which unit
- :mod:`.trace_inputs` channels to the estimator's input trace: map, convert, resample, check
- :mod:`.trace_checks` sanity checks of a trace in roadmu units (a time axis in ms, speeds in km/h)
"""

__all__ = ["recordings", "signal_map", "trace_checks", "trace_inputs"]
