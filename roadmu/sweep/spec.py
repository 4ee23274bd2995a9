"""A sweep specification (TOML) and its expansion into cases.

    [sweep]                      # description, step = communication step [s] (default 0.001),
    description = "..."          # seed = seed of the perturbations' noise and dropouts (default 1)
    [vehicle]                    # optional: fmu (default: the built VehicleDynamics) and
    parameters = { }             #   parameters applied to every scenario
    [scenarios]
    catalogue = ["asphalt_50"]   # catalogue runs by name, or "all"
    grid = ["..."]               # training-grid runs by name (training/grid.toml)
    grid_held_out = 4            # this many of the grid's held-out (validation) runs, spread by name
    foreign = "dev"              # foreign-vehicle suite runs (training/foreign.toml): dev, test, all
                                 #   or a list of names
    [estimators.<name>]          # one line per estimator in every plot
    label = "6-input, Python"    # optional
    fmu = "FrictionEstimator"    # a built FMU's name (build/fmus/<name>.fmu) or a path relative to
    parameters = { input_set = 6 }   # the spec file
    [perturbation]               # optional: the baseline perturbation of every case
    [[axis]]
    target = "perturbation.mass_error"   # perturbation.<field>, vehicle.<parameter>,
    values = [-0.1, 0.0, 0.1]            # estimator.<parameter> or step
    label = "mass-estimate error"        # optional

Axes are varied one at a time, every other axis at its baseline: cases = axis values x scenarios x
estimators, per axis. Cases with the same content (an axis value that equals another axis's
baseline) have the same key and run once. Every estimator is told its vehicle's data-sheet
calibration (roadmu.scenarios.calibration, as ``roadmu evaluate`` does; the spec's estimator parameters
override it): it is calibrated for the car it rides on, and a mismatch is what the perturbations
model. The perturbations' seed is drawn per scenario from the sweep
seed, so every estimator and axis value of one scenario sees the same noise and dropouts.
"""

from __future__ import annotations

import tomllib
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from fmpy import read_model_description

from roadmu import paths
from roadmu.cosim.perturbations import NOISE_PARAMETERS, UNITS, Perturbation, PerturbationError
from roadmu.estimator.inputs import WHEELS
from roadmu.fmi.builders import ensure_fmu
from roadmu.scenarios import Scenario, UnknownScenarioError, get_scenario, scenario_names
from roadmu.scenarios.calibration import calibration_of
from roadmu.scenarios.catalogue import vehicle_default, vehicle_interface
from roadmu.sweep.case import Case, sha256


class SpecError(ValueError):
    """The sweep specification is malformed; the message names the file and the field."""


@dataclass(frozen=True)
class Estimator:
    name: str
    label: str
    fmu: Path
    parameters: Mapping[str, float | int | bool]
    defaults: Mapping[str, float | int | bool]  # the FMU's parameter start values
    units: Mapping[str, str]


@dataclass(frozen=True)
class Axis:
    target: str  # perturbation.<field> | vehicle.<parameter> | estimator.<parameter> | step
    values: tuple[float, ...]
    label: str
    unit: str

    @property
    def kind(self) -> str:
        return self.target.split(".", 1)[0]

    @property
    def parameter(self) -> str:
        return self.target.split(".", 1)[-1]


@dataclass(frozen=True)
class CaseRow:
    """One row of the result table: which axis value, scenario and estimator, and the case's key."""

    axis: int
    value: float
    scenario: str
    kind: str
    estimator: str
    key: str


