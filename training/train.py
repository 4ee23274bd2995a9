"""``roadmu train``: fit the networks of eq. 5 (the paper's 4-, 5- and 6-input sets and the physics set
7) on the dataset, seeded, on the CPU.

Training and validation are split by run (Grid.validation_names), never by sample: neighbouring
samples of one run are near duplicates. Each input set trains on the runs config.toml's
``[vehicles]`` gives it: the whole fleet, or the grid's reference car alone (the paper's sets
reproduce a network trained on one car); its validation rows are that car's held-out runs likewise. The exported numpy weights, not the torch model, are
validated, so the figures describe exactly what the FMU computes.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import torch
from tqdm import tqdm

from roadmu.estimator.calibration import CALIBRATION_NAMES, PAPER_CAR
from roadmu.estimator.features import INPUT_SET_FEATURES
from roadmu.estimator.network import Network
from roadmu.estimator.road_class import CLASS_NAMES, REFERENCE_MU
from roadmu.evaluation.metrics import ASPHALT_MIN, ICE_MAX, SNOW_MAX, Score
from roadmu.training.config import TrainConfig
from roadmu.training.dataset import Dataset
from roadmu.training.fleet import REFERENCE_NAME
from roadmu.training.model import FrictionNetwork

CLASS_REFERENCE = {CLASS_NAMES[code]: mu for code, mu in REFERENCE_MU.items()}  # the paper's reference values


def class_targets(mu: np.ndarray) -> np.ndarray:
    """The paper's class reference value of each true mu (the true mu between the classes)."""
    return np.where(
        mu < ICE_MAX,
        CLASS_REFERENCE["ice"],
        np.where(
            mu <= SNOW_MAX,
            CLASS_REFERENCE["snow"],
            np.where(mu > ASPHALT_MIN, CLASS_REFERENCE["asphalt"], mu),
        ),
    ).astype(np.float32)


def _row_weights(dataset: Dataset, rows: np.ndarray, config: TrainConfig) -> np.ndarray:
    """Loss weight of each training row (mean 1): runs weigh equally, then optionally run kinds too."""
    weights = np.ones(rows.sum())
    runs = dataset.run[rows]
    if config.weight_runs_equally:
        counts = np.bincount(runs, minlength=dataset.run_names.size).astype(np.float64)
        weights = weights / counts[runs]
    if config.kind_weights:
        kinds = dataset.run_kinds[runs]
        for kind, factor in config.kind_weights.items():
            weights[kinds == kind] *= factor
    return (weights / weights.mean()).astype(np.float32)


@dataclass
class TrainedNetwork:
    """A trained input set: its weight-file arrays, final training loss (weighted mean squared or absolute error, TrainConfig.loss_for) of each fitted
    network (one, or front and rear) and training time [s]."""

    input_set: int
    arrays: dict[str, np.ndarray]
    final_losses: list[float]
    seconds: float


AXLES = {"front": (0, 1), "rear": (2, 3)}  # wheel indices fl, fr | rl, rr


def selected_rows(dataset: Dataset, config: TrainConfig, input_set: int, validation: bool) -> np.ndarray:
    """Boolean mask of the training (or held-out) rows of ``input_set``: every vehicle's, or only the
    reference car's when config.toml's ``[vehicles]`` says so."""
    rows = dataset.rows(validation)
    if config.vehicles[input_set] == "reference":
        rows &= dataset.run_vehicles[dataset.run] == REFERENCE_NAME
    return rows


def train_network(
    dataset: Dataset, input_set: int, config: TrainConfig, progress: bool = True
) -> TrainedNetwork:  # the weight-file arrays include the training domain (training_domain)
    """Fit the ``input_set`` classifier on the dataset's training runs (deterministic per seed).

    With ``config.per_axle`` one network is fitted for the front and one for the rear wheels (the
    brake gains differ, so the same pressure means a different torque) and exported as one set per
    wheel (fl = fr, rl = rr); otherwise one network is shared by the four wheels.
    """
    start = time.perf_counter()
    training = selected_rows(dataset, config, input_set, validation=False)
    if not training.any():
        raise ValueError(
            f"input set {input_set}: the grid has no training run of its {config.vehicles[input_set]!r} "
            "vehicles (config.toml [vehicles])"
        )
    if not config.per_axle:
        rows = training
        arrays, losses = _fit(
            dataset, rows, input_set, config, config.seed + input_set, progress, "all wheels"
        )
        return TrainedNetwork(input_set, arrays, [losses[-1]], time.perf_counter() - start)
    fitted = {}
    losses = []
    for offset, (axle, wheels) in enumerate(AXLES.items()):
        rows = training & np.isin(dataset.wheel, wheels)
        fitted[axle], axle_losses = _fit(
            dataset, rows, input_set, config, config.seed + 10 * input_set + offset, progress, axle
        )
        losses.append(axle_losses[-1])
    arrays = dict(fitted["front"])
    for name in ("W1", "b1", "W2", "b2", "W3", "b3", "W4", "b4"):
        front, rear = fitted["front"][name], fitted["rear"][name]
        arrays[name] = np.stack([front, front, rear, rear])
    arrays.update(training_domain(dataset, input_set, training))
    return TrainedNetwork(input_set, arrays, losses, time.perf_counter() - start)


