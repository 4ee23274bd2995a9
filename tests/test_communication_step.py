"""Any communication step: the estimator holds a step's inputs and samples every grid point inside it,
so 1 and 10 ms steps sample exactly as before, other steps and mixed patterns stay close to the 1 ms
run on clean signals, Python and C agree at every step pattern, and a step longer than sample_time is
warned about once. With the catalogue's sensor noise: steps on the 10 ms sample grid give the 1 ms run,
open loop exactly and closed loop (vehicle and estimator stepping together) but for a few samples; steps
off the grid do not stay within 0.05 (a strict xfail says why).

Inputs: the vehicle FMU's outputs recorded at 0.5 ms, so every step pattern below starts its steps on
recorded samples (a master holding the vehicle's latest outputs; the vehicle's noise lives on a 1 ms
time grid, so a vehicle stepped with the pattern shows the same samples).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import run_fresh
from native_helpers import TOLERANCE

from roadmu.estimator.estimator import FrictionEstimator, long_step_warning
from roadmu.evaluation.replay import run_fmu
from roadmu.evaluation.step_dependence import (
    BAND,
    CLOSED_LOOP_STEPS,
    INPUT_NAMES,
    NO_NOISE,
    OUTPUTS,
    PATTERNS,
    WHEELS,
    closed_loop,
    departure,
    record,
    run_estimator,
    step_starts,
)

run_python = run_estimator


@pytest.fixture(scope="module")
def traces(vehicle_fmu):
    return {
        "noisy split_25": record(vehicle_fmu, "split_25"),
        "noise-free asphalt_80": record(vehicle_fmu, "asphalt_80", **NO_NOISE),
    }


@pytest.fixture(scope="module")
def clean_reference(traces):
    """The 1 ms run on the noise-free trace."""
    return run_python(step_starts(traces["noise-free asphalt_80"], [1e-3]))


def largest_departure(trace: np.ndarray, pattern: list[float], reference: np.ndarray) -> float:
    return departure(run_python(step_starts(trace, pattern)), reference, trace)[0]


@pytest.mark.parametrize("pattern", ["0.5 ms", "3 ms", "7 ms", "20 ms", "1/7/3/0.5 ms"])
def test_the_estimate_does_not_depend_on_the_step_on_clean_signals(traces, clean_reference, pattern):
    assert largest_departure(traces["noise-free asphalt_80"], PATTERNS[pattern], clean_reference) <= BAND


@pytest.fixture(scope="module")
def noisy_reference(traces):
    """The 1 ms run on the noisy split_25 trace."""
    return run_python(step_starts(traces["noisy split_25"], [1e-3]))


@pytest.mark.parametrize("pattern", ["0.5 ms", "10 ms"])
def test_steps_on_the_sample_grid_give_the_1_ms_run_exactly_with_noise(traces, noisy_reference, pattern):
    trace = traces["noisy split_25"]
    assert departure(run_python(step_starts(trace, PATTERNS[pattern])), noisy_reference, trace) == (0.0, 0.0)


@pytest.mark.xfail(
    strict=True,
    reason="white sensor noise: a 7 ms step samples the 10 ms grid with inputs of other times, hence other "
    "noise samples; a 1 ms run with another noise seed departs by more (split_25, `python -m "
    "roadmu.evaluation.step_dependence`: 0.25 at 7 ms, 0.43 for the other seed)",
)
def test_a_step_off_the_sample_grid_stays_within_the_band_with_noise(traces, noisy_reference):
    assert largest_departure(traces["noisy split_25"], PATTERNS["7 ms"], noisy_reference) <= BAND


@pytest.fixture(scope="module")
def closed_reference(vehicle_fmu, fmu_dir):
    return closed_loop(vehicle_fmu, fmu_dir / "FrictionEstimatorNative.fmu", "split_25", 1e-3)


@pytest.mark.parametrize("label", ["0.5 ms", "2 ms", "5 ms", "10 ms"])
def test_closed_loop_steps_on_the_sample_grid_stay_with_the_1_ms_run_with_noise(
    vehicle_fmu, fmu_dir, closed_reference, label
):
    # Both FMUs step at the step: the vehicle's noise at each grid point is the 1 ms run's (1 ms noise
    # grid) and the estimator samples at the grid points, so what differs is the vehicle's sampling
    # of the driver inputs: physically another run, so the share of samples beyond 0.05 is the
    # measure, not the largest departure. Measured on split_25 with the class-target set 7: share
    # 0.07 % at 0.5 ms (largest 0.056, one braking sample), 0.5-0.9 % at 2, 5 and 10 ms (with the
    # previous squared-error network 0-0.8 %, largest 0.03 at 0.5 ms); before the noise was put on the
    # time grid, 27-51 % of the samples were beyond it.
    result = closed_loop(
        vehicle_fmu, fmu_dir / "FrictionEstimatorNative.fmu", "split_25", CLOSED_LOOP_STEPS[label]
    )
    _, share = departure(result, closed_reference, closed_reference)
    assert share <= (0.002 if label == "0.5 ms" else 0.02)


@pytest.mark.parametrize("step", [1e-3, 1e-2])
def test_one_and_ten_ms_steps_sample_exactly_as_the_per_sample_path(traces, step):
    # step() per row is what compute_features (training) and the golden references ran before.
    trace = step_starts(traces["noisy split_25"], [step])
    estimator = FrictionEstimator()
    mu = []
    for k in range(len(trace) - 1):
        u = [float(trace[n][k]) for n in INPUT_NAMES]
        estimator.step(float(trace["time"][k]), u[0], u[1:5], u[5:9], u[9])
        mu.append(estimator.mu_hat.copy())
    result = run_python(trace)
    np.testing.assert_array_equal(np.column_stack([result[f"mu_hat_{w}"] for w in WHEELS]), np.array(mu))


@pytest.mark.parametrize("pattern", ["7 ms", "20 ms", "1/7/3/0.5 ms"])
def test_native_fmu_gives_the_python_estimates_at_any_step(fmu_dir, traces, pattern):
    trace = step_starts(traces["noisy split_25"], PATTERNS[pattern])
    native, _ = run_fmu(fmu_dir / "FrictionEstimatorNative.fmu", trace)
    python = run_python(trace)
    for name in OUTPUTS:
        assert np.abs(native[name].astype(float) - python[name]).max() <= TOLERANCE, name


def test_python_fmu_gives_the_native_estimates_at_a_mixed_step(fmu_dir, traces, tmp_path):
    trace = step_starts(traces["noisy split_25"], PATTERNS["1/7/3/0.5 ms"])
    np.save(tmp_path / "trace.npy", trace)
    data = run_fresh(f"""
        import json
        import numpy as np
        from roadmu.evaluation.replay import run_fmu
        result, messages = run_fmu({str(fmu_dir / "FrictionEstimator.fmu")!r}, np.load({str(tmp_path / "trace.npy")!r}))
        print(json.dumps({{n: result[n].astype(float).tolist() for n in {OUTPUTS!r}}}))
    """)
    native, _ = run_fmu(fmu_dir / "FrictionEstimatorNative.fmu", trace)
    for name in OUTPUTS:
        assert np.abs(native[name].astype(float) - np.array(data[name])).max() <= TOLERANCE, name


@pytest.mark.parametrize("name", ["FrictionEstimatorNative", "FrictionEstimator"])
def test_a_step_longer_than_sample_time_is_warned_about_once(fmu_dir, traces, tmp_path, name):
    np.save(tmp_path / "long.npy", step_starts(traces["noise-free asphalt_80"], [2e-2])[:50])
    np.save(tmp_path / "short.npy", step_starts(traces["noise-free asphalt_80"], [1e-2])[:100])
    data = run_fresh(f"""
        import json
        import numpy as np
        from roadmu.evaluation.replay import run_fmu
        found = {{}}
        for kind in ("long", "short"):
            _, messages = run_fmu({str(fmu_dir / f"{name}.fmu")!r}, np.load({str(tmp_path)!r} + f"/{{kind}}.npy"))
            found[kind] = [[m.status, m.message] for m in messages if "communication step" in m.message]
        print(json.dumps(found))
    """)
    expected = long_step_warning(0.02, 0.01)
    assert data == {"long": [[1, expected]], "short": []}
    assert expected.startswith("communication step 20 ms is longer than sample_time 10 ms")
