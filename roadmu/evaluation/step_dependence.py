"""How much the estimate depends on the communication step, open loop and closed loop.

    python -m roadmu.evaluation.step_dependence [--scenario asphalt_80 split_25 ...]

Open loop: the in-process estimator (the same code as both estimator FMUs, which agree within 1e-6)
replayed over a recorded vehicle run at step patterns. The vehicle FMU's outputs are recorded at
0.5 ms, so every pattern starts its steps on recorded samples, as a master holding the vehicle's
latest outputs does; the vehicle's sensor noise lives on a 1 ms time grid (its readme), so these are
the samples a vehicle stepped with the pattern shows too. Closed loop: the vehicle and the native
estimator FMU co-simulated at constant steps (both FMUs step with it). For each pattern it prints the
largest |mu_hat - mu_hat of the 1 ms run| and the share of compared samples beyond 0.05, outside the
first 0.3 s after each braking onset, on the noisy catalogue run, on the same run without sensor
noise (open loop), and, as the yardstick of what noise alone does, the 1 ms run with another noise
seed.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roadmu.cosim import simulate_scenario
from roadmu.estimator.estimator import FrictionEstimator
from roadmu.estimator.inputs import WHEELS
from roadmu.paths import FMU_DIR, VEHICLE_FMU
from roadmu.scenarios import get_scenario

INPUT_NAMES = ("vx", *(f"omega_{w}" for w in WHEELS), *(f"p_{w}" for w in WHEELS), "mass")
OUTPUTS = [f"{kind}_{w}" for kind in ("mu_hat", "mu_valid", "road_class") for w in WHEELS] + [
    "braking",
    "input_fault_code",
]
RECORD_STEP = 5e-4  # s
BAND = 0.05  # the judged |mu_hat - mu_hat(1 ms)|
ONSET_WINDOW = 0.3  # s after each braking onset left out of the comparison
PATTERNS = {
    "0.5 ms": [5e-4],
    "3 ms": [3e-3],
    "7 ms": [7e-3],
    "10 ms": [1e-2],
    "16 ms": [1.6e-2],
    "20 ms": [2e-2],
    "1/7/3/0.5 ms": [1e-3, 7e-3, 3e-3, 5e-4],
}
CLOSED_LOOP_STEPS = {"0.5 ms": 5e-4, "2 ms": 2e-3, "5 ms": 5e-3, "7 ms": 7e-3, "10 ms": 1e-2}
NO_NOISE = {"noise_vx": 0.0, "noise_omega": 0.0, "noise_p": 0.0}
NATIVE_ESTIMATOR_FMU = FMU_DIR / "FrictionEstimatorNative.fmu"


def record(vehicle_fmu: str | Path, scenario: str, **parameters) -> np.ndarray:
    """The estimator's inputs from the vehicle FMU over catalogue ``scenario`` at 0.5 ms steps."""
    run = get_scenario(scenario)
    run = dataclasses.replace(run, parameters={**run.parameters, **parameters})
    result = simulate_scenario(run, vehicle_fmu, step=RECORD_STEP)
    trace = np.zeros(len(result), dtype=[("time", float)] + [(n, float) for n in INPUT_NAMES])
    trace["time"] = np.arange(len(result)) * RECORD_STEP
    for name in INPUT_NAMES:
        trace[name] = result[name]
    return trace


def step_starts(trace: np.ndarray, pattern: Sequence[float]) -> np.ndarray:
    """The rows of ``trace`` at which a master stepping with ``pattern`` [s] (repeated) starts its steps."""
    ticks = [round(h / RECORD_STEP) for h in pattern]
    rows, k, i = [0], 0, 0
    while k + ticks[i % len(ticks)] < len(trace):
        k += ticks[i % len(ticks)]
        i += 1
        rows.append(k)
    return trace[rows]


def run_estimator(trace: np.ndarray) -> np.ndarray:
    """The estimator stepped at ``trace``'s times, as roadmu.evaluation.replay.run_fmu steps an FMU: outputs
    after each step, at the step's end time."""
    estimator = FrictionEstimator()
    rows = []
    for k in range(len(trace) - 1):
        t, h = float(trace["time"][k]), float(trace["time"][k + 1] - trace["time"][k])
        u = [float(trace[n][k]) for n in INPUT_NAMES]
        estimator.advance(t, h, u[0], u[1:5], u[5:9], u[9])
        rows.append(
            [
                *estimator.mu_hat,
                *estimator.valid,
                *estimator.road_class,
                estimator.extractor.braking,
                estimator.fault_code,
            ]
        )
    result = np.zeros(len(rows), dtype=[("time", float)] + [(n, float) for n in OUTPUTS])
    result["time"] = trace["time"][1:]
    for j, name in enumerate(OUTPUTS):
        result[name] = [row[j] for row in rows]
    return result


