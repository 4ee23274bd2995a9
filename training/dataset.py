"""``roadmu dataset``: the training samples, from the grid's runs of VehicleDynamics.fmu.

Each grid run (training/grid.py) is co-simulated with fmpy (roadmu.cosim) at the estimator's sample
period, and its recorded signals go through the estimator's own feature code
(``roadmu.estimator.features.compute_features``, the single source of truth), parameterised with the
run's vehicle's data-sheet calibration as a calibrated estimator would be (never the hidden radius or
mass errors). Every sample at which a wheel's features are refreshed (braking, inside the window of
eq. 1-4) is one training row (the runs: roadmu.training.dataset_runs).

Runs are spread over local processes, or over Ray (``executor="ray"``: a local Ray or a cluster at
``address``; see roadmu.cosim.executors), with a progress bar, and the result is cached on disk under a key
that hashes the grid file, the vehicle FMU's sources and the estimator's source: change any of them
and the dataset is rebuilt. A cache entry is an ``.npz`` plus a manifest with its SHA-256; an entry whose
hash does not match (a corrupted or partial write) is reported and rebuilt, never used.
"""

from __future__ import annotations

import hashlib
import json
import logging
import multiprocessing
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from roadmu.estimator import features as feature_code
from roadmu.estimator.features import FEATURE_NAMES
from roadmu.fmi.archive import behaviour_digest
from roadmu.paths import DATASET_CACHE_DIR, VEHICLE_FMU
from roadmu.scenarios.calibration import CALIBRATION_NAMES
from roadmu.training.dataset_runs import (
    close_worker,
    init_worker,
    iterate_ray,
    run_feature_params,
    run_one,
    run_rows,
)
from roadmu.training.grid import GRID_PATH, Grid, load_grid

__all__ = [
    "CACHE_DIR",
    "Dataset",
    "DatasetError",
    "build_dataset",
    "cache_key",
    "get_dataset",
    "load_cached",
    "run_feature_params",
    "run_rows",
    "store",
]

log = logging.getLogger(__name__)

CACHE_DIR = DATASET_CACHE_DIR
# Bump when the arrays below change meaning (2: per-run vehicle and calibration; 3: features computed
# with that calibration instead of the paper car's).
FORMAT_VERSION = 3
ESTIMATOR_SOURCE_DIR = Path(feature_code.__file__).resolve().parent
# The modules compute_features runs (features.py and what it imports; a test keeps this list complete).
FEATURE_MODULES = ("features.py", "calibration.py", "inputs.py", "physics.py", "free_rolling.py", "state.py")


class DatasetError(RuntimeError):
    """The dataset cannot be built (bad grid, missing FMU, a run that failed)."""


@dataclass(frozen=True)
class Dataset:
    """Training rows: one per wheel and refreshed sample.

    features [n, 6] in the units of features.FEATURE_NAMES; mu [n] true road mu under the wheel;
    run [n] index into run_names; wheel [n] 0..3 (fl, fr, rl, rr); time_since_onset [n] s.
    run_names/run_kinds [runs]; validation [runs] True for held-out runs; run_vehicles [runs] the
    fleet vehicle each run drives; calibration [runs, len(calibration_names)] its data-sheet
    calibration (roadmu.scenarios.calibration: nominal values as the estimator is told them, never the hidden
    radius or mass errors), in the units of VehicleDynamics' parameters of those names.
    """

    features: np.ndarray
    mu: np.ndarray
    run: np.ndarray
    wheel: np.ndarray
    time_since_onset: np.ndarray
    run_names: np.ndarray
    run_kinds: np.ndarray
    validation: np.ndarray
    run_vehicles: np.ndarray
    calibration: np.ndarray
    calibration_names: np.ndarray
    key: str

    def rows(self, validation: bool) -> np.ndarray:
        """Boolean mask of the rows of the validation (True) or training (False) runs."""
        return self.validation[self.run] == validation

    def save(self, path: Path) -> None:
        arrays = {name: getattr(self, name) for name in _ARRAY_FIELDS}
        np.savez(path, **arrays)