@dataclass
class Sweep:
    path: Path
    description: str
    step: float
    seed: int
    vehicle_fmu: Path
    vehicle_parameters: dict
    scenarios: list[Scenario]
    estimators: list[Estimator]
    perturbation: Perturbation
    axes: list[Axis]
    rows: list[CaseRow] = field(default_factory=list)
    cases: dict[str, Case] = field(default_factory=dict)  # key -> case, each content once

    def fmu_bytes(self) -> dict[str, bytes]:
        """Every FMU the cases need, by the SHA-256 that the cases name them with."""
        files = [self.vehicle_fmu, *(e.fmu for e in self.estimators)]
        return {sha256(data): data for data in (Path(f).read_bytes() for f in files)}

    def baseline(self, axis: Axis, estimator: Estimator | None = None) -> float:
        """The value an axis holds while the others vary."""
        if axis.kind == "perturbation":
            if axis.parameter.startswith("radius_error"):
                wheel = axis.parameter.rsplit("_", 1)[-1]
                index = WHEELS.index(wheel) if wheel in WHEELS else 0
                return float(self.perturbation.radius_error[index])
            return float(getattr(self.perturbation, axis.parameter))
        if axis.kind == "vehicle":
            return float(self.vehicle_parameters.get(axis.parameter, vehicle_default(axis.parameter)))
        if axis.kind == "estimator":
            estimator = estimator or self.estimators[0]
            value = estimator.parameters.get(axis.parameter, estimator.defaults.get(axis.parameter))
            return float(value)
        return self.step


def _vehicle_parameters() -> set[str]:
    return {v.name for v in vehicle_interface().by_causality("parameter")}


def _fail(path: Path, where: str, message: str) -> SpecError:
    return SpecError(f"{path.name}: {where}: {message}")


def _only(table: Mapping, allowed: set[str], path: Path, where: str) -> None:
    unknown = set(table) - allowed
    if unknown:
        raise _fail(path, where, f"unknown key(s) {sorted(unknown)}; allowed: {sorted(allowed)}")


def _fmu_path(value: object, path: Path, where: str) -> Path:
    if not isinstance(value, str) or not value:
        raise _fail(path, where, "fmu must be a built FMU's name or a path")
    fmu = paths.FMU_DIR / f"{value}.fmu" if "/" not in value and not value.endswith(".fmu") else None
    fmu = fmu or (path.parent / value)
    if not ensure_fmu(fmu).exists():
        raise _fail(path, where, f"{fmu} not found (build the FMUs with: python build.py)")
    return fmu.resolve()


def _parameters(fmu: Path) -> tuple[dict, dict]:
    md = read_model_description(str(fmu))
    defaults, units = {}, {}
    for v in md.modelVariables:
        if v.causality == "parameter":
            kind = {"Real": float, "Integer": int, "Boolean": lambda s: s in ("true", "1")}.get(v.type, str)
            defaults[v.name] = kind(v.start) if isinstance(v.start, str) else v.start
            units[v.name] = v.unit or (v.declaredType.unit if v.declaredType is not None else None) or "1"
    return defaults, units


def _estimators(data: object, path: Path) -> list[Estimator]:
    if not isinstance(data, dict) or not data:
        raise _fail(path, "estimators", "name at least one estimator: [estimators.<name>] with fmu = ...")
    estimators = []
    for name, entry in data.items():
        where = f"estimators.{name}"
        if not isinstance(entry, dict):
            raise _fail(path, where, "must be a table with fmu (and optional label, parameters)")
        _only(entry, {"fmu", "label", "parameters"}, path, where)
        fmu = _fmu_path(entry.get("fmu"), path, where)
        defaults, units = _parameters(fmu)
        parameters = dict(entry.get("parameters", {}))
        for key in parameters:
            if key not in defaults:
                raise _fail(path, where, f"{fmu.name} has no parameter {key!r}; it has {', '.join(defaults)}")
        estimators.append(Estimator(name, str(entry.get("label", name)), fmu, parameters, defaults, units))
    _check_one_build_per_model(estimators, path)
    return estimators


def _check_one_build_per_model(estimators: list[Estimator], path: Path) -> None:
    """pythonfmu FMUs share their host's modules: one process can hold one build of each model."""
    import zipfile

    builds: dict[str, tuple[str, str]] = {}
    for estimator in estimators:
        with zipfile.ZipFile(estimator.fmu) as archive:
            if "resources/slavemodule.txt" not in archive.namelist():
                continue
        model = read_model_description(str(estimator.fmu)).coSimulation.modelIdentifier
        digest = sha256(estimator.fmu.read_bytes())
        name, known = builds.setdefault(model, (estimator.name, digest))
        if known != digest:
            raise _fail(
                path,
                f"estimators.{estimator.name}",
                f"another build of the pythonfmu model {model} than estimators.{name}: pythonfmu FMUs "
                "share their host's modules, so one sweep can run one build of it; sweep them separately",
            )


