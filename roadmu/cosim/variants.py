"""The estimator variants a co-simulated run holds, side by side, all connected to the same vehicle.

A variant is one estimator FMU instance with its parameters, named by a key:

- the network estimator (FrictionEstimator.fmu) once per input set, keys 4, 5, 6 (the paper's
  classifiers) and 7 (the physics set, the FMUs' default), instances ``set4`` .. ``set7``;
- the model-based reference estimator (FrictionEstimatorModelBased.fmu), key and instance
  ``model_based``: the bar a network must clear.

Records name an estimator output ``<instance>.<output>`` (:func:`estimator_column`); evaluation,
report and plots iterate over the keys, so every table scores every variant the run held.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

MODEL_BASED = "model_based"
MODEL_BASED_FMU_NAME = "FrictionEstimatorModelBased.fmu"
VariantKey = int | str


def default_input_set() -> int:
    """The estimator FMUs' default ``input_set``: its start value in the estimator's interface.toml."""
    from roadmu.fmi.interface import load_interface
    from roadmu.paths import FMU_SOURCES

    return int(load_interface(FMU_SOURCES / "FrictionEstimator" / "interface.toml")["input_set"].start)


def instance_name(key: VariantKey) -> str:
    """The estimator instance of variant ``key`` (``set<n>`` for input set n)."""
    return f"set{int(key)}" if isinstance(key, int) else str(key)


def estimator_column(key: VariantKey, output: str) -> str:
    """The record column of estimator output ``output`` of variant ``key``."""
    return f"{instance_name(key)}.{output}"


def label(key: VariantKey) -> str:
    """A short name for tables: ``6-input`` or ``model-based``."""
    return f"{int(key)}-input" if isinstance(key, int) else key.replace("_", "-")


def title(key: VariantKey) -> str:
    """A table heading: ``6-input classifier`` or ``model-based reference estimator``."""
    return f"{int(key)}-input classifier" if isinstance(key, int) else f"{label(key)} reference estimator"


@dataclass(frozen=True)
class EstimatorVariant:
    """One estimator instance of every run: its key, FMU and parameters (set at each run)."""

    key: VariantKey
    fmu: Path
    parameters: Mapping[str, float | int | bool] = field(default_factory=dict)

    @property
    def instance(self) -> str:
        return instance_name(self.key)


def network_variants(fmu: Path, input_sets: Sequence[int]) -> tuple[EstimatorVariant, ...]:
    """The network estimator once per input set."""
    return tuple(EstimatorVariant(int(n), Path(fmu), {"input_set": int(n)}) for n in input_sets)


def model_based_variant(fmu: Path) -> EstimatorVariant:
    """The model-based reference estimator with its default parameters."""
    return EstimatorVariant(MODEL_BASED, Path(fmu))