_ARRAY_FIELDS = (
    "features",
    "mu",
    "run",
    "wheel",
    "time_since_onset",
    "run_names",
    "run_kinds",
    "validation",
    "run_vehicles",
    "calibration",
    "calibration_names",
)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def cache_key(grid: Grid, vehicle_fmu: Path, signals: Path | None = None) -> str:
    """Hash of everything the dataset depends on: grid, vehicle FMU (and its signal map), feature
    code, format. The vehicle FMU counts by its sources and modelDescription, not its bytes
    (roadmu.fmi.archive.behaviour_digest): binaries for other platforms or from another compiler
    version leave the key as it is."""
    digest = hashlib.sha256()
    digest.update(f"format {FORMAT_VERSION}\n".encode())
    digest.update(hashlib.sha256(grid.source).digest())
    digest.update(behaviour_digest(Path(vehicle_fmu)))
    if signals is not None:
        digest.update(b"signal map\0" + Path(signals).read_bytes())
    for name in FEATURE_MODULES:
        source = ESTIMATOR_SOURCE_DIR / name
        digest.update(name.encode())
        digest.update(hashlib.sha256(source.read_bytes()).digest())
    return digest.hexdigest()[:20]


def _iterate_runs(
    grid: Grid,
    grid_path: Path,
    vehicle_fmu: Path,
    jobs: int,
    around: dict | None,
    executor: str = "local",
    address: str | None = None,
    signals: Path | None = None,
) -> Iterator[tuple[str, dict]]:
    if executor == "ray":
        from roadmu.cosim.executors import ExecutorError, TaskError

        if signals is not None:
            raise DatasetError(
                "a foreign vehicle FMU with a signal map runs on local processes only (--executor local)"
            )
        try:
            yield from iterate_ray(grid, vehicle_fmu, jobs, address)
        except (ExecutorError, TaskError) as error:
            raise DatasetError(str(error)) from None
        return
    names = sorted(grid.scenarios)
    args = (str(grid_path), str(vehicle_fmu), grid.step, around, str(signals) if signals else None)
    if jobs <= 1:
        init_worker(*args)
        try:
            yield from map(run_one, names)
        finally:
            close_worker()
        return
    context = multiprocessing.get_context("spawn")
    with context.Pool(jobs, initializer=init_worker, initargs=args) as pool:
        yield from pool.imap_unordered(run_one, names, chunksize=4)


def build_dataset(
    grid_path: Path,
    vehicle_fmu: Path,
    jobs: int,
    progress: bool = True,
    around: dict | None = None,
    executor: str = "local",
    address: str | None = None,
    signals: Path | None = None,
) -> Dataset:
    """Simulate every grid run and collect its rows (no cache), on ``jobs`` local processes or Ray;
    ``around``: see grid.load_grid; ``signals``: the signal map of a foreign vehicle FMU
    (roadmu.cosim.signal_adapter)."""
    grid = load_grid(grid_path, around)
    if not Path(vehicle_fmu).exists():
        raise DatasetError(f"vehicle FMU not found: {vehicle_fmu} (run `python build.py`)")
    validation_names = grid.validation_names()
    names = sorted(grid.scenarios)
    index = {name: i for i, name in enumerate(names)}
    parts: list[tuple[int, dict]] = []
    runs = _iterate_runs(grid, Path(grid_path), Path(vehicle_fmu), jobs, around, executor, address, signals)
    for name, rows in tqdm(runs, total=len(names), desc="dataset runs", unit="run", disable=not progress):
        parts.append((index[name], rows))
    parts.sort(key=lambda part: part[0])
    empty = [names[i] for i, rows in parts if rows["mu"].size == 0]
    if len(empty) == len(names):
        raise DatasetError("no run of the grid produced a single braking sample")
    if empty:
        log.warning("%d grid runs produced no braking samples, e.g. %s", len(empty), ", ".join(empty[:3]))
    concat = {key: np.concatenate([rows[key] for _, rows in parts]) for key in parts[0][1]}
    run = np.concatenate([np.full(rows["mu"].size, i, dtype=np.int32) for i, rows in parts])
    return Dataset(
        features=concat["features"],
        mu=concat["mu"],
        run=run,
        wheel=concat["wheel"],
        time_since_onset=concat["time_since_onset"],
        run_names=np.array(names),
        run_kinds=np.array([grid.scenarios[n].kind for n in names]),
        validation=np.array([n in validation_names for n in names]),
        run_vehicles=np.array([grid.vehicles[n].name for n in names]),
        calibration=np.array([[grid.vehicles[n].calibration[c] for c in CALIBRATION_NAMES] for n in names]),
        calibration_names=np.array(list(CALIBRATION_NAMES)),
        key=cache_key(grid, Path(vehicle_fmu), signals),
    )


