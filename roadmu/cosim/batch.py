"""Closed-loop runs of catalogue scenarios in fresh worker processes, for evaluate and regress.

Each scenario runs as ONE co-simulation of VehicleDynamics.fmu and every estimator variant
(roadmu.cosim.variants): one FrictionEstimator instance per requested input set (instances ``set4``,
``set5``, ``set6`` with the ``input_set`` parameter) and any further estimator FMUs of
``RunSetup.references`` (e.g. the model-based reference, instance ``model_based``), all connected to
the vehicle by name. The runs happen in fresh worker interpreters (``python -m roadmu.cosim.batch``), never in
the calling one: pythonfmu FMUs share their host's sys.modules (docs/toolchain.md). Each worker
loads the FMUs once and runs its share of the scenarios, split by simulated time, longest first.

A run's record keeps the vehicle signals the scoring and the plots need and every estimator output,
renamed ``<instance>.<output>`` whatever prefix the co-simulation gave it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from roadmu.cosim.variants import EstimatorVariant, estimator_column, instance_name, network_variants
from roadmu.estimator.estimator import INPUT_SETS
from roadmu.estimator.inputs import WHEELS

__all__ = ["BatchError", "RunSetup", "default_jobs", "estimator_column", "instance_name", "run_scenarios"]

VEHICLE_COLUMNS = (
    "p_demand",
    "vx",
    "vx_true",
    "x",
    "abs_active",
    *(f"{prefix}_{w}" for prefix in ("omega", "p", "mu", "slip") for w in WHEELS),
)
VEHICLE_INSTANCE = "VehicleDynamics"


@dataclass(frozen=True)
class RunSetup:
    """What the runs need: the FMUs, the input sets, the communication ``step`` [s], the
    ``decimation`` of the record (every n-th communication point) and further estimator variants
    run beside the network's (``references``)."""

    vehicle_fmu: Path
    estimator_fmu: Path
    input_sets: tuple[int, ...] = INPUT_SETS
    step: float = 1e-3
    decimation: int = 1
    suite: str = "catalogue"  # roadmu.scenarios.suites: where the run names come from
    vehicle_signals: Path | None = None  # signal map of a foreign vehicle FMU (roadmu.cosim.signal_adapter)
    references: tuple[EstimatorVariant, ...] = ()

    @property
    def estimators(self) -> tuple[EstimatorVariant, ...]:
        """Every estimator instance of a run: the network per input set, then the references."""
        return (*network_variants(self.estimator_fmu, self.input_sets), *self.references)


def _partition(durations: dict[str, float], jobs: int) -> list[list[str]]:
    """Longest run first onto the least-loaded worker."""
    loads = [0.0] * jobs
    parts: list[list[str]] = [[] for _ in range(jobs)]
    for name in sorted(durations, key=lambda n: -durations[n]):
        k = loads.index(min(loads))
        parts[k].append(name)
        loads[k] += durations[name]
    return [p for p in parts if p]


def _trim(result: np.ndarray, cosim) -> np.ndarray:
    names = result.dtype.names
    columns = {"time": "time", **{c: c for c in VEHICLE_COLUMNS if c in names}}
    for slave in cosim.slaves[1:]:
        for output in slave.output_names():
            prefixed = f"{slave.name}.{output}"
            columns[prefixed] = prefixed if prefixed in names else output
    trimmed = np.empty(len(result), dtype=[(new, result.dtype[old]) for new, old in columns.items()])
    for new, old in columns.items():
        trimmed[new] = result[old]
    return trimmed


def _worker(spec: dict, out_dir: Path) -> None:
    """Run ``spec["names"]``, save each record as ``out_dir/<name>.npy`` and print its name."""
    from fmpy import read_model_description

    from roadmu.cosim.master import CoSimulation
    from roadmu.cosim.signal_adapter import constant_signals
    from roadmu.cosim.slave import Component
    from roadmu.data.signal_map import load_signal_map
    from roadmu.scenarios.foreign import estimator_calibration
    from roadmu.scenarios.suites import suite_scenario

    estimator_parameters = {}  # instance -> its FMU's parameter names
    for e in spec["estimators"]:
        description = read_model_description(e["fmu"])
        estimator_parameters[e["instance"]] = {
            v.name for v in description.modelVariables if v.causality == "parameter"
        }
    signal_map = load_signal_map(spec["vehicle_signals"]) if spec.get("vehicle_signals") else None
    components = [Component(Path(spec["vehicle_fmu"]), name=VEHICLE_INSTANCE, signal_map=signal_map)]
    components += [
        Component(Path(e["fmu"]), name=e["instance"], parameters=e["parameters"]) for e in spec["estimators"]
    ]
    with CoSimulation(components, step=spec["step"], decimation=spec["decimation"]) as cosim:
        for name in spec["names"]:
            scenario = suite_scenario(spec["suite"], name)
            # every estimator instance is told the vehicle's data-sheet calibration, where it has it
            parameters = {VEHICLE_INSTANCE: scenario.parameters}
            parameters.update(
                {
                    instance: estimator_calibration(scenario, names)
                    for instance, names in estimator_parameters.items()
                }
            )
            signals = {**scenario.signals, **constant_signals(signal_map)}
            result = cosim.run(scenario.duration, signals, parameters)
            np.save(out_dir / f"{name}.npy", _trim(result, cosim), allow_pickle=False)
            print(name, flush=True)


