"""Write a Co-Simulation modelDescription.xml (FMI 2.0, or FMI 3.0 for the C FMUs' FMI 3 variants)
from an :class:`Interface`.

All FMUs of the project (the C ones and the pythonfmu ones) get their modelDescription from
here, so every one of them declares units, descriptions, a DefaultExperiment and a
ModelStructure that ``fmpy validate`` accepts. The GUID (FMI 3: instantiationToken) is a hash of
the FMU's content, so building the same sources twice gives the same GUID. This module holds the
FMI 2 layout; the FMI 3 one is :mod:`roadmu.fmi.model_description_fmi3`, the parts both share
:mod:`roadmu.fmi.model_description_common`.
"""

from __future__ import annotations

import hashlib
import uuid
import xml.etree.ElementTree as ET

from roadmu.fmi.interface import Interface, Variable
from roadmu.fmi.model_description_common import (
    GENERATION_DATE,
    CoSimulationCapabilities,
    FmiLayout,
    dependencies,
    flag,
    value_attributes,
    variable_attributes,
    write_document,
)
from roadmu.fmi.model_description_fmi3 import FMI3_LAYOUT

__all__ = ["CoSimulationCapabilities", "content_guid", "model_description_xml"]


def content_guid(*parts: bytes) -> str:
    """A GUID that depends only on the given bytes (reproducible builds)."""
    digest = hashlib.sha256()
    for part in parts:
        digest.update(hashlib.sha256(part).digest())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"


def _scalar_variable(parent: ET.Element, variable: Variable) -> None:
    element = ET.SubElement(parent, "ScalarVariable", variable_attributes(variable))
    ET.SubElement(element, variable.type, value_attributes(variable))


def _cosimulation(root: ET.Element, model_identifier: str, capabilities: CoSimulationCapabilities) -> None:
    """The ``<CoSimulation>`` element with the project's capability flags and source files."""
    cosim = ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": model_identifier,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": flag(
                capabilities.can_handle_variable_communication_step_size
            ),
            "canInterpolateInputs": "false",
            "canRunAsynchronuously": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "true",
            "canGetAndSetFMUstate": flag(capabilities.can_get_and_set_fmu_state),
            "canSerializeFMUstate": flag(capabilities.can_serialize_fmu_state),
            "providesDirectionalDerivative": "false",
        },
    )
    if capabilities.source_files:
        sources = ET.SubElement(cosim, "SourceFiles")
        for name in capabilities.source_files:
            ET.SubElement(sources, "File", {"name": name})


def _index(variable: Variable) -> int:
    # FMI indices are 1-based positions in ModelVariables; value references are positions too.
    return variable.value_reference + 1


def _model_structure(structure: ET.Element, interface: Interface) -> None:
    """Outputs with their direct dependencies (FMI 2.0.4 section 2.2.8), and the InitialUnknowns.

    An output's ``dependencies`` lists the inputs it feeds through from; ``""`` says it depends on
    none (it changes only in fmi2DoStep). InitialUnknowns are the outputs (all ``initial =
    calculated``): the standard requires each of them there; their values after initialisation come
    from the parameters and start values, so their ``dependencies`` attribute is left out, which the
    standard reads as "may depend on every known" (a safe superset, as this module cannot see into
    model_initialize).
    """
    outputs = ET.SubElement(structure, "Outputs")
    for variable in interface.variables:
        if variable.causality == "output":
            ET.SubElement(
                outputs,
                "Unknown",
                {"index": str(_index(variable)), "dependencies": dependencies(interface, variable, _index)},
            )
    initial_unknowns = [v for v in interface.variables if v.initial == "calculated"]
    if initial_unknowns:
        parent = ET.SubElement(structure, "InitialUnknowns")
        for variable in initial_unknowns:
            ET.SubElement(parent, "Unknown", {"index": str(_index(variable))})


def _variables(parent: ET.Element, interface: Interface) -> None:
    for variable in interface.variables:
        _scalar_variable(parent, variable)


def _units(interface: Interface) -> list[str]:
    return [v.unit for v in interface.variables if v.unit is not None]


FMI2_LAYOUT = FmiLayout(
    fmi_version="2.0",
    token_attribute="guid",
    root_attributes={"numberOfEventIndicators": "0"},
    cosimulation=_cosimulation,
    units=_units,
    variables=_variables,
    model_structure=_model_structure,
)
LAYOUTS = {"2.0": FMI2_LAYOUT, "3.0": FMI3_LAYOUT}


def model_description_xml(
    interface: Interface,
    guid: str,
    model_identifier: str | None = None,
    capabilities: CoSimulationCapabilities | None = None,
    generation_date: str = GENERATION_DATE,
    fmi_version: str = "2.0",
) -> bytes:
    """Return the modelDescription.xml bytes for ``interface`` (Co-Simulation only).

    ``fmi_version`` "2.0" or "3.0" (then ``guid`` is the instantiationToken). ``generation_date``
    is fixed by default so the file is byte-identical between builds.
    """
    return write_document(
        LAYOUTS[fmi_version], interface, guid, model_identifier, capabilities, generation_date
    )
