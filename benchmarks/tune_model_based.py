"""Score the model-based reference estimator's constants on training-grid runs (never the catalogue).

    python benchmarks/tune_model_based.py [--runs 60] [--seed 1] [ELASTICITY=0.3 ELASTICITY=0.5 ...]

Draws ``--runs`` runs of the shipped training grid (training/grid.toml, its fleet vehicles with
their data-sheet calibration), simulates them once with VehicleDynamics.fmu, runs the in-process
model-based estimator (fmu_src/estimator/model_based.py) over them with the shipped constants and
with every ``NAME=VALUE`` override given, and prints the outliers and MAE per run kind as
roadmu.evaluation.scoring scores them (every braking-window sample, four wheels pooled). This is how the
constants in FrictionEstimatorModelBased/readme.md were compared.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from roadmu.cosim import Component, CoSimulation
from roadmu.estimator import model_based
from roadmu.estimator.estimator import EstimatorParams
from roadmu.evaluation.scoring import WHEELS, RunTrace, score_run
from roadmu.paths import VEHICLE_FMU
from roadmu.scenarios.calibration import calibration_of
from roadmu.training.grid import load_grid


def simulate(runs: int, seed: int) -> list[tuple[str, str, dict, np.ndarray]]:
    """(name, kind, calibration, record) of ``runs`` grid runs drawn with ``seed``."""
    grid = load_grid()
    names = sorted(grid.scenarios)
    picked = sorted(np.random.default_rng(seed).choice(len(names), size=min(runs, len(names)), replace=False))
    out = []
    with CoSimulation([Component(Path(VEHICLE_FMU), name="VehicleDynamics")], step=grid.step) as cosim:
        for index in tqdm(picked, desc="simulating grid runs"):
            scenario = grid.scenarios[names[index]]
            record = cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
            out.append((scenario.name, scenario.kind, calibration_of(scenario.parameters), record))
    return out


def estimate(record: np.ndarray, calibration: dict) -> np.ndarray:
    """mu_hat [T, 4] of the in-process estimator, row k holding the outputs after row k - 1."""
    estimator = model_based.ModelBasedEstimator(EstimatorParams(**calibration))
    omega = np.column_stack([record[f"omega_{w}"] for w in WHEELS]).tolist()
    pressure = np.column_stack([record[f"p_{w}"] for w in WHEELS]).tolist()
    mu = np.empty((len(record), 4))
    for k, (t, vx, mass) in enumerate(
        zip(record["time"].tolist(), record["vx"].tolist(), record["mass"].tolist(), strict=True)
    ):
        mu[k] = estimator.mu_hat
        estimator.step(t, vx, omega[k], pressure[k], mass)
    return mu


def score(runs: list, overrides: dict[str, float]) -> dict[str, tuple[float, float, int]]:
    """kind -> (mean outlier share, mean MAE, runs) with the module constants ``overrides``."""
    saved = {name: getattr(model_based, name) for name in overrides}
    try:
        for name, value in overrides.items():
            setattr(model_based, name, value)
        by_kind: dict[str, list] = {}
        for _, kind, calibration, record in tqdm(runs, desc=str(overrides or "shipped"), leave=False):
            mu = estimate(record, calibration)
            trace = RunTrace(
                record["time"],
                record["vx"],
                {w: record[f"p_{w}"] for w in WHEELS},
                {w: record[f"mu_{w}"] for w in WHEELS},
                {w: mu[:, i] for i, w in enumerate(WHEELS)},
            )
            overall = score_run(trace).overall
            if overall.samples:
                by_kind.setdefault(kind, []).append((overall.outlier_share, overall.mae))
    finally:
        for name, value in saved.items():
            setattr(model_based, name, value)
    return {
        k: (float(np.mean([o for o, _ in v])), float(np.mean([m for _, m in v])), len(v))
        for k, v in by_kind.items()
    }


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--runs", type=int, default=60, help="grid runs to draw (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the draw (default: %(default)s)")
    parser.add_argument("overrides", nargs="*", help="NAME=VALUE: a constant of model_based.py to try")
    args = parser.parse_args()
    configs = [{}]
    for text in args.overrides:
        name, _, value = text.partition("=")
        if not hasattr(model_based, name) or not value:
            parser.error(f"{text!r}: give NAME=VALUE with a constant of roadmu.estimator.model_based")
        configs.append({name: float(value)})
    runs = simulate(args.runs, args.seed)
    for config in configs:
        result = score(runs, config)
        label = ", ".join(f"{k}={v:g}" for k, v in config.items()) or "shipped constants"
        total = np.mean([share for share, _, _ in result.values()])
        print(f"{label}: mean over kinds {100 * total:.1f} % outliers")
        for kind, (share, mae, count) in sorted(result.items()):
            print(f"  {kind:8s} {count:3d} runs  outliers {100 * share:5.1f} %  MAE {mae:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
