"""One case of a sweep: a scenario, the vehicle's and the estimator's parameters, a perturbation and
a communication step; its content key; and how a worker runs and scores it.

A case runs as one co-simulation of the vehicle FMU and one estimator instance, the perturbation in
the connection between them (roadmu.cosim.perturbations), and is scored by roadmu.evaluation.scoring, the code
``roadmu evaluate`` uses. The braking windows come from the vehicle's own signals (true speed-sensor
output and pressures, as the co-simulation records them), never from the perturbed inputs: the exam
is the same whatever the estimator was fed.

Workers receive the FMUs as bytes (named by their SHA-256) and each worker process writes and
extracts its own copy once per FMU content and keeps the loaded co-simulation for later cases: a
pythonfmu FMU is bound to the first extraction its process imported (it shares sys.modules), so
re-extracting it per case would leave its modules pointing at deleted files. For the same reason a
process refuses a second, different build of a pythonfmu model it already runs.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadmu.cosim.perturbations import Perturbation
from roadmu.estimator.inputs import WHEELS
from roadmu.scenarios import Scenario

CASE_FORMAT = 1  # bump when a case's metrics change meaning
VEHICLE = "VehicleDynamics"
ESTIMATOR = "estimator"

# The metrics of one case, with their units (None in a cell: undefined, see case_metrics).
METRICS = {
    "samples": "window samples, four wheels",
    "outliers_pct": "%",
    "mae": "1",
    "outliers_valid_pct": "%",
    "coverage_pct": "%",
    "time_to_band_s": "s",
    "first_in_band_s": "s",
    "correlation": "1",
    "fault_pct": "%",
}


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def roadmu_version() -> str:
    return importlib.metadata.version("roadmu")


@dataclass(frozen=True)
class Case:
    """Everything one run depends on. FMUs by the SHA-256 of their bytes; parameters by FMU name, in
    the FMUs' units; ``step`` [s] the communication step."""

    scenario: Scenario
    vehicle_fmu: str
    vehicle_parameters: Mapping[str, float | int | bool]
    estimator_fmu: str
    estimator_parameters: Mapping[str, float | int | bool]
    perturbation: Perturbation
    step: float

    def content(self) -> dict:
        """What the key hashes: the run's definition, the FMU hashes and roadmu's version."""
        signals = {n: [list(s.times), list(s.values)] for n, s in sorted(self.scenario.signals.items())}
        return {
            "format": CASE_FORMAT,
            "roadmu": roadmu_version(),
            "scenario": {"name": self.scenario.name, "duration": self.scenario.duration, "signals": signals},
            "vehicle_fmu": self.vehicle_fmu,
            "vehicle_parameters": dict(sorted(self.vehicle_parameters.items())),
            "estimator_fmu": self.estimator_fmu,
            "estimator_parameters": dict(sorted(self.estimator_parameters.items())),
            "perturbation": self.perturbation.as_dict(),
            "step": self.step,
        }

    def key(self) -> str:
        text = json.dumps(self.content(), sort_keys=True, separators=(",", ":"))
        return sha256(text.encode())[:24]


# ---------------------------------------------------------------- worker side

_simulations: dict = {}
_pythonfmu_builds: dict[str, str] = {}  # model identifier -> SHA-256 of the build this process runs


def _check_pythonfmu(path: Path, digest: str) -> None:
    import zipfile

    from fmpy import read_model_description

    with zipfile.ZipFile(path) as archive:
        if "resources/slavemodule.txt" not in archive.namelist():
            return
    model = read_model_description(str(path)).coSimulation.modelIdentifier
    known = _pythonfmu_builds.setdefault(model, digest)
    if known != digest:
        raise RuntimeError(
            f"this process already runs another build of the pythonfmu model {model} ({known[:12]}); "
            "pythonfmu FMUs share their host's modules, so one process holds one build: sweep the other "
            "build separately"
        )


