"""Signal maps: which channel of a measurement file (or variable of a foreign FMU) carries each roadmu
signal, and in which unit. One TOML format for every command that reads signals::

    [signals]
    vx       = { name = "VehSpd",     unit = "km/h" }
    omega_fl = { name = "WhlSpd_FL",  unit = "rpm" }     # ... omega_fr, omega_rl, omega_rr
    p_fl     = { name = "BrkPrs_FL",  unit = "MPa" }     # ... p_fr, p_rl, p_rr
    mass     = { value = 1650.0,      unit = "kg" }      # a constant where the source has no channel
    mu_fl    = { name = "Mu_FL" }                        # optional ground truth; unit defaults to roadmu's

A signal the map leaves out is read under its own roadmu name and unit. A key is a roadmu signal: a variable of the FrictionEstimator or VehicleDynamics interface.toml (the
one definition of its unit), or ``time`` [s]. ``name`` is the source's channel (a CSV column, an MDF4
channel, ``Message.Signal`` of a CAN log decoded with a DBC, or a variable of a vehicle FMU);
``value`` a constant instead. ``unit`` (default: roadmu's unit) is parsed and converted by pint; an
unknown unit, or one of another dimension than the signal's, is an error naming the signal.

Unit strings may use the FMI/Modelica syntax the project's FMUs declare (``m/s2``, ``kg.m2``,
``N.m/bar``): "." multiplies and a trailing integer is an exponent. pint treats radians as
dimensionless, so ``rpm`` converts to rad/s (2 pi/60) but also ``Hz`` would (1, not 2 pi): say ``rpm``.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pint

from roadmu.fmi.interface import load_interface
from roadmu.paths import FMU_SOURCES, VEHICLE_SOURCES

TIME = "time"
_ENTRY_KEYS = {"name", "value", "unit"}


class SignalMapError(ValueError):
    """A signal map is malformed or does not fit its source; the message names the file and signal."""


@cache
def unit_registry() -> pint.UnitRegistry:
    """The one pint registry of roadmu (pint's defaults know bar, MPa, km/h, rpm, ms)."""
    return pint.UnitRegistry()


def _pint_syntax(unit: str) -> str:
    """FMI/Modelica unit syntax (``kg.m2``, ``m/s2``, ``1``) as a pint expression."""
    text = unit.strip()
    if text in ("", "1", "-"):
        return "dimensionless"
    text = re.sub(r"(?<=[A-Za-z])\.(?=[A-Za-z])", "*", text)
    return re.sub(r"(?<=[A-Za-z])(-?\d+)\b", r"**\1", text)


def parse_unit(unit: str) -> pint.Unit:
    """``unit`` as a pint unit; raises ValueError (with pint's reason) for an unknown one."""
    try:
        return unit_registry().Unit(_pint_syntax(unit))
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AssertionError) as error:
        raise ValueError(f"unknown unit {unit!r} ({error})") from None
    except Exception as error:  # pint's parser raises assorted errors on syntax it cannot read
        raise ValueError(f"cannot read unit {unit!r} ({type(error).__name__}: {error})") from None


def linear_conversion(source: str, target: str) -> tuple[float, float]:
    """(scale, offset) with ``target_value = source_value * scale + offset``; ValueError if ``source``
    is unknown or of another dimension than ``target``."""
    src, dst = parse_unit(source), parse_unit(target)
    if src.dimensionality != dst.dimensionality:
        raise ValueError(f"unit {source!r} is {_dimension(src)}, not {_dimension(dst)} like {target!r}")
    quantity = unit_registry().Quantity
    offset = float(quantity(0.0, src).to(dst).magnitude)
    scale = float(quantity(1.0, src).to(dst).magnitude) - offset
    return scale, offset


def _dimension(unit: pint.Unit) -> str:
    text = str(unit.dimensionality)
    return "dimensionless" if text == "dimensionless" else text


def same_unit(a: str, b: str) -> bool:
    """True if units ``a`` and ``b`` mean the same (``kg.m2`` and ``kg*m**2``, ``1`` and none)."""
    try:
        scale, offset = linear_conversion(a, b)
    except ValueError:
        return False
    return math.isclose(scale, 1.0, rel_tol=1e-12) and abs(offset) < 1e-12


@cache
def roadmu_units() -> Mapping[str, str]:
    """Every roadmu signal and its unit: the estimator's and the vehicle's variables, plus time [s]."""
    units = {TIME: "s"}
    for path in (VEHICLE_SOURCES / "VehicleDynamics", FMU_SOURCES / "FrictionEstimator"):
        for variable in load_interface(path / "interface.toml").variables:
            units.setdefault(variable.name, variable.unit or "1")
    return units


