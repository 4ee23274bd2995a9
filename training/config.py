"""Training settings (training/config.toml), readable without torch."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from roadmu.estimator.features import FEATURE_NAMES, INPUT_SET_FEATURES

CONFIG_PATH = Path(__file__).with_name("config.toml")
TARGETS = ("mu", "class")
# The runs an input set trains on: every vehicle of the grid's fleet, or its reference car alone (the
# paper's car, or the car of ``roadmu train --vehicle``).
VEHICLE_CHOICES = ("fleet", "reference")


@dataclass(frozen=True)
class TrainConfig:
    """Settings of training/config.toml."""

    seed: int
    input_sets: tuple[int, ...]
    target: str
    epochs: int  # every input set's, but those of epochs_by_set
    batch_size: int
    learning_rate: float
    learning_rate_final: float
    weight_runs_equally: bool
    kind_weights: dict[str, float]  # extra loss weight per run kind (normal, abs, cycles, jump, split)
    per_axle: bool
    output_range: tuple[float, float]
    feature_max: np.ndarray  # in the feature units, FEATURE_NAMES order
    vehicles: dict[int, str]  # per input set: "fleet" or "reference" (VEHICLE_CHOICES)
    epochs_by_set: dict[int, int] = field(default_factory=dict)  # input sets trained other epochs

    def epochs_for(self, input_set: int) -> int:
        """The epochs input set ``input_set`` trains for."""
        return self.epochs_by_set.get(input_set, self.epochs)

    @classmethod
    def load(cls, path: str | Path = CONFIG_PATH, **overrides) -> TrainConfig:
        with Path(path).open("rb") as stream:
            data = tomllib.load(stream)
        data.update({k: v for k, v in overrides.items() if v is not None})
        if overrides.get("epochs") is not None:  # an override applies to every input set
            data.pop("epochs_by_set", None)
        maxima = data["feature_max"]
        missing = [name for name in FEATURE_NAMES if name not in maxima]
        if missing:
            raise ValueError(f"{path}: feature_max lacks {', '.join(missing)}")
        if data["target"] not in TARGETS:
            raise ValueError(f"{path}: target must be one of {TARGETS}, got {data['target']!r}")
        bad_sets = [n for n in data["input_sets"] if n not in INPUT_SET_FEATURES]
        if bad_sets:
            raise ValueError(f"{path}: input sets are {tuple(INPUT_SET_FEATURES)}, got {bad_sets}")
        vehicles = {int(n): str(v) for n, v in data.get("vehicles", {}).items()}
        bad = {n: v for n, v in vehicles.items() if v not in VEHICLE_CHOICES or n not in INPUT_SET_FEATURES}
        if bad:
            raise ValueError(f"{path}: [vehicles] maps input sets to one of {VEHICLE_CHOICES}, got {bad}")
        return cls(
            seed=int(data["seed"]),
            input_sets=tuple(int(n) for n in data["input_sets"]),
            target=data["target"],
            epochs=int(data["epochs"]),
            batch_size=int(data["batch_size"]),
            learning_rate=float(data["learning_rate"]),
            learning_rate_final=float(data["learning_rate_final"]),
            weight_runs_equally=bool(data["weight_runs_equally"]),
            kind_weights={str(k): float(v) for k, v in data.get("kind_weights", {}).items()},
            per_axle=bool(data["per_axle"]),
            output_range=(float(data["output_range"][0]), float(data["output_range"][1])),
            feature_max=np.array([float(maxima[name]) for name in FEATURE_NAMES]),
            vehicles={n: vehicles.get(n, "fleet") for n in INPUT_SET_FEATURES},
            epochs_by_set=_epochs_by_set(data, path),
        )


def _epochs_by_set(data: dict, path: str | Path) -> dict[int, int]:
    """The config's [epochs_by_set] table: input set -> epochs, each a positive whole number."""
    table = {int(n): v for n, v in data.get("epochs_by_set", {}).items()}
    bad = {
        n: v for n, v in table.items() if n not in INPUT_SET_FEATURES or not (isinstance(v, int) and v > 0)
    }
    if bad:
        raise ValueError(f"{path}: [epochs_by_set] maps input sets to positive whole numbers, got {bad}")
    return table
