"""Golden results of the friction-estimator FMU: reference CSVs per catalogue run and a tube comparison.

A reference (``<scenario>_ref.csv``, like the Reference FMUs' ``_ref.csv``) holds ``time`` [s] and every
output of every estimator instance (``set<n>.<output>``) of the closed-loop run of that scenario,
recorded every ``decimation`` communication steps. ``settings.toml`` beside them records how they were
made: step, decimation, input sets, scenarios, the tolerance tube, and the GUIDs and weight hashes
of the FMUs.

The tube follows fmpy.util.validate_signal (a band around the reference, widened horizontally by a
few samples and vertically by a tolerance), in numpy: fmpy's needs scipy, returns only the share of
outliers, and widens by 10 % of each signal's range, which would hide a small drift. Here a sample
drifts when it lies outside [min - atol, max + atol] of the reference over the +/- ``shift``
neighbouring samples; atol is ``real_abs`` for Real outputs and ``discrete_abs`` (0: exact) for
Integer and Boolean ones, so a discrete output may switch at most ``shift`` samples early or late.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from roadmu.cosim.batch import instance_name
from roadmu.estimator.estimator import INPUT_SETS
from roadmu.paths import FMU_SOURCES

REFERENCE_DIR = FMU_SOURCES / "FrictionEstimator" / "references"
SETTINGS_NAME = "settings.toml"
UPDATE_COMMAND = "python build.py && roadmu regress --update"


@dataclass(frozen=True)
class Tolerance:
    """The tube: ``real_abs`` [output unit] around Real outputs, ``discrete_abs`` around Integer and
    Boolean ones, both widened by ``shift`` samples either side."""

    real_abs: float = 0.01
    discrete_abs: float = 0.0
    shift: int = 1

    def describe(self, interval: float) -> str:
        discrete = "exact" if self.discrete_abs == 0 else f"+/- {self.discrete_abs:g}"
        return (
            f"Real outputs +/- {self.real_abs:g}, Integer/Boolean {discrete}, "
            f"+/- {self.shift} sample(s) of {interval * 1e3:g} ms"
        )


@dataclass
class Settings:
    """How the references were made (see settings.toml)."""

    step: float = 1e-3  # s, communication step
    decimation: int = 10  # record every n-th step
    input_sets: tuple[int, ...] = INPUT_SETS
    scenarios: tuple[str, ...] = ()
    tolerance: Tolerance = field(default_factory=Tolerance)
    estimator_guid: str = ""
    vehicle_guid: str = ""
    weights_status: str = ""
    weights_sha256: dict[str, str] = field(default_factory=dict)

    @property
    def interval(self) -> float:
        """Time between reference rows [s]."""
        return self.step * self.decimation


@dataclass(frozen=True)
class Drift:
    """One output of one run outside the tube: first violation [s], largest deviation, samples."""

    scenario: str
    variable: str
    first_time: float | None
    max_deviation: float
    outside: int
    samples: int
    reason: str = ""

    def __str__(self) -> str:
        if self.reason:
            return f"DRIFT  {self.scenario}  {self.variable}: {self.reason}"
        return (
            f"DRIFT  {self.scenario:15s} {self.variable:24s} first at t = {self.first_time:.3f} s  "
            f"max |dev| {self.max_deviation:.4g}  outside {self.outside} of {self.samples} samples"
        )


def reference_path(directory: Path, scenario: str) -> Path:
    return Path(directory) / f"{scenario}_ref.csv"


def reference_table(record: np.ndarray, input_sets: tuple[int, ...]) -> np.ndarray:
    """``time`` and every estimator output of the given input sets from a roadmu.cosim.batch record."""
    prefixes = tuple(f"{instance_name(n)}." for n in input_sets)
    names = ["time"] + [n for n in record.dtype.names if n.startswith(prefixes)]
    return record[names]


def write_reference(path: Path, table: np.ndarray) -> Path:
    """CSV with a header row: time to the millisecond, Reals to 5 significant digits (far below the
    tube), the others as integers."""
    names = table.dtype.names
    formats = ["%.3f" if n == "time" else ("%.5g" if table.dtype[n].kind == "f" else "%d") for n in names]
    columns = np.column_stack([table[n].astype(np.float64) for n in names])
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, columns, delimiter=",", header=",".join(names), comments="", fmt=formats)
    return path


def read_reference(path: Path) -> np.ndarray:
    """A reference CSV as a structured float64 array."""
    return np.genfromtxt(path, delimiter=",", names=True, deletechars="", dtype=np.float64)


def _tube(reference: np.ndarray, shift: int, atol: float) -> tuple[np.ndarray, np.ndarray]:
    padded = np.pad(reference, shift, mode="edge")
    windows = sliding_window_view(padded, 2 * shift + 1)
    return windows.min(axis=1) - atol, windows.max(axis=1) + atol


def compare(scenario: str, result: np.ndarray, reference: np.ndarray, tolerance: Tolerance) -> list[Drift]:
    """Every output of ``reference`` that ``result`` leaves the tube of (same time grid required)."""
    names = [n for n in reference.dtype.names if n != "time"]
    t_ref, t = reference["time"], result["time"]
    if t.shape != t_ref.shape or np.max(np.abs(t - t_ref)) > 1e-6:
        grids = f"{t.size} samples to {t[-1]:g} s, reference {t_ref.size} to {t_ref[-1]:g} s"
        return [Drift(scenario, "time", None, float("nan"), 0, 0, reason=f"time grid differs: {grids}")]
    drifts = []
    for name in names:
        if name not in result.dtype.names:
            drifts.append(
                Drift(scenario, name, None, float("nan"), 0, 0, reason="output missing from the run")
            )
            continue
        y = result[name].astype(np.float64)
        y_ref = reference[name]
        real = result.dtype[name].kind == "f"
        lower, upper = _tube(y_ref, tolerance.shift, tolerance.real_abs if real else tolerance.discrete_abs)
        outside = (y < lower) | (y > upper) | (np.isnan(y) != np.isnan(y_ref))
        if outside.any():
            first = int(np.flatnonzero(outside)[0])
            deviation = float(np.nanmax(np.abs(y - y_ref)))
            drifts.append(Drift(scenario, name, float(t[first]), deviation, int(outside.sum()), int(y.size)))
    return drifts


def _toml_value(value) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def write_settings(path: Path, settings: Settings) -> Path:
    """settings.toml with comments, in a stable order."""
    t = settings.tolerance
    lines = [
        "# Golden results of FrictionEstimator.fmu: how the <scenario>_ref.csv files beside this were made.",
        "# Written by `roadmu regress --update`; regenerate after a deliberate change with:",
        f"#     {UPDATE_COMMAND}",
        "# and commit the references with the change. Edit [tolerance] here, then regenerate, to change the tube.",
        "",
        f"step = {_toml_value(settings.step)}  # s, communication step of the closed-loop runs",
        f"decimation = {settings.decimation}  # a reference row every {settings.interval * 1e3:g} ms",
        f"input_sets = {_toml_value(list(settings.input_sets))}  # one estimator instance (set<n>) per input set",
        f"scenarios = {_toml_value(list(settings.scenarios))}",
        "",
        "[tolerance]",
        f"real_abs = {_toml_value(t.real_abs)}  # Real outputs (mu_hat_*) may deviate this much [1]",
        f"discrete_abs = {_toml_value(t.discrete_abs)}  # Integer and Boolean outputs: 0 means exact",
        f"shift = {t.shift}  # ... within +/- this many reference samples",
        "",
        "[estimator]",
        f"guid = {_toml_value(settings.estimator_guid)}",
        f"weights_status = {_toml_value(settings.weights_status)}  # the model card's status",
        "",
        "[estimator.weights_sha256]",
        *(f"{_toml_value(k)} = {_toml_value(v)}" for k, v in sorted(settings.weights_sha256.items())),
        "",
        "[vehicle]",
        f"guid = {_toml_value(settings.vehicle_guid)}",
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def read_settings(path: Path) -> Settings:
    """The settings of a reference folder."""
    with Path(path).open("rb") as stream:
        data = tomllib.load(stream)
    tolerance = data.get("tolerance", {})
    estimator = data.get("estimator", {})
    return Settings(
        step=float(data["step"]),
        decimation=int(data["decimation"]),
        input_sets=tuple(int(n) for n in data["input_sets"]),
        scenarios=tuple(data["scenarios"]),
        tolerance=Tolerance(
            real_abs=float(tolerance.get("real_abs", Tolerance.real_abs)),
            discrete_abs=float(tolerance.get("discrete_abs", Tolerance.discrete_abs)),
            shift=int(tolerance.get("shift", Tolerance.shift)),
        ),
        estimator_guid=estimator.get("guid", ""),
        vehicle_guid=data.get("vehicle", {}).get("guid", ""),
        weights_status=estimator.get("weights_status", ""),
        weights_sha256=dict(estimator.get("weights_sha256", {})),
    )