@dataclass(frozen=True)
class SignalSource:
    """Where one roadmu signal comes from: a source ``name`` or a constant ``value``, in ``unit``."""

    signal: str
    unit: str
    roadmu_unit: str
    name: str | None = None
    value: float | None = None
    scale: float = 1.0  # roadmu value = source value * scale + offset
    offset: float = 0.0

    def to_roadmu(self, values):
        """Source values (in ``unit``) in roadmu's unit."""
        return np.asarray(values, dtype=float) * self.scale + self.offset

    def from_roadmu(self, values):
        """roadmu values in the source's unit."""
        return (np.asarray(values, dtype=float) - self.offset) / self.scale

    @property
    def described(self) -> str:
        where = f"{self.name!r}" if self.name is not None else f"constant {self.value:g}"
        return f"{where} [{self.unit}]"


@dataclass(frozen=True)
class SignalMap:
    """roadmu signal -> its source; ``path`` is the TOML file (None: the identity map)."""

    signals: Mapping[str, SignalSource]
    path: Path | None = None

    def __contains__(self, signal: str) -> bool:
        return signal in self.signals

    def __getitem__(self, signal: str) -> SignalSource:
        return self.signals[signal]

    def source_name(self, signal: str) -> str:
        """The source's name of ``signal`` (its own name where the map has no entry)."""
        entry = self.signals.get(signal)
        return entry.name if entry is not None and entry.name is not None else signal

    def completed(self, signals: Iterable[str]) -> SignalMap:
        """This map plus, for each of ``signals`` it leaves out, the signal under its own roadmu name
        and unit (a map names only what differs from roadmu's conventions)."""
        defaults = identity_map(s for s in signals if s not in self.signals)
        return SignalMap({**defaults.signals, **self.signals}, self.path)

    def where(self) -> str:
        return str(self.path) if self.path else "the file's own names"

    def check_fmu_units(self, model_description, fmu_name: str) -> None:
        """Every mapped FMU variable exists and declares the map's unit (if it declares one)."""
        variables = {v.name: v for v in model_description.modelVariables}
        for entry in self.signals.values():
            if entry.name is None:
                continue
            variable = variables.get(entry.name)
            if variable is None:
                raise SignalMapError(
                    f"{self.where()}: signal {entry.signal}: {fmu_name} has no variable {entry.name!r}"
                )
            declared = variable.unit or (variable.declaredType.unit if variable.declaredType else None)
            if declared and not same_unit(declared, entry.unit):
                raise SignalMapError(
                    f"{self.where()}: signal {entry.signal}: the map says {entry.name} is in {entry.unit!r} "
                    f"but {fmu_name} declares it in {declared!r}"
                )


def _entry(signal: str, raw: object, where: str) -> SignalSource:
    units = roadmu_units()
    if signal not in units:
        raise SignalMapError(f"{where}: unknown roadmu signal {signal!r}; known: {', '.join(sorted(units))}")
    if not isinstance(raw, dict) or not set(raw) <= _ENTRY_KEYS or ("name" in raw) == ("value" in raw):
        raise SignalMapError(
            f'{where}: signal {signal}: write {{ name = "...", unit = "..." }} or '
            f'{{ value = number, unit = "..." }}, got {raw!r}'
        )
    unit = raw.get("unit", units[signal])
    if not isinstance(unit, str):
        raise SignalMapError(f"{where}: signal {signal}: unit must be a string, got {unit!r}")
    try:
        scale, offset = linear_conversion(unit, units[signal])
    except ValueError as error:
        raise SignalMapError(f"{where}: signal {signal}: {error}") from None
    name, value = raw.get("name"), raw.get("value")
    if name is not None and (not isinstance(name, str) or not name):
        raise SignalMapError(f"{where}: signal {signal}: name must be a non-empty string, got {name!r}")
    if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
        raise SignalMapError(f"{where}: signal {signal}: value must be a number, got {value!r}")
    return SignalSource(
        signal, unit, units[signal], name, None if value is None else float(value), scale, offset
    )


def load_signal_map(path: str | Path) -> SignalMap:
    """Read and check a signal map TOML file (see the module doc)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SignalMapError(f"{path}: no such signal map") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise SignalMapError(f"{path}: not valid TOML ({error})") from None
    extra = set(data) - {"signals"}
    if not isinstance(data.get("signals"), dict) or extra:
        raise SignalMapError(
            f"{path}: a signal map has one table, [signals] (got {', '.join(data) or 'nothing'})"
        )
    signals = {signal: _entry(signal, raw, str(path)) for signal, raw in data["signals"].items()}
    names = [s.name for s in signals.values() if s.name is not None]
    doubled = sorted({n for n in names if names.count(n) > 1})
    if doubled:
        raise SignalMapError(f"{path}: source name(s) {', '.join(doubled)} mapped to more than one signal")
    return SignalMap(signals, path)


def identity_map(signals: Iterable[str] = ()) -> SignalMap:
    """The map of a source that uses roadmu's names and units (no --signals)."""
    units = roadmu_units()
    return SignalMap({s: SignalSource(s, units[s], units[s], name=s) for s in signals if s in units})
