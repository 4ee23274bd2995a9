"""Write a catalogue scenario as an SSP 1.0 archive (System Structure and Parameterization) that
libcosim (libcosimpy's ``CosimExecution.from_ssp_file``) and other SSP tools load and run.

The archive holds::

    SystemStructure.ssd              the system: components, connectors, connections, experiment
    resources/<Name>.fmu             DriverInputs, VehicleDynamics, FrictionEstimatorNative
    resources/<Name>.ssv             one parameter set per component that the scenario sets

Choices where SSP and libcosim leave room:

- The driver inputs are time signals and SSP 1.0 has no time series, so they come from a third FMU,
  DriverInputs.fmu (fmu_src/DriverInputs/), which plays piecewise-linear breakpoints given as its
  parameters; the scenario's breakpoints are that FMU's parameter set. It interpolates like numpy's
  ``interp``, so it reproduces roadmu's own external inputs.
- Connections by name, as in roadmu.cosim: every input of a component whose name is an output of an
  earlier component is connected to the nearest such one; a unit mismatch is refused.
- The communication step is libcosim's annotation ``osp:FixedStepAlgorithm baseStepSize`` in the
  ``DefaultExperiment`` (the only step setting libcosim reads from an SSD); libcosim's fixed-step
  master is a Jacobi scheme like roadmu's, so the coupled results match (tests/test_ssp.py).
- Parameter sets live in .ssv files referenced by ``ParameterBinding source``, so a user can swap
  one without touching the .ssd.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import fmpy

from roadmu.fmi.archive import write_fmu_archive
from roadmu.scenarios.catalogue import SIGNALS, Scenario

NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
for _prefix, _uri in NAMESPACES.items():
    ET.register_namespace(_prefix, _uri)
SSD_NAME = "SystemStructure.ssd"
DRIVER = "DriverInputs"
VEHICLE = "VehicleDynamics"
ESTIMATOR = "FrictionEstimatorNative"
_SSP_TYPES = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean"}

ParameterValue = float | int | bool


def _tag(name: str) -> str:
    prefix, local = name.split(":")
    return f"{{{NAMESPACES[prefix]}}}{local}"


@dataclass(frozen=True)
class SspComponent:
    """One FMU of the system with the parameter values the system gives it."""

    name: str
    fmu: Path
    parameters: Mapping[str, ParameterValue] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    start: str
    start_connector: str
    end: str
    end_connector: str


def driver_parameters(scenario: Scenario, driver_fmu: Path) -> dict[str, ParameterValue]:
    """DriverInputs' parameters that play ``scenario``'s driver inputs; ValueError if one has more
    breakpoints than the FMU holds."""
    names = {v.name for v in fmpy.read_model_description(str(driver_fmu)).modelVariables}
    parameters: dict[str, ParameterValue] = {}
    for signal in SIGNALS:
        curve = scenario.signals[signal]
        capacity = sum(1 for n in names if n.startswith(f"{signal}_t_"))
        if len(curve.times) > capacity:
            raise ValueError(
                f"scenario {scenario.name!r}: {signal} has {len(curve.times)} breakpoints, "
                f"{driver_fmu.name} plays at most {capacity}"
            )
        parameters[f"{signal}_n"] = len(curve.times)
        for k, (t, value) in enumerate(zip(curve.times, curve.values, strict=True), start=1):
            parameters[f"{signal}_t_{k}"] = float(t)
            parameters[f"{signal}_v_{k}"] = float(value)
    return parameters


def connect_by_name(components: Sequence[SspComponent]) -> list[Connection]:
    """Every input fed by the nearest earlier component with an output of that name (same unit)."""
    upstream: dict[str, tuple[str, str | None]] = {}
    connections = []
    for component in components:
        description = fmpy.read_model_description(str(component.fmu))
        for variable in description.modelVariables:
            if variable.causality == "input" and variable.name in upstream:
                source, unit = upstream[variable.name]
                if unit != variable.unit:
                    raise ValueError(
                        f"{source}.{variable.name} [{unit}] cannot feed {component.name}.{variable.name} "
                        f"[{variable.unit}]: the units differ"
                    )
                connections.append(Connection(source, variable.name, component.name, variable.name))
        for variable in description.modelVariables:
            if variable.causality == "output":
                upstream[variable.name] = (component.name, variable.unit)
    return connections


def _format(value: ParameterValue) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value) if isinstance(value, int) else repr(float(value))


def parameter_set_xml(name: str, fmu: Path, values: Mapping[str, ParameterValue]) -> bytes:
    """An .ssv parameter set: each value typed as the FMU declares the variable."""
    types = {v.name: v.type for v in fmpy.read_model_description(str(fmu)).modelVariables}
    root = ET.Element(_tag("ssv:ParameterSet"), {"version": "1.0", "name": name})
    parameters = ET.SubElement(root, _tag("ssv:Parameters"))
    for key, value in values.items():
        if key not in types:
            raise ValueError(f"{fmu.name} has no variable {key!r}")
        parameter = ET.SubElement(parameters, _tag("ssv:Parameter"), {"name": key})
        ET.SubElement(parameter, _tag(f"ssv:{_SSP_TYPES[types[key]]}"), {"value": _format(value)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def _component_element(parent: ET.Element, component: SspComponent) -> None:
    element = ET.SubElement(
        parent,
        _tag("ssd:Component"),
        {
            "name": component.name,
            "source": f"resources/{component.fmu.name}",
            "type": "application/x-fmu-sharedlibrary",
        },
    )
    connectors = ET.SubElement(element, _tag("ssd:Connectors"))
    for variable in fmpy.read_model_description(str(component.fmu)).modelVariables:
        if variable.causality in ("input", "output"):
            connector = ET.SubElement(
                connectors, _tag("ssd:Connector"), {"name": variable.name, "kind": variable.causality}
            )
            ET.SubElement(connector, _tag(f"ssc:{_SSP_TYPES[variable.type]}"))
    if component.parameters:
        bindings = ET.SubElement(element, _tag("ssd:ParameterBindings"))
        ET.SubElement(
            bindings,
            _tag("ssd:ParameterBinding"),
            {"type": "application/x-ssp-parameter-set", "source": f"resources/{component.name}.ssv"},
        )


def system_structure_xml(
    name: str, description: str, components: Sequence[SspComponent], stop_time: float, step: float
) -> bytes:
    """The SystemStructure.ssd of ``components`` connected by name, run 0..stop_time [s] at ``step`` [s]."""
    root = ET.Element(
        _tag("ssd:SystemStructureDescription"),
        {"version": "1.0", "name": name, "generationTool": "roadmu ssp"},
    )
    system = ET.SubElement(root, _tag("ssd:System"), {"name": name, "description": description})
    elements = ET.SubElement(system, _tag("ssd:Elements"))
    for component in components:
        _component_element(elements, component)
    connections = ET.SubElement(system, _tag("ssd:Connections"))
    for c in connect_by_name(components):
        attributes = {"startElement": c.start, "startConnector": c.start_connector}
        ET.SubElement(
            connections,
            _tag("ssd:Connection"),
            {**attributes, "endElement": c.end, "endConnector": c.end_connector},
        )
    experiment = ET.SubElement(
        root, _tag("ssd:DefaultExperiment"), {"startTime": "0.0", "stopTime": repr(float(stop_time))}
    )
    annotation = ET.SubElement(
        ET.SubElement(experiment, _tag("ssd:Annotations")),
        _tag("ssc:Annotation"),
        {"type": "com.opensimulationplatform"},
    )
    algorithm = ET.SubElement(annotation, _tag("osp:Algorithm"))
    ET.SubElement(algorithm, _tag("osp:FixedStepAlgorithm"), {"baseStepSize": repr(float(step))})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def scenario_components(scenario: Scenario, fmu_dir: Path) -> list[SspComponent]:
    """DriverInputs -> VehicleDynamics -> FrictionEstimatorNative with the scenario's parameters."""
    fmus = {name: Path(fmu_dir) / f"{name}.fmu" for name in (DRIVER, VEHICLE, ESTIMATOR)}
    missing = [str(path) for path in fmus.values() if not path.exists()]
    if missing:
        raise FileNotFoundError(f"FMU not found: {', '.join(missing)} (run python build.py)")
    return [
        SspComponent(DRIVER, fmus[DRIVER], driver_parameters(scenario, fmus[DRIVER])),
        SspComponent(VEHICLE, fmus[VEHICLE], dict(scenario.parameters)),
        SspComponent(ESTIMATOR, fmus[ESTIMATOR]),
    ]


def write_ssp(scenario: Scenario, out: Path, fmu_dir: Path, step: float = 1e-3) -> Path:
    """Write ``scenario`` as the SSP 1.0 archive ``out`` (byte-reproducible); return its path."""
    if not step > 0:
        raise ValueError(f"communication step must be positive, got {step}")
    components = scenario_components(scenario, fmu_dir)
    files = {
        SSD_NAME: system_structure_xml(
            scenario.name, scenario.description, components, scenario.duration, step
        )
    }
    for component in components:
        files[f"resources/{component.fmu.name}"] = component.fmu.read_bytes()
        if component.parameters:
            files[f"resources/{component.name}.ssv"] = parameter_set_xml(
                f"{scenario.name}.{component.name}", component.fmu, component.parameters
            )
    return write_fmu_archive(Path(out), files)
