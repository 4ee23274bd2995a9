"""The parts of a modelDescription.xml that FMI 2.0 and FMI 3.0 share, written once for both.

:func:`write_document` lays out the document of either version in the order both schemas give
(CoSimulation, UnitDefinitions, LogCategories, DefaultExperiment, ModelVariables,
ModelStructure) and writes what the versions share: the root element's attributes (name,
description, version, author, license, generation tool and date), the unit definitions, the log
categories, the default experiment, a variable's common attributes and values, the dependencies
of an output and the byte-reproducible serialisation. What differs (the GUID or
instantiationToken, ScalarVariable versus typed elements, indices versus value references in
ModelStructure, the capability flags) is the version's :class:`FmiLayout`, in
:mod:`roadmu.fmi.model_description` (FMI 2) and :mod:`roadmu.fmi.model_description_fmi3`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from roadmu.fmi.fmu_documentation import project_info
from roadmu.fmi.interface import Interface, Variable
from roadmu.fmi.units import UNITS

GENERATION_TOOL = "roadmu build.py"
GENERATION_DATE = "2026-01-01T00:00:00Z"  # fixed, so that a file is byte-identical between builds


@dataclass(frozen=True)
class CoSimulationCapabilities:
    """The ``<CoSimulation>`` attributes the project sets (FMI 2.0 section 4.3.1, FMI 3.0 4.3.1)."""

    can_get_and_set_fmu_state: bool = True
    can_serialize_fmu_state: bool = True
    can_handle_variable_communication_step_size: bool = True
    source_files: tuple[str, ...] = field(default_factory=tuple)  # FMI 2 <SourceFiles> only
    # name -> description of the categories the FMU logs under (<LogCategories>)
    log_categories: tuple[tuple[str, str], ...] = field(default_factory=tuple)


def format_value(value: float | int | bool) -> str:
    """A start, min or max value as the XML attribute spells it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def flag(value: bool) -> str:
    return str(value).lower()


def root_element(
    fmi_version: str, interface: Interface, token: tuple[str, str], generation_date: str
) -> ET.Element:
    """``<fmiModelDescription>`` with the attributes of both versions; ``token`` is the
    version's (attribute name, value): ("guid", ...) or ("instantiationToken", ...)."""
    info = project_info()
    return ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": fmi_version,
            "modelName": interface.name,
            token[0]: token[1],
            "description": interface.description,
            "version": info.version,
            "author": info.author,
            "license": info.license,
            "generationTool": GENERATION_TOOL,
            "generationDateAndTime": generation_date,
            "variableNamingConvention": "flat",
        },
    )


def unit_definitions(root: ET.Element, units: Iterable[str]) -> None:
    """``<UnitDefinitions>``: each of ``units`` with its SI base-unit exponents."""
    definitions = ET.SubElement(root, "UnitDefinitions")
    for unit in sorted(set(units)):
        element = ET.SubElement(definitions, "Unit", {"name": unit})
        ET.SubElement(element, "BaseUnit", {key: format_value(value) for key, value in UNITS[unit].items()})


def log_categories(root: ET.Element, capabilities: CoSimulationCapabilities) -> None:
    if capabilities.log_categories:
        categories = ET.SubElement(root, "LogCategories")
        for name, description in capabilities.log_categories:
            ET.SubElement(categories, "Category", {"name": name, "description": description})


def default_experiment(root: ET.Element, interface: Interface) -> None:
    ET.SubElement(
        root,
        "DefaultExperiment",
        {
            "startTime": format_value(interface.start_time),
            "stopTime": format_value(interface.stop_time),
            "stepSize": format_value(interface.step_size),
        },
    )


def variable_attributes(variable: Variable) -> dict[str, str]:
    """name, valueReference, description, causality, variability and initial."""
    attributes = {
        "name": variable.name,
        "valueReference": str(variable.value_reference),
        "description": variable.description,
        "causality": variable.causality,
        "variability": variable.variability,
    }
    if variable.initial is not None:
        attributes["initial"] = variable.initial
    return attributes


def value_attributes(variable: Variable) -> dict[str, str]:
    """unit (Real), min and max (not for Boolean), and start unless the FMU calculates it."""
    attributes = {}
    if variable.type == "Real" and variable.unit is not None:
        attributes["unit"] = variable.unit
    if variable.type != "Boolean":
        cast = float if variable.type == "Real" else int
        if variable.min is not None:
            attributes["min"] = format_value(cast(variable.min))
        if variable.max is not None:
            attributes["max"] = format_value(cast(variable.max))
    if variable.start is not None and variable.initial != "calculated":
        attributes["start"] = format_value(variable.start)
    return attributes


def dependencies(interface: Interface, output: Variable, reference: Callable[[Variable], int]) -> str:
    """The ``dependencies`` attribute of an output: the inputs it feeds through from before the
    next doStep (``depends_on`` in interface.toml), each as ``reference`` names it (FMI 2: the
    1-based index, FMI 3: the value reference). ``""`` says it depends on none: it changes only
    in doStep."""
    names = {v.name: v for v in interface.variables}
    return " ".join(str(reference(names[name])) for name in output.depends_on)


def to_bytes(root: ET.Element) -> bytes:
    """The document, indented, with its XML declaration and a final newline."""
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


@dataclass(frozen=True)
class FmiLayout:
    """What one FMI version writes its own way (see the module docstring)."""

    fmi_version: str  # "2.0" or "3.0"
    token_attribute: str  # "guid" or "instantiationToken"
    root_attributes: dict[str, str]  # further attributes of <fmiModelDescription>
    cosimulation: Callable[[ET.Element, str, CoSimulationCapabilities], None]  # (root, identifier, caps)
    units: Callable[[Interface], list[str]]  # the units <UnitDefinitions> lists
    variables: Callable[[ET.Element, Interface], None]  # fills <ModelVariables>
    model_structure: Callable[[ET.Element, Interface], None]  # fills <ModelStructure>


def write_document(
    layout: FmiLayout,
    interface: Interface,
    token: str,
    model_identifier: str | None,
    capabilities: CoSimulationCapabilities | None,
    generation_date: str,
) -> bytes:
    """The modelDescription.xml bytes of ``interface`` in ``layout``'s FMI version."""
    capabilities = capabilities or CoSimulationCapabilities()
    root = root_element(layout.fmi_version, interface, (layout.token_attribute, token), generation_date)
    for name, value in layout.root_attributes.items():
        root.set(name, value)
    layout.cosimulation(root, model_identifier or interface.name, capabilities)
    unit_definitions(root, layout.units(interface))
    log_categories(root, capabilities)
    default_experiment(root, interface)
    layout.variables(ET.SubElement(root, "ModelVariables"), interface)
    layout.model_structure(ET.SubElement(root, "ModelStructure"), interface)
    return to_bytes(root)