def _scenarios(data: object, path: Path) -> list[Scenario]:
    if not isinstance(data, dict):
        raise _fail(path, "scenarios", "missing [scenarios] (catalogue, grid, grid_held_out, foreign)")
    _only(data, {"catalogue", "grid", "grid_held_out", "foreign"}, path, "scenarios")
    catalogue = data.get("catalogue", [])
    names = scenario_names() if catalogue == "all" else list(catalogue)
    try:
        scenarios = [get_scenario(n) for n in names]
    except UnknownScenarioError as error:
        raise _fail(path, "scenarios.catalogue", str(error)) from None
    grid_names, held_out = list(data.get("grid", [])), int(data.get("grid_held_out", 0))
    if grid_names or held_out:
        from roadmu.training.grid import load_grid

        grid = load_grid()
        validation = sorted(grid.validation_names())
        if held_out > len(validation):
            raise _fail(path, "scenarios.grid_held_out", f"the grid holds {len(validation)} held-out runs")
        picked = (
            [validation[round(i * len(validation) / held_out)] for i in range(held_out)] if held_out else []
        )
        for name in grid_names + picked:
            if name not in grid.scenarios:
                raise _fail(path, "scenarios.grid", f"no grid run {name!r}")
            scenarios.append(grid.scenarios[name])
    scenarios += _foreign(data.get("foreign", []), path)
    if not scenarios:
        raise _fail(path, "scenarios", "names no run")
    return scenarios


def _foreign(selection: object, path: Path) -> list[Scenario]:
    """Runs of the foreign-vehicle suite: a part (dev, test), all of it, or a list of names."""
    if not selection:
        return []
    from roadmu.scenarios.foreign import foreign_suite

    suite = foreign_suite()
    if selection in ("dev", "test", "all"):
        return list(suite.select(None if selection == "all" else selection).scenarios.values())
    if not isinstance(selection, list):
        raise _fail(path, "scenarios.foreign", "dev, test, all or a list of run names")
    unknown = [n for n in selection if n not in suite.scenarios]
    if unknown:
        raise _fail(
            path, "scenarios.foreign", f"unknown run(s) {unknown}; known: {', '.join(suite.scenarios)}"
        )
    return [suite.scenarios[n] for n in selection]


def _axes(data: object, path: Path, estimators: list[Estimator]) -> list[Axis]:
    if not isinstance(data, list) or not data:
        raise _fail(path, "axis", "add at least one [[axis]] with target and values")
    axes = []
    for index, entry in enumerate(data):
        where = f"axis[{index}]"
        _only(entry, {"target", "values", "label"}, path, where)
        target, values = entry.get("target"), entry.get("values")
        if not isinstance(values, list) or not values or not all(isinstance(v, int | float) for v in values):
            raise _fail(path, where, "values must be a non-empty list of numbers")
        kind, _, name = str(target).partition(".")
        if kind == "perturbation" and name in UNITS:
            unit = UNITS[name]
        elif kind == "vehicle" and name in _vehicle_parameters():
            unit = vehicle_interface()[name].unit or "1"
        elif kind == "estimator" and all(name in e.defaults for e in estimators):
            unit = estimators[0].units.get(name) or "1"
        elif target == "step":
            unit = "s"
        else:
            raise _fail(
                path,
                where,
                f"unknown target {target!r}: perturbation.<{'|'.join(UNITS)}>, "
                "vehicle.<parameter>, estimator.<parameter of every estimator> or step",
            )
        axes.append(Axis(str(target), tuple(float(v) for v in values), str(entry.get("label", target)), unit))
    return axes


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep spec and expand it into cases (SpecError names what is wrong)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as error:
        raise SpecError(f"{path.name}: not valid TOML: {error}") from None
    _only(data, {"sweep", "vehicle", "scenarios", "estimators", "perturbation", "axis"}, path, "top level")
    head = data.get("sweep", {})
    _only(head, {"description", "step", "seed"}, path, "sweep")
    vehicle = data.get("vehicle", {})
    _only(vehicle, {"fmu", "parameters"}, path, "vehicle")
    known = _vehicle_parameters()
    for name in vehicle.get("parameters", {}):
        if name not in known:
            raise _fail(path, "vehicle.parameters", f"VehicleDynamics has no parameter {name!r}")
    estimators = _estimators(data.get("estimators"), path)
    try:
        perturbation = Perturbation()
        for name, value in data.get("perturbation", {}).items():
            perturbation = perturbation.with_value(name, value)
    except (PerturbationError, TypeError) as error:
        raise _fail(path, "perturbation", str(error)) from None
    sweep = Sweep(
        path=path,
        description=str(head.get("description", "")),
        step=float(head.get("step", 1e-3)),
        seed=int(head.get("seed", 1)),
        vehicle_fmu=_fmu_path(vehicle.get("fmu", "VehicleDynamics"), path, "vehicle"),
        vehicle_parameters=dict(vehicle.get("parameters", {})),
        scenarios=_scenarios(data.get("scenarios"), path),
        estimators=estimators,
        perturbation=perturbation,
        axes=_axes(data.get("axis"), path, estimators),
    )
    if sweep.step <= 0:
        raise _fail(path, "sweep.step", f"must be positive, got {sweep.step}")
    expand(sweep)
    return sweep