def default_jobs() -> int:
    """Worker processes to use: two, or one on a single-core machine."""
    return max(1, min(2, os.cpu_count() or 1))


def run_scenarios(
    setup: RunSetup, names: Sequence[str], jobs: int | None = None, progress: bool = True
) -> dict[str, np.ndarray]:
    """Run the scenarios ``names`` of ``setup.suite``; return name -> record, in the order of ``names``.

    ``jobs`` worker processes (default: ``default_jobs()``), each a fresh ``python -m roadmu.cosim.batch``;
    ``progress`` shows a tqdm bar of simulated seconds on stderr. A failing worker raises
    ``BatchError`` quoting its error output (e.g. the FMU log of an FMI error).
    """
    from roadmu.scenarios.suites import suite_scenario

    for fmu in (setup.vehicle_fmu, *(e.fmu for e in setup.estimators)):
        if not Path(fmu).exists():
            raise FileNotFoundError(f"{fmu} not found; build the FMUs with: python build.py")
    durations = {name: suite_scenario(setup.suite, name).duration for name in names}
    parts = _partition(durations, max(1, min(jobs or default_jobs(), len(names))))
    with tempfile.TemporaryDirectory(prefix="roadmu-batch-") as tmp:
        workers = [
            subprocess.Popen(
                [sys.executable, "-m", "roadmu.cosim.batch", json.dumps(_worker_spec(setup, part)), tmp],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            for part in parts
        ]
        errors = _follow(workers, durations, progress)
        if errors:
            raise BatchError("a co-simulation worker failed:\n" + "\n".join(errors))
        return {name: np.load(Path(tmp) / f"{name}.npy", allow_pickle=False) for name in names}


def _worker_spec(setup: RunSetup, names: list[str]) -> dict:
    """What one worker runs (``_worker``'s argument), as plain JSON data."""
    return {
        "vehicle_fmu": str(Path(setup.vehicle_fmu).resolve()),
        "estimators": [
            {"instance": e.instance, "fmu": str(Path(e.fmu).resolve()), "parameters": dict(e.parameters)}
            for e in setup.estimators
        ],
        "step": setup.step,
        "decimation": setup.decimation,
        "suite": setup.suite,
        "vehicle_signals": str(setup.vehicle_signals) if setup.vehicle_signals else None,
        "names": names,
    }


def _follow(workers: list[subprocess.Popen], durations: dict[str, float], progress: bool) -> list[str]:
    """Wait for every worker, advancing one tqdm bar of simulated seconds [s] by each run a worker
    reports done; return the error output of every worker that failed."""
    bar = tqdm(
        total=sum(durations.values()),
        unit="s",
        desc="co-simulating",
        disable=not progress,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s simulated [{elapsed}]",
    )
    lock = threading.Lock()
    errors: list[str] = []

    def follow(worker: subprocess.Popen) -> None:
        # the error output is read as it comes: the estimators' warnings of a long run list can fill
        # the pipe (64 kB), and a worker blocked on it would never finish its stdout
        stderr: list[str] = []
        drain = threading.Thread(target=lambda: stderr.append(worker.stderr.read()))
        drain.start()
        for line in worker.stdout:
            with lock:
                bar.update(durations.get(line.strip(), 0.0))
        drain.join()
        if worker.wait() != 0:
            errors.append("".join(stderr).strip()[-6000:] or f"worker exited with {worker.returncode}")

    threads = [threading.Thread(target=follow, args=(w,)) for w in workers]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    bar.close()
    return errors


class BatchError(RuntimeError):
    """A worker process failed; the message quotes its error output."""


if __name__ == "__main__":
    from roadmu.fmi import pythonfmu_exit

    _worker(json.loads(sys.argv[1]), Path(sys.argv[2]))
    pythonfmu_exit.finish(0)