# ---------------------------------------------------------------- cache


def _paths(key: str, cache_dir: Path) -> tuple[Path, Path]:
    return cache_dir / f"dataset-{key}.npz", cache_dir / f"dataset-{key}.json"


def load_cached(key: str, cache_dir: Path = CACHE_DIR) -> Dataset | None:
    """The cached dataset of ``key``; None if absent. A corrupted entry is reported and deleted."""
    data_path, manifest_path = _paths(key, cache_dir)
    if not data_path.exists() and not manifest_path.exists():
        return None
    problem = None
    try:
        manifest = json.loads(manifest_path.read_text())
        if manifest.get("key") != key or manifest.get("format") != FORMAT_VERSION:
            problem = "its manifest belongs to another dataset"
        elif manifest.get("sha256") != _sha256(data_path):
            problem = "its data file does not match the SHA-256 in its manifest (corrupted or partial)"
        else:
            with np.load(data_path, allow_pickle=False) as arrays:
                dataset = Dataset(**{name: arrays[name] for name in _ARRAY_FIELDS}, key=key)
            if dataset.features.shape != (manifest["rows"], len(FEATURE_NAMES)):
                problem = "its row count differs from its manifest"
            else:
                return dataset
    except (OSError, ValueError, KeyError) as error:
        problem = f"it cannot be read ({error})"
    log.warning("cached dataset %s is unusable: %s; rebuilding it", data_path.name, problem)
    for path in (data_path, manifest_path):
        path.unlink(missing_ok=True)
    return None


def store(dataset: Dataset, cache_dir: Path = CACHE_DIR) -> Path:
    """Write the dataset atomically (temporary file, then rename) with its manifest."""
    cache_dir.mkdir(parents=True, exist_ok=True)
    data_path, manifest_path = _paths(dataset.key, cache_dir)
    with tempfile.NamedTemporaryFile(dir=cache_dir, suffix=".npz", delete=False) as handle:
        temporary = Path(handle.name)
    try:
        dataset.save(temporary)
        manifest = {
            "key": dataset.key,
            "format": FORMAT_VERSION,
            "sha256": _sha256(temporary),
            "rows": int(dataset.features.shape[0]),
            "runs": int(dataset.run_names.size),
        }
        os.replace(temporary, data_path)
    finally:
        temporary.unlink(missing_ok=True)
    manifest_path.write_text(json.dumps(manifest, indent=1) + "\n")
    return data_path


def get_dataset(
    grid_path: Path = GRID_PATH,
    vehicle_fmu: Path = VEHICLE_FMU,
    jobs: int | None = None,
    cache_dir: Path = CACHE_DIR,
    progress: bool = True,
    around: dict | None = None,
    executor: str = "local",
    address: str | None = None,
    signals: Path | None = None,
    rebuild: bool = False,
) -> Dataset:
    """The dataset of this grid, FMU (and signal map) and feature code: from the cache, or built and
    cached (always built, and the cache entry replaced, with ``rebuild``).

    ``around``: VehicleDynamics parameters of a car to draw the grid's fleet around (grid.load_grid).
    ``signals``: the signal map of a foreign vehicle FMU (roadmu.cosim.signal_adapter).
    """
    if not Path(vehicle_fmu).exists():
        raise DatasetError(f"vehicle FMU not found: {vehicle_fmu} (run `python build.py`)")
    grid = load_grid(grid_path, around)
    key = cache_key(grid, Path(vehicle_fmu), signals)
    cached = None if rebuild else load_cached(key, cache_dir)
    if cached is not None:
        log.info("dataset %s from the cache (%d rows)", key, cached.features.shape[0])
        # The split is the grid's decision, not the simulation's: take it from the grid as it is now.
        held_out = grid.validation_names()
        return replace(cached, validation=np.array([str(name) in held_out for name in cached.run_names]))
    dataset = build_dataset(
        grid_path, vehicle_fmu, jobs or os.cpu_count() or 1, progress, around, executor, address, signals
    )
    store(dataset, cache_dir)
    return dataset