def training_domain(dataset: Dataset, input_set: int, rows: np.ndarray) -> dict[str, np.ndarray]:
    """The domain arrays of roadmu.estimator.domain: the range of every input feature over the
    training ``rows`` and of every calibration parameter over their runs' vehicles (a dataset
    without per-run calibrations drove the paper's car only)."""
    features = dataset.features[rows, : INPUT_SET_FEATURES[input_set]].astype(np.float64)
    runs = np.unique(dataset.run[rows])
    calibration = getattr(dataset, "calibration", None)
    if calibration is None:
        values = np.array([[PAPER_CAR[name] for name in CALIBRATION_NAMES]])
    else:
        names = [str(name) for name in dataset.calibration_names]
        values = np.asarray(calibration, dtype=np.float64)[runs][
            :, [names.index(n) for n in CALIBRATION_NAMES]
        ]
    return {
        "domain_min": features.min(axis=0),
        "domain_max": features.max(axis=0),
        "calibration_min": values.min(axis=0),
        "calibration_max": values.max(axis=0),
    }


def _fit(
    dataset: Dataset,
    rows: np.ndarray,
    input_set: int,
    config: TrainConfig,
    seed: int,
    progress: bool,
    label: str,
) -> tuple[dict[str, np.ndarray], list[float]]:
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # a tiny network: one thread is fastest and bit-reproducible
    try:
        n = INPUT_SET_FEATURES[input_set]
        features = torch.from_numpy(np.ascontiguousarray(dataset.features[rows, :n]))
        mu = dataset.mu[rows]
        target = torch.from_numpy(mu if config.target_for(input_set) == "mu" else class_targets(mu))
        weights = torch.from_numpy(_row_weights(dataset, rows, config))
        model = FrictionNetwork(input_set, config.feature_max)
        optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
        epochs = config.epochs_for(input_set)
        absolute = config.loss_for(input_set) == "absolute"
        total_steps = epochs * math.ceil(features.shape[0] / config.batch_size)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(
            optimiser, T_max=total_steps, eta_min=config.learning_rate_final
        )
        generator = torch.Generator().manual_seed(seed)
        losses = []
        bar = tqdm(
            range(epochs), desc=f"train {input_set}-input, {label}", unit="epoch", disable=not progress
        )
        for _ in bar:
            order = torch.randperm(features.shape[0], generator=generator)
            epoch_loss = 0.0
            for first in range(0, features.shape[0], config.batch_size):
                batch = order[first : first + config.batch_size]
                optimiser.zero_grad()
                error = model(features[batch]) - target[batch]
                loss = torch.mean(weights[batch] * (torch.abs(error) if absolute else error * error))
                loss.backward()
                optimiser.step()
                schedule.step()
                epoch_loss += float(loss.detach()) * batch.numel()
            losses.append(epoch_loss / features.shape[0])
            shown = losses[-1] if absolute else math.sqrt(losses[-1])
            bar.set_postfix({"mae" if absolute else "rmse": f"{shown:.3f}"})
        return model.export_arrays(config.output_range), losses
    finally:
        torch.set_num_threads(threads)


_worker: dict = {}


def _init_worker(dataset: Dataset, config: TrainConfig) -> None:
    _worker["dataset"], _worker["config"] = dataset, config


def _train_in_worker(input_set: int) -> TrainedNetwork:
    return train_network(_worker["dataset"], input_set, _worker["config"], progress=False)


def train_networks(
    dataset: Dataset, config: TrainConfig, jobs: int = 1, progress: bool = True
) -> Iterator[TrainedNetwork]:
    """Train ``config.input_sets``, yielding each TrainedNetwork in input-set order.

    With ``jobs`` > 1 the input sets are fitted in that many processes at once. Every fit is seeded
    by its own input set and axle and runs single-threaded, so the weights are byte-identical to a
    one-process run (tests/test_training_train.py).
    """
    sets = list(config.input_sets)
    jobs = max(1, min(jobs, len(sets)))
    if jobs == 1:
        for input_set in sets:
            yield train_network(dataset, input_set, config, progress)
        return
    context = multiprocessing.get_context("spawn")
    with context.Pool(jobs, initializer=_init_worker, initargs=(dataset, config)) as pool:
        bar = tqdm(
            total=len(sets), desc=f"train {len(sets)} input sets, {jobs} processes", disable=not progress
        )
        for network in pool.imap(_train_in_worker, sets):
            bar.update()
            yield network
        bar.close()


def predict(arrays: dict[str, np.ndarray], features: np.ndarray, wheel: np.ndarray) -> np.ndarray:
    """The estimator's own numpy network on rows of raw features [n, >= input_set] of ``wheel`` [n].

    Rows are grouped by wheel and fed to ``Network`` four at a time in the wheel's slot, so this is
    exactly the computation the FMU runs.
    """
    network = Network(arrays)
    n = len(network.feature_names)
    estimate = np.empty(features.shape[0])
    for slot in range(4):
        rows = np.flatnonzero(wheel == slot)
        if rows.size == 0:
            continue
        block = np.zeros((rows.size, 4, n))
        block[:, slot, :] = features[rows, :n]
        estimate[rows] = network(block)[:, slot]
    return estimate


def validation_table(dataset: Dataset, arrays: dict[str, np.ndarray], rows: np.ndarray) -> list[dict]:
    """Per true-mu surface of the held-out ``rows``: rows, outlier share, MAE (exported numpy network)."""
    estimate = predict(arrays, dataset.features[rows], dataset.wheel[rows])
    truth = dataset.mu[rows].astype(np.float64)
    table = []
    for mu in np.unique(np.round(truth, 3)):
        here = np.isclose(truth, mu, atol=1e-3)
        score = Score.of(estimate[here], truth[here])
        table.append(
            {
                "mu": float(mu),
                "rows": score.samples,
                "outlier_share": score.outlier_share,
                "outliers": int(round(score.outlier_share * score.samples)),
                "mae": score.mae,
            }
        )
    overall = Score.of(estimate, truth)
    table.append(
        {
            "mu": "all",
            "rows": overall.samples,
            "outlier_share": overall.outlier_share,
            "outliers": int(round(overall.outlier_share * overall.samples)),
            "mae": overall.mae,
        }
    )
    return table
