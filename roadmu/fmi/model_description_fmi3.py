"""The FMI 3.0 layout of a Co-Simulation modelDescription.xml, from the same :class:`Interface` as
FMI 2 (written by :func:`roadmu.fmi.model_description.model_description_xml` with
``fmi_version="3.0"``), and the ``buildDescription.xml`` of the C FMUs.

The FMI 3 variant of a C FMU declares exactly the variables of its FMI 2 variant (same names,
value references, units, start values, min/max, descriptions), typed the FMI 3 way: ``Real``
becomes ``Float64``, ``Integer`` becomes ``Int32`` (the C runtime stores an ``int``), ``Boolean``
stays ``Boolean``. Choices where FMI 3 leaves room:

- FMI 3 requires exactly one independent variable: ``time`` [s], value reference
  :func:`time_value_reference` (one past the interface's variables, so every other value reference
  equals the FMI 2 one); the C runtime answers fmi3GetFloat64 on it with the instance's time;
- ``hasEventMode``, ``providesIntermediateUpdate`` and ``canReturnEarlyAfterIntermediateUpdate``
  are false: the C runtime steps in Step Mode only (fmi3_cosim.c);
- the ``instantiationToken`` is the content hash of the FMU's sources, like the FMI 2 ``guid``
  (the FMI 3 sources differ in the runtime file, so the two tokens differ);
- ModelStructure lists every output with the same ``dependencies`` as the FMI 2 variant (as
  value references, where FMI 2 gives indices; ``""`` = fed through from no input, it
  changes only in fmi3DoStep), and every ``initial = calculated`` variable as an InitialUnknown
  without ``dependencies`` (may depend on every known: model_initialize is not visible here).

The parts both versions share are in :mod:`roadmu.fmi.model_description_common`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from roadmu.fmi.interface import Interface, Variable
from roadmu.fmi.model_description_common import (
    CoSimulationCapabilities,
    FmiLayout,
    dependencies,
    flag,
    to_bytes,
    value_attributes,
    variable_attributes,
)

# interface.toml type -> FMI 3 element name
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
TIME_NAME = "time"


def time_value_reference(interface: Interface) -> int:
    """The value reference of the independent variable ``time``: one past the interface's."""
    return len(interface.variables)


def _time_variable(parent: ET.Element, interface: Interface) -> None:
    if TIME_NAME in interface.names:
        raise ValueError(
            f"{interface.name}: {TIME_NAME!r} is FMI 3's independent variable; rename the variable"
        )
    attributes = {
        "name": TIME_NAME,
        "valueReference": str(time_value_reference(interface)),
        "description": "Simulation time",
        "causality": "independent",
        "variability": "continuous",
        "unit": "s",
    }
    ET.SubElement(parent, "Float64", attributes)


def _variable(parent: ET.Element, variable: Variable) -> None:
    attributes = variable_attributes(variable) | value_attributes(variable)
    ET.SubElement(parent, FMI3_TYPES[variable.type], attributes)


def _cosimulation(root: ET.Element, model_identifier: str, capabilities: CoSimulationCapabilities) -> None:
    ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": model_identifier,
            "needsExecutionTool": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canGetAndSetFMUState": flag(capabilities.can_get_and_set_fmu_state),
            "canSerializeFMUState": flag(capabilities.can_serialize_fmu_state),
            "providesDirectionalDerivatives": "false",
            "providesAdjointDerivatives": "false",
            "providesPerElementDependencies": "false",
            "canHandleVariableCommunicationStepSize": flag(
                capabilities.can_handle_variable_communication_step_size
            ),
            "hasEventMode": "false",
            "providesIntermediateUpdate": "false",
            "canReturnEarlyAfterIntermediateUpdate": "false",
            "providesEvaluateDiscreteStates": "false",
        },
    )


def _value_reference(variable: Variable) -> int:
    return variable.value_reference


def _model_structure(structure: ET.Element, interface: Interface) -> None:
    for variable in interface.variables:
        if variable.causality == "output":
            ET.SubElement(
                structure,
                "Output",
                {
                    "valueReference": str(variable.value_reference),
                    "dependencies": dependencies(interface, variable, _value_reference),
                },
            )
    for variable in interface.variables:
        if variable.initial == "calculated":
            ET.SubElement(structure, "InitialUnknown", {"valueReference": str(variable.value_reference)})


def _variables(parent: ET.Element, interface: Interface) -> None:
    _time_variable(parent, interface)
    for variable in interface.variables:
        _variable(parent, variable)


def _units(interface: Interface) -> list[str]:
    real_units = [v.unit for v in interface.variables if v.type == "Real" and v.unit is not None]
    return [*real_units, "s"]  # s: the unit of the independent variable time


FMI3_LAYOUT = FmiLayout(
    fmi_version="3.0",
    token_attribute="instantiationToken",
    root_attributes={},
    cosimulation=_cosimulation,
    units=_units,
    variables=_variables,
    model_structure=_model_structure,
)


def build_description_xml(model_identifier: str, source_files: tuple[str, ...]) -> bytes:
    """The FMI 3 ``sources/buildDescription.xml``: the C files that make the binary (C99), the
    sources/ folder as include directory, no preprocessor definitions, libm. C FMUs of both FMI
    versions ship it."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    configuration = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    file_set = ET.SubElement(configuration, "SourceFileSet", {"language": "C99"})
    for name in source_files:
        ET.SubElement(file_set, "SourceFile", {"name": name})
    ET.SubElement(file_set, "IncludeDirectory", {"name": "."})
    ET.SubElement(configuration, "Library", {"name": "m"})
    return to_bytes(root)
