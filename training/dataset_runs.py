"""One grid run's training rows, and the grid's runs spread over local processes or Ray (roadmu.training.dataset).

A run is co-simulated (roadmu.cosim) at the grid's step and its recorded signals go through the
estimator's own feature code (``roadmu.estimator.features.compute_features``), parameterised with
the run's data-sheet calibration; every refreshed wheel sample is one row. A worker process keeps
one loaded vehicle FMU for all the runs it is given (``_worker``).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np

from roadmu.cosim import Component, CoSimulation
from roadmu.estimator.features import FeatureParams, compute_features
from roadmu.estimator.inputs import WHEELS
from roadmu.scenarios.calibration import calibration_of
from roadmu.training.grid import Grid, load_grid

_worker: dict = {}


def init_worker(
    grid_path: str, vehicle_fmu: str, step: float, around: dict | None, signals: str | None = None
) -> None:
    """Load the grid and the vehicle FMU (``signals``: its signal map) once for this process's runs."""
    from roadmu.cosim.signal_adapter import constant_signals
    from roadmu.data.signal_map import load_signal_map

    signal_map = load_signal_map(signals) if signals else None
    _worker["grid"] = load_grid(grid_path, around)
    _worker["constants"] = constant_signals(signal_map)
    vehicle = Component(Path(vehicle_fmu), name="VehicleDynamics", signal_map=signal_map)
    _worker["cosim"] = CoSimulation([vehicle], step=step)


def run_one(name: str) -> tuple[str, dict[str, np.ndarray]]:
    """The training rows of grid run ``name``, on this process's vehicle FMU (init_worker)."""
    scenario = _worker["grid"].scenarios[name]
    result = _worker["cosim"].run(
        scenario.duration,
        {**scenario.signals, **_worker["constants"]},
        {"VehicleDynamics": scenario.parameters},
    )
    return name, run_rows(result, run_feature_params(scenario.parameters))


def run_feature_params(parameters: Mapping[str, object]) -> FeatureParams:
    """The pre-processing of a run's own car, as an estimator calibrated from its data sheet runs it
    (the nominal calibration in its VehicleDynamics ``parameters``, never the hidden errors)."""
    return FeatureParams(**calibration_of(parameters))


def run_rows(result: np.ndarray, params: FeatureParams | None = None) -> dict[str, np.ndarray]:
    """The training rows of one recorded run (a structured array with the vehicle's outputs)."""
    omega = np.column_stack([result[f"omega_{w}"] for w in WHEELS])
    pressure = np.column_stack([result[f"p_{w}"] for w in WHEELS])
    truth = np.column_stack([result[f"mu_{w}"] for w in WHEELS])
    trace = compute_features(result["time"], result["vx"], omega, pressure, result["mass"], params)
    sample, wheel = np.nonzero(trace.updated)
    onset = _onset_times(trace.time, trace.braking)
    return {
        "features": trace.features[sample, wheel].astype(np.float32),
        "mu": truth[sample, wheel].astype(np.float32),
        "wheel": wheel.astype(np.int8),
        "time_since_onset": (trace.time[sample] - onset[sample]).astype(np.float32),
    }


def _onset_times(time: np.ndarray, braking: np.ndarray) -> np.ndarray:
    """For each sample, the time the braking in progress began (NaN outside braking)."""
    starts = np.flatnonzero(braking & ~np.concatenate([[False], braking[:-1]]))
    onset = np.full(time.shape, np.nan)
    for start in starts:
        end = start + int(np.argmin(braking[start:])) if not braking[start:].all() else len(time)
        onset[start:end] = time[start]
    return onset


RAY_CHUNK = 8  # grid runs per Ray task: ~0.1 s of simulation each, so the scheduling cost stays small


def _run_chunk(chunk: tuple[str, float, list], blobs: dict[str, bytes]) -> list[tuple[str, dict]]:
    """A Ray task: the rows of a few grid runs, on this worker's instance of the vehicle FMU."""
    from roadmu.cosim.executors import blob_file, on_worker_exit

    digest, step, scenarios = chunk
    if (digest, step) not in _worker:
        _worker[(digest, step)] = CoSimulation(
            [Component(blob_file(digest, blobs), name="VehicleDynamics")], step
        )
        on_worker_exit(_worker[(digest, step)].close)
    cosim = _worker[(digest, step)]
    return [
        (
            s.name,
            run_rows(
                cosim.run(s.duration, s.signals, {"VehicleDynamics": s.parameters}),
                run_feature_params(s.parameters),
            ),
        )
        for s in scenarios
    ]


def iterate_ray(grid: Grid, vehicle_fmu: Path, jobs: int, address: str | None) -> Iterator[tuple[str, dict]]:
    """(run name, rows) of every grid run, on Ray (a local Ray, or the cluster at ``address``)."""
    from roadmu.cosim.executors import map_unordered

    data = Path(vehicle_fmu).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    # Plain dicts: the catalogue's read-only mappings do not pickle.
    scenarios = [
        replace(
            grid.scenarios[n],
            parameters=dict(grid.scenarios[n].parameters),
            signals=dict(grid.scenarios[n].signals),
        )
        for n in sorted(grid.scenarios)
    ]
    chunks = [(digest, grid.step, scenarios[i : i + RAY_CHUNK]) for i in range(0, len(scenarios), RAY_CHUNK)]
    for _, rows in map_unordered(_run_chunk, chunks, {digest: data}, "ray", jobs, address):
        yield from rows


def close_worker() -> None:
    """Close this process's co-simulation (init_worker's), as the single-process run ends."""
    _worker.pop("cosim").close()