def expand(sweep: Sweep) -> None:
    """Fill ``sweep.rows`` (axis x value x scenario x estimator) and ``sweep.cases`` (by key)."""
    digests = {
        str(f): sha256(Path(f).read_bytes()) for f in [sweep.vehicle_fmu, *(e.fmu for e in sweep.estimators)]
    }
    for a, axis in enumerate(sweep.axes):
        for value in axis.values:
            for scenario in sweep.scenarios:
                for estimator in sweep.estimators:
                    try:
                        case = _case(sweep, axis, value, scenario, estimator, digests)
                    except PerturbationError as error:
                        raise _fail(sweep.path, f"axis[{a}]", str(error)) from None
                    key = case.key()
                    sweep.cases.setdefault(key, case)
                    sweep.rows.append(CaseRow(a, value, scenario.name, scenario.kind, estimator.name, key))


def _case(sweep: Sweep, axis: Axis, value: float, scenario: Scenario, estimator: Estimator, digests) -> Case:
    vehicle = {**scenario.parameters, **sweep.vehicle_parameters}
    # A value equal to the one in effect is left out, so that the case keeps the baseline's key.
    if axis.kind == "vehicle" and value != vehicle.get(axis.parameter, vehicle_default(axis.parameter)):
        vehicle[axis.parameter] = type(vehicle_default(axis.parameter))(value)
    calibration = {k: v for k, v in calibration_of(vehicle).items() if k in estimator.defaults}
    parameters = {**calibration, **estimator.parameters}
    default = parameters.get(axis.parameter, estimator.defaults.get(axis.parameter))
    if axis.kind == "estimator" and value != default:
        parameters[axis.parameter] = type(estimator.defaults[axis.parameter])(value)
    noise = {p: float(vehicle.get(p, vehicle_default(p))) for p in NOISE_PARAMETERS}
    perturbation = sweep.perturbation.with_value("seed", zlib.crc32(f"{sweep.seed} {scenario.name}".encode()))
    perturbation = replace(perturbation, base_noise=noise)
    if axis.kind == "perturbation":
        perturbation = perturbation.with_value(axis.parameter, value)
    # Plain dicts: the catalogue's read-only mappings do not pickle to workers.
    scenario = replace(scenario, parameters=dict(scenario.parameters), signals=dict(scenario.signals))
    return Case(
        scenario=scenario,
        vehicle_fmu=digests[str(sweep.vehicle_fmu)],
        vehicle_parameters=vehicle,
        estimator_fmu=digests[str(estimator.fmu)],
        estimator_parameters=parameters,
        perturbation=perturbation,
        step=value if axis.kind == "step" else sweep.step,
    )
