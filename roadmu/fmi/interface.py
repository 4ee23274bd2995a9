"""An FMU's interface, read from its ``interface.toml``: the one place its variables are defined.

Every FMU of the project keeps an ``interface.toml`` beside its sources. The build generates
the modelDescription.xml from it (and, for C FMUs, the C variable table), so the names, units,
start values and descriptions that importers see and the ones the code uses cannot drift apart.

File format::

    [model]
    name = "VehicleDynamics"
    description = "..."
    start_time = 0.0          # DefaultExperiment: at most MAX_DEFAULT_STEPS steps of step_size
    stop_time = 1.0
    step_size = 0.001

    [[variable]]
    name = "p_demand"
    type = "Real"             # Real | Integer | Boolean
    causality = "input"       # input | output | parameter | local
    variability = "continuous"  # optional; parameters default to "fixed"
    unit = "bar"              # Real only, a name from roadmu.fmi.units
    start = 0.0
    min = 0.0                 # optional
    max = 250.0               # optional
    description = "..."
    depends_on = []           # outputs only, optional: the inputs it feeds through from before
                              # fmi2DoStep (ModelStructure dependencies); default none

    [[variable]]
    name = "wheel_radius"
    causality = "parameter"
    unit = "m"
    start_from = "vehicle_fmus/VehicleDynamics/interface.toml"  # start = that FMU's start value
    description = "..."

    [[variable]]              # a numbered family: p_t_1 .. p_t_16, consecutive value references
    name = "p_t"
    count = 16                # optional; each member's description ends with "(k of 16)"
    ...

``start_from`` (a path relative to the repository root) takes the start value from the variable of
the same name in another interface.toml, so a default defined once (the paper's car in
VehicleDynamics) is the default everywhere; the unit must be the same there.

Every FMU of the project computes its outputs inside fmi2DoStep (or fmi2ExitInitializationMode)
from the inputs set before that call, so no output feeds through: the default ``depends_on = []``
writes ``dependencies=""`` and masters find no algebraic loop through these FMUs.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from roadmu.fmi.units import UNITS
from roadmu.paths import SOURCE_ROOT

VARIABLE_TYPES = ("Real", "Integer", "Boolean")
CAUSALITIES = ("input", "output", "parameter", "local")
# fmpy 0.3.32 `simulate` without options doubles the DefaultExperiment's stepSize until the run has at
# most this many steps: the DefaultExperiment of every FMU keeps within it (see _check_default_experiment).
MAX_DEFAULT_STEPS = 1000


@dataclass(frozen=True)
class Variable:
    """One FMI scalar variable."""

    name: str
    type: str
    causality: str
    description: str
    value_reference: int
    start: float | int | bool | None = None
    unit: str | None = None
    min: float | None = None
    max: float | None = None
    variability: str = "continuous"
    depends_on: tuple[str, ...] = ()

    @property
    def initial(self) -> str | None:
        """The FMI 2 ``initial`` attribute the project uses for this variable."""
        if self.causality in ("parameter", "input"):
            return None  # FMI 2 default (exact) applies
        return "calculated" if self.causality == "output" else "exact"


@dataclass(frozen=True)
class Interface:
    """Model-level facts plus the ordered variable list of one FMU."""

    name: str
    description: str
    variables: tuple[Variable, ...]
    start_time: float = 0.0
    stop_time: float = 1.0
    step_size: float = 1e-3
    extra: dict = field(default_factory=dict)

    def by_causality(self, causality: str) -> list[Variable]:
        return [v for v in self.variables if v.causality == causality]

    def __getitem__(self, name: str) -> Variable:
        for variable in self.variables:
            if variable.name == name:
                return variable
        raise KeyError(f"{self.name} has no variable {name!r}")

    @property
    def names(self) -> list[str]:
        return [v.name for v in self.variables]


def _start_value(entry: dict, unit: str | None, where: str) -> float | int | bool | None:
    """``start``, or with ``start_from`` the start value of the same-named variable there."""
    source = entry.get("start_from")
    if source is None:
        return entry.get("start")
    if "start" in entry:
        raise ValueError(f"{where}: give start or start_from, not both")
    other = load_interface(SOURCE_ROOT / source)  # repository-relative; a wheel ships the same tree
    try:
        variable = other[entry["name"]]
    except KeyError:
        raise ValueError(f"{where}: start_from {source} has no variable {entry['name']!r}") from None
    if variable.unit != unit:
        raise ValueError(f"{where}: unit {unit!r} differs from {variable.unit!r} in {source}")
    return variable.start


def _check_dependencies(path: Path, variables: list[Variable]) -> None:
    inputs = {v.name for v in variables if v.causality == "input"}
    for variable in variables:
        if variable.depends_on and variable.causality != "output":
            raise ValueError(f"{path}: {variable.name}: only outputs have depends_on")
        unknown = set(variable.depends_on) - inputs
        if unknown:
            raise ValueError(f"{path}: {variable.name} depends_on {sorted(unknown)}, which are not inputs")


def _expand_counts(entries: list[dict], path: Path) -> list[dict]:
    """Replace every entry with ``count = n`` by its n members ``<name>_1`` .. ``<name>_n``."""
    expanded = []
    for entry in entries:
        count = entry.get("count")
        if count is None:
            expanded.append(entry)
            continue
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ValueError(f"{path}: variable {entry.get('name')}: count must be a positive integer")
        for k in range(1, count + 1):
            member = {key: value for key, value in entry.items() if key != "count"}
            member["name"] = f"{entry.get('name')}_{k}"
            if entry.get("description"):
                member["description"] = f"{entry['description']} ({k} of {count})"
            expanded.append(member)
    return expanded


def _variable(entry: dict, value_reference: int, where: str) -> Variable:
    """One checked ``[[variable]]`` entry; ``where`` names it in the ValueError."""
    vtype = entry.get("type", "Real")
    causality = entry.get("causality")
    if vtype not in VARIABLE_TYPES:
        raise ValueError(f"{where}: type must be one of {VARIABLE_TYPES}")
    if causality not in CAUSALITIES:
        raise ValueError(f"{where}: causality must be one of {CAUSALITIES}")
    if not entry.get("description"):
        raise ValueError(f"{where}: every variable needs a description")
    unit = entry.get("unit")
    if unit is not None and unit not in UNITS:
        raise ValueError(f"{where}: unknown unit {unit!r}; add it to roadmu/fmi/units.py")
    if vtype == "Real" and unit is None:
        raise ValueError(f"{where}: Real variables need a unit ('1' if dimensionless)")
    default_variability = "fixed" if causality == "parameter" else "continuous"
    if vtype != "Real" and causality != "parameter":
        default_variability = "discrete"
    return Variable(
        name=entry["name"],
        type=vtype,
        causality=causality,
        description=entry["description"],
        value_reference=value_reference,
        start=_start_value(entry, unit, where),
        unit=unit,
        min=entry.get("min"),
        max=entry.get("max"),
        variability=entry.get("variability", default_variability),
        depends_on=tuple(entry.get("depends_on", ())),
    )


def load_interface(path: str | Path) -> Interface:
    """Read and check an ``interface.toml``; raise ValueError naming the faulty entry."""
    path = Path(path)
    with path.open("rb") as stream:
        data = tomllib.load(stream)
    model = data.get("model", {})
    if "name" not in model:
        raise ValueError(f"{path}: [model] needs a name")
    variables = []
    seen = set()
    for index, entry in enumerate(_expand_counts(data.get("variable", []), path)):
        where = f"{path}: variable #{index} ({entry.get('name')})"
        if not entry.get("name") or entry["name"] in seen:
            raise ValueError(f"{where}: missing or duplicate name")
        seen.add(entry["name"])
        variables.append(_variable(entry, index, where))
    _check_dependencies(path, variables)
    extra = {
        k: v
        for k, v in model.items()
        if k not in ("name", "description", "start_time", "stop_time", "step_size")
    }
    interface = Interface(
        name=model["name"],
        description=model.get("description", ""),
        variables=tuple(variables),
        start_time=float(model.get("start_time", 0.0)),
        stop_time=float(model.get("stop_time", 1.0)),
        step_size=float(model.get("step_size", 1e-3)),
        extra=extra,
    )
    _check_default_experiment(path, interface)
    return interface


def _check_default_experiment(path: Path, interface: Interface) -> None:
    """Raise ValueError unless a plain ``fmpy simulate`` keeps the DefaultExperiment's step: fmpy 0.3.32
    doubles a stepSize until the run has at most MAX_DEFAULT_STEPS steps (an estimator then warns
    that its communication step is longer than its sample time)."""
    span, step = interface.stop_time - interface.start_time, interface.step_size
    if not (step > 0.0 and span > 0.0):
        raise ValueError(f"{path}: [model] needs step_size > 0 and stop_time > start_time")
    if span / step > MAX_DEFAULT_STEPS:
        raise ValueError(
            f"{path}: [model] stop_time - start_time = {span:g} s is more than {MAX_DEFAULT_STEPS} steps "
            f"of step_size {step:g} s, so a plain `fmpy simulate` would step coarser: make it at most "
            f"{MAX_DEFAULT_STEPS * step:g} s"
        )