def _simulation(vehicle: str, estimator: str, blobs: Mapping[str, bytes]):
    from roadmu.cosim import Component, CoSimulation
    from roadmu.cosim.executors import blob_file, on_worker_exit

    key = (vehicle, estimator)
    if key not in _simulations:
        if not _simulations:
            on_worker_exit(_close_all)
        vehicle_path, estimator_path = blob_file(vehicle, blobs), blob_file(estimator, blobs)
        _check_pythonfmu(estimator_path, estimator)
        _simulations[key] = CoSimulation(
            [Component(vehicle_path, name=VEHICLE), Component(estimator_path, name=ESTIMATOR)]
        )
    return _simulations[key]


def _close_all() -> None:
    for simulation in _simulations.values():
        simulation.close()
    _simulations.clear()


def run_case(case: Case, blobs: Mapping[str, bytes]) -> dict:
    """Simulate and score one case (in a worker process); returns its metrics (``case_metrics``)."""
    simulation = _simulation(case.vehicle_fmu, case.estimator_fmu, blobs)
    # The communication step is a plain attribute that run() reads: one loaded co-simulation
    # serves every step (a second one would extract the pythonfmu FMU twice).
    simulation.step = case.step
    record = simulation.run(
        case.scenario.duration,
        case.scenario.signals,
        {VEHICLE: dict(case.vehicle_parameters), ESTIMATOR: dict(case.estimator_parameters)},
        input_hooks={ESTIMATOR: case.perturbation},
    )
    return case_metrics(record, ESTIMATOR)


def _column(record: np.ndarray, instance: str, name: str) -> np.ndarray:
    prefixed = f"{instance}.{name}"
    return record[prefixed if prefixed in record.dtype.names else name]


def _finite(value: float | None) -> float | None:
    return None if value is None or not np.isfinite(value) else float(value)


def case_metrics(record: np.ndarray, instance: str) -> dict:
    """The paper's metrics of one recorded run, scored by roadmu.evaluation.scoring (see ``METRICS``).

    Shares in %, over every braking-window sample of the four wheels; ``outliers_valid_pct`` over
    those the estimator flags valid, ``coverage_pct`` their share. ``time_to_band_s``/
    ``first_in_band_s``: the slowest wheel (None: some wheel never settles, or nothing braked).
    ``correlation``: eq. 6 over the run's window samples of all four wheels (None for a constant
    true mu). ``fault_pct``: share of all samples with the estimator's input_fault flag set.
    """
    from roadmu.evaluation.metrics import correlation
    from roadmu.evaluation.scoring import RunTrace, score_run

    trace = RunTrace(
        time=record["time"],
        vx=record["vx"],
        pressure={w: record[f"p_{w}"] for w in WHEELS},
        truth={w: record[f"mu_{w}"] for w in WHEELS},
        estimate={w: _column(record, instance, f"mu_hat_{w}") for w in WHEELS},
        valid={w: _column(record, instance, f"mu_valid_{w}") for w in WHEELS},
    )
    score = score_run(trace)
    truth = np.concatenate([score.samples[w][0] for w in WHEELS])
    estimate = np.concatenate([score.samples[w][1] for w in WHEELS])
    samples = score.overall.samples
    names = record.dtype.names
    has_fault = "input_fault" in names or f"{instance}.input_fault" in names
    fault = _column(record, instance, "input_fault") if has_fault else None
    return {
        "samples": int(samples),
        "outliers_pct": _finite(100 * score.overall.outlier_share),
        "mae": _finite(score.overall.mae),
        "outliers_valid_pct": _finite(100 * score.valid_overall.outlier_share),
        "coverage_pct": _finite(100 * score.valid_overall.samples / samples) if samples else None,
        "time_to_band_s": score.worst_time_to_band,
        "first_in_band_s": score.worst_first_in_band,
        "correlation": _finite(correlation(truth, estimate)),
        "fault_pct": None if fault is None else float(100 * np.mean(fault.astype(bool))),
    }
