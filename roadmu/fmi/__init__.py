"""FMUs themselves: their interfaces, how each is built, what it declares and how it is checked.

- interfaces: :mod:`.interface` (interface.toml, the one definition of an FMU's variables),
  :mod:`.derived_interface`, :mod:`.units`
- building: :mod:`.builders` (every FMU by name, built on first use), :mod:`.c_fmu`,
  :mod:`.python_fmu`, :mod:`.native_estimator`, :mod:`.archive`; generated C: :mod:`.c_variables`,
  :mod:`.c_weights`, :mod:`.c_estimator_constants`; pythonfmu's C guard: :mod:`.pythonfmu_guard`
- what an FMU declares: :mod:`.model_description` (+ ``_common``, ``_fmi3``), :mod:`.fmu_documentation`,
  :mod:`.fmu_info` (read from an archive without loading it)
- running one: :mod:`.fmi_logging`, :mod:`.fmpy_raw`, :mod:`.pythonfmu_exit`, :mod:`.libcosim_runner`
- checking one: :mod:`.conformance` (the FMI 2 call-rule table; FMI 3 in :mod:`.conformance_fmi3`,
  their shared driver in :mod:`.conformance_driver`)
"""

__all__ = [
    "archive",
    "builders",
    "c_estimator_constants",
    "c_fmu",
    "c_variables",
    "c_weights",
    "conformance",
    "conformance_driver",
    "conformance_fmi3",
    "derived_interface",
    "fmi_logging",
    "fmpy_raw",
    "fmu_documentation",
    "fmu_info",
    "interface",
    "libcosim_runner",
    "model_description",
    "model_description_common",
    "model_description_fmi3",
    "native_estimator",
    "python_fmu",
    "pythonfmu_exit",
    "pythonfmu_guard",
    "units",
]