def outside_onsets(trace: np.ndarray, times: np.ndarray) -> np.ndarray:
    """True for the ``times`` [s] not within ONSET_WINDOW after a braking onset of ``trace``."""
    braking = np.max([trace[f"p_{w}"] for w in WHEELS], axis=0) >= 2.0
    onsets = trace["time"][1:][braking[1:] & ~braking[:-1]]
    keep = np.ones(len(times), dtype=bool)
    for onset in onsets:
        keep &= ~((times >= onset) & (times < onset + ONSET_WINDOW))
    return keep


def departure(result: np.ndarray, reference: np.ndarray, trace: np.ndarray) -> tuple[float, float]:
    """(max |mu_hat - reference mu_hat|, share of values beyond BAND) at the common times outside
    the onset windows of ``trace``."""
    common, ours, theirs = np.intersect1d(
        np.round(result["time"], 9), np.round(reference["time"], 9), return_indices=True
    )
    keep = outside_onsets(trace, common)
    gaps = np.concatenate(
        [np.abs(result[f"mu_hat_{w}"][ours][keep] - reference[f"mu_hat_{w}"][theirs][keep]) for w in WHEELS]
    )
    return float(gaps.max()), float((gaps > BAND).mean())


def closed_loop(vehicle_fmu: str | Path, estimator_fmu: str | Path, scenario: str, step: float) -> np.ndarray:
    """The co-simulation of catalogue ``scenario``, vehicle and estimator stepping at ``step`` [s]."""
    return simulate_scenario(get_scenario(scenario), vehicle_fmu, [estimator_fmu], step=step)


def study(
    vehicle_fmu: str | Path, scenario: str, estimator_fmu: str | Path = NATIVE_ESTIMATOR_FMU
) -> list[tuple[str, str, str, float, float]]:
    """Rows (loop, signals, pattern, max departure, share beyond BAND) for one scenario."""
    noise_seed = int(get_scenario(scenario).parameters.get("noise_seed", 0))
    rows = []
    for signals, parameters in (("noisy", {}), ("noise-free", NO_NOISE)):
        trace = record(vehicle_fmu, scenario, **parameters)
        reference = run_estimator(step_starts(trace, [1e-3]))
        for label, pattern in PATTERNS.items():
            result = run_estimator(step_starts(trace, pattern))
            rows.append(("open", signals, label, *departure(result, reference, trace)))
        if signals == "noisy":
            other = record(vehicle_fmu, scenario, noise_seed=noise_seed + 1000)
            result = run_estimator(step_starts(other, [1e-3]))
            rows.append(("open", "noisy", "1 ms, other noise seed", *departure(result, reference, trace)))
    reference = closed_loop(vehicle_fmu, estimator_fmu, scenario, 1e-3)
    for label, step in CLOSED_LOOP_STEPS.items():
        result = closed_loop(vehicle_fmu, estimator_fmu, scenario, step)
        rows.append(("closed", "noisy", label, *departure(result, reference, reference)))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", nargs="+", default=["asphalt_80", "split_25"])
    parser.add_argument("--vehicle-dynamics", type=Path, default=VEHICLE_FMU)
    args = parser.parse_args(argv)
    if not args.vehicle_dynamics.is_file():
        parser.error(f"{args.vehicle_dynamics} does not exist: run python build.py first")
    if not NATIVE_ESTIMATOR_FMU.is_file():
        parser.error(f"{NATIVE_ESTIMATOR_FMU} does not exist: run python build.py first")
    print("| scenario | loop | signals | steps | max |mu_hat - 1 ms| | share > 0.05 |")
    print("| --- | --- | --- | --- | --- | --- |")
    for scenario in args.scenario:
        for loop, signals, label, largest, share in study(args.vehicle_dynamics, scenario):
            print(f"| {scenario} | {loop} | {signals} | {label} | {largest:.3f} | {share:.1%} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
