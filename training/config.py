"""Training settings (training/config.toml), readable without torch."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from roadmu.estimator.features import FEATURE_NAMES, INPUT_SET_FEATURES

CONFIG_PATH = Path(__file__).with_name("config.toml")
TARGETS = ("mu", "class")
# The training loss per row: "squared" error (the network learns the conditional mean of mu given its
# inputs) or "absolute" error (the conditional median: where the inputs cannot tell two roads apart,
# the median lies on one of them, the mean between them, outside both bands).
LOSSES = ("squared", "absolute")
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
    loss: str = "squared"  # every input set's, but those of loss_by_set (LOSSES)
    loss_by_set: dict[int, str] = field(default_factory=dict)
    target_by_set: dict[int, str] = field(default_factory=dict)  # input sets with another target

    def epochs_for(self, input_set: int) -> int:
        """The epochs input set ``input_set`` trains for."""
        return self.epochs_by_set.get(input_set, self.epochs)

    def loss_for(self, input_set: int) -> str:
        """The loss input set ``input_set`` trains with (one of LOSSES)."""
        return self.loss_by_set.get(input_set, self.loss)

    def target_for(self, input_set: int) -> str:
        """The target input set ``input_set`` learns (one of TARGETS)."""
        return self.target_by_set.get(input_set, self.target)

    @classmethod
    def load(cls, path: str | Path = CONFIG_PATH, **overrides) -> TrainConfig:
        with Path(path).open("rb") as stream:
            data = tomllib.load(stream)
        data.update({k: v for k, v in overrides.items() if v is not None})
        for name in ("epochs", "loss", "target"):  # an override applies to every input set
            if overrides.get(name) is not None:
                data.pop(f"{name}_by_set", None)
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
            epochs_by_set=_by_set(data, "epochs_by_set", path, _positive_int, "positive whole numbers"),
            loss=_loss(data.get("loss", "squared"), path),
            loss_by_set=_by_set(data, "loss_by_set", path, lambda v: v in LOSSES, f"one of {LOSSES}"),
            target_by_set=_by_set(data, "target_by_set", path, lambda v: v in TARGETS, f"one of {TARGETS}"),
        )


def _positive_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value > 0


def _loss(value: object, path: str | Path) -> str:
    if value not in LOSSES:
        raise ValueError(f"{path}: loss must be one of {LOSSES}, got {value!r}")
    return str(value)


def _by_set(data: dict, table_name: str, path: str | Path, valid, what: str) -> dict:
    """A per-input-set table of the config ([epochs_by_set], [loss_by_set]): input set -> value."""
    table = {int(n): v for n, v in data.get(table_name, {}).items()}
    bad = {n: v for n, v in table.items() if n not in INPUT_SET_FEATURES or not valid(v)}
    if bad:
        raise ValueError(f"{path}: [{table_name}] maps input sets to {what}, got {bad}")
    return table
