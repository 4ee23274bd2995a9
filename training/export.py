"""Write trained networks into the estimator's resources: weight files plus the model card.

The files go to roadmu.estimator's weights/ folder (or another folder for experiments), in the
format roadmu.estimator.network reads; ``python build.py`` then packs them into the FMUs.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path

import torch

from roadmu.cosim.variants import default_input_set
from roadmu.estimator.calibration import CALIBRATION_NAMES, CALIBRATION_UNITS
from roadmu.estimator.features import FEATURE_NAMES, FEATURE_UNITS, INPUT_SET_FEATURES
from roadmu.estimator.network import HIDDEN, WEIGHTS_DIR, save_weights
from roadmu.training.config import TrainConfig
from roadmu.training.dataset import Dataset
from roadmu.training.grid import Grid
from roadmu.training.train import TrainedNetwork

PAPER_TABLE_1 = {"ice": 0.01, "snow": 0.025, "asphalt": 0.0295}  # max outlier shares on training data


def grid_description(grid: Grid) -> dict:
    """What the training runs cover, for the model card."""
    scenarios = list(grid.scenarios.values())
    mus = sorted({round(float(s.parameters[k]), 3) for s in scenarios for k in ("mu_left", "mu_right")})
    speeds = sorted({s.speed_kmh for s in scenarios})
    masses = [float(s.parameters["vehicle_mass"]) for s in scenarios]
    kinds: dict[str, int] = {}
    for scenario in scenarios:
        kinds[scenario.kind] = kinds.get(scenario.kind, 0) + 1
    return {
        "runs": len(scenarios),
        "runs_by_kind": kinds,
        "road_mu": mus,
        "speed_kmh": speeds,
        "vehicle_mass_kg": [round(min(masses), 1), round(max(masses), 1)],  # range over the fleet
        "vehicles": len({v.name for v in grid.vehicles.values()}),
        "tyre_models": sorted({int(s.parameters.get("tyre_model", 0)) for s in scenarios}),
        "communication_step_s": grid.step,
        "vehicle": "VehicleDynamics.fmu (roadmu), sensor noise on vx, wheel speeds and pressures",
        "split": f"{grid.validation_share:.0%} of the runs held out for validation, drawn by run (seed {grid.seed})",
    }


TRAINED_ON = {
    "reference": "the grid's reference-car runs (the paper's car at three loads, or the car of --vehicle)",
    "fleet": "every run of the grid: the reference car and the fleet",
}
TARGET_TEXT = {
    "mu": "the true road mu under the wheel",
    "class": "the paper's class reference value of the band the true mu falls in (ice 0.1, snow 0.35, "
    "asphalt 0.9; the true mu between the bands)",
}
DEFAULT_SET_NOTE = (
    "The estimator FMUs' default input_set (interface.toml), chosen on the foreign-vehicle suite's dev "
    "part and the grid's validation runs, never on the paper's catalogue or the suite's test part."
)


def multiply_accumulates(n_features: int, hidden: int = HIDDEN) -> int:
    """Multiply-accumulates of one wheel's network evaluation: n inputs, three hidden layers, one output
    (the n normalisation divisions and 3 x hidden tanh come on top)."""
    return n_features * hidden + 2 * hidden * hidden + hidden


def _ranges(names, units, arrays: dict, prefix: str) -> dict:
    low, high = arrays[f"{prefix}_min"], arrays[f"{prefix}_max"]
    return {
        name: {"min": float(a), "max": float(b), "unit": unit}
        for name, unit, a, b in zip(names, units, low, high, strict=True)
    }


def _file_entry(network: TrainedNetwork, config: TrainConfig, validation: list[dict], data: bytes) -> dict:
    """The model card's entry of one weight file (``data``: its bytes)."""
    n = INPUT_SET_FEATURES[network.input_set]
    return {
        "input_set": network.input_set,
        "features": list(FEATURE_NAMES[:n]),
        "feature_units": list(FEATURE_UNITS[:n]),
        "multiply_accumulates_per_wheel": multiply_accumulates(n),
        "trained_on": TRAINED_ON[config.vehicles[network.input_set]],
        "epochs": config.epochs_for(network.input_set),
        "loss": config.loss_for(network.input_set),
        "target": TARGET_TEXT[config.target_for(network.input_set)],
        "training_domain": _ranges(FEATURE_NAMES[:n], FEATURE_UNITS[:n], network.arrays, "domain"),
        "calibration_domain": _ranges(CALIBRATION_NAMES, CALIBRATION_UNITS, network.arrays, "calibration"),
        "feature_max": [float(v) for v in network.arrays["feature_max"]],
        "shared_across_wheels": not config.per_axle,
        "per_axle": config.per_axle,
        "sha256": hashlib.sha256(data).hexdigest(),
        "final_training_loss": [round(float(v), 6) for v in network.final_losses],
        "training_seconds": round(network.seconds, 1),
        "validation": validation,
    }


def export(
    trained: Sequence[TrainedNetwork],
    dataset: Dataset,
    grid: Grid,
    config: TrainConfig,
    validation: dict[int, list[dict]],
    out_dir: Path = WEIGHTS_DIR,
) -> Path:
    """Write ``input_set_<n>.npz`` for every trained network and ``model_card.json``; return the card."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for network in trained:
        path = out_dir / f"input_set_{network.input_set}.npz"
        data = save_weights(path, network.arrays)
        files[path.name] = _file_entry(network, config, validation[network.input_set], data)
    card = {
        "status": "trained",
        "summary": (
            "Trained by `roadmu train` on the `roadmu dataset` grid (a reference car and a fleet of "
            "vehicles): the paper's eq. 5 networks (4-, 5- and 6-input, on the reference car) and the "
            "physics-informed input set 7 (the six plus utilised friction, normalised brake force, "
            "force-slip slope and the slip relative to the free-rolling slip, from the vehicle "
            "calibration, on the whole fleet), fitted in torch on "
            "features from the estimator's own feature code; each file states the loss and target it "
            "was trained with."
        ),
        "network": f"eq. 5: 3 hidden layers of {HIDDEN} tanh neurons + 1 linear output (40 neurons)",
        "domain_note": (
            "training_domain: smallest and largest value of every input feature over the training rows; "
            "calibration_domain: range of every calibration parameter over the training runs' vehicles. "
            "Both are in the weight files: a calibration outside its range logs a warning at initialisation, "
            "a mass or feature outside its range clears in_domain_<wheel> and mu_valid_<wheel>."
        ),
        "weights": "one network per axle (front: fl, fr; rear: rl, rr)"
        if config.per_axle
        else "shared by the wheels",
        "training_data": grid_description(grid),
        "dataset_key": dataset.key,
        "dataset_rows": int(dataset.features.shape[0]),
        "seed": config.seed,
        "epochs": config.epochs,
        "loss_weights": {"runs_equally": config.weight_runs_equally, "kinds": config.kind_weights},
        "torch_version": torch.__version__,
        "validation_note": (
            "Per true road mu of the held-out runs: share of estimates outside the paper's band (ice < 0.2, "
            "snow 0.2-0.5, asphalt > 0.8, else +/- 0.1) and mean absolute error, over every sample at which "
            "the features are refreshed (braking, inside the eq. 1-4 window). Paper Table 1 (training data): "
            f"{PAPER_TABLE_1}."
        ),
        "files": files,
        "default_input_set": default_input_set(),
        "default_input_set_note": DEFAULT_SET_NOTE,
    }
    card_path = out_dir / "model_card.json"
    card_path.write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")
    return card_path
