"""FrictionEstimatorNative.fmu gives the Python FrictionEstimator's outputs within 1e-6 at every step:
over every catalogue scenario co-simulated with the vehicle, on a trace replayed at a 10 ms step, and
with re-trained (here: random) weights, shared by the wheels or one set per wheel."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from conftest import run_fresh
from estimator_traces import braking, cycles
from native_helpers import TOLERANCE, vehicle_trace

from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from roadmu.estimator.features import FEATURE_NAMES, INPUT_SET_FEATURES
from roadmu.estimator.inputs import WHEELS
from roadmu.estimator.network import WEIGHTS_DIR, Network, layer_shapes, save_weights, weights_path
from roadmu.evaluation.replay import run_fmu
from roadmu.fmi.native_estimator import build_native_estimator
from roadmu.paths import REPO_ROOT
from roadmu.training.config import TrainConfig

NATIVE_SOURCE = REPO_ROOT / "fmu_src" / "FrictionEstimatorNative"


# Runs in a fresh process: both estimators in one CoSimulation, connected by name to the vehicle (the
# Python FMU's outputs keep their names, the native ones are prefixed "FrictionEstimatorNative.").
# ``runs`` is Python code giving (name, scenario, the estimators' parameters) triples.
BOTH_ESTIMATORS = """
import json
import numpy as np
from roadmu.cosim import Component, CoSimulation
from roadmu.estimator.calibration import CALIBRATION_NAMES
from roadmu.scenarios import load_catalogue
from roadmu.scenarios.foreign import estimator_calibration, foreign_suite

fmus = [Component({vehicle!r}, name="VehicleDynamics"), {python!r}, {native!r}]
report = {{}}
with CoSimulation(fmus, step=1e-3) as cosim:
    native = [s for s in cosim.slaves if s.name == "FrictionEstimatorNative"][0]
    outputs = [v.name for v in native.outputs]
    for name, scenario, calibration in {runs}:
        parameters = {{"VehicleDynamics": scenario.parameters, "FrictionEstimator": calibration,
                       "FrictionEstimatorNative": calibration}}
        run = cosim.run(scenario.duration, scenario.signals, parameters)
        report[name] = {{
            "difference": {{o: float(np.abs(run[o].astype(float)
                                           - run["FrictionEstimatorNative." + o].astype(float)).max())
                            for o in outputs}},
            "valid_share": float(run["mu_valid_fl"].mean()),
            "estimated": bool((run["road_class_fl"] > 0).any()),
            "lowest": float(min(run["mu_hat_" + w].min() for w in ("fl", "fr", "rl", "rr"))),
            "unconnected": cosim.unconnected_inputs,
        }}
print(json.dumps(report))
"""


def _both_estimators(fmu_dir, vehicle_fmu, runs: str) -> dict:
    """Per run: each output's largest difference between the two FMUs, and what the run estimated."""
    fmus = {
        "python": str(fmu_dir / "FrictionEstimator.fmu"),
        "native": str(fmu_dir / "FrictionEstimatorNative.fmu"),
    }
    return run_fresh(BOTH_ESTIMATORS.format(vehicle=str(vehicle_fmu), runs=runs, **fmus))


def _assert_identical(result: dict) -> None:
    for name, run in result.items():
        assert run["unconnected"] == {}, name
        worst = max(run["difference"].items(), key=lambda item: item[1])
        assert worst[1] <= TOLERANCE, f"{name}: {worst[0]} differs by {worst[1]}"
        assert run["valid_share"] > 0 and run["estimated"], f"{name} did not estimate"


def test_every_catalogue_scenario_in_one_cosimulation(fmu_dir, vehicle_fmu):
    result = _both_estimators(fmu_dir, vehicle_fmu, "((n, s, {}) for n, s in load_catalogue().items())")
    assert len(result) >= 12
    _assert_identical(result)


# Foreign dev runs, each estimator told the vehicle's own calibration: a heavy car whose front wheels
# lock at a mu jump (the friction floor's lock rule), a split road (the floor on the high side) and
# Burckhardt ice (the road memory passing the fronts' ice readings to the rear wheels).
FOREIGN_RUNS = ["suv_3400_jump_asphalt_ice_70", "estate_2000_split_asphalt_ice_50", "hatch_1300_ice_30"]


def test_foreign_runs_with_their_vehicles_calibration(fmu_dir, vehicle_fmu):
    runs = (
        f"((n, foreign_suite().scenarios[n], estimator_calibration(foreign_suite().scenarios[n], "
        f"set(CALIBRATION_NAMES))) for n in {FOREIGN_RUNS!r})"
    )
    result = _both_estimators(fmu_dir, vehicle_fmu, runs)
    assert sorted(result) == sorted(FOREIGN_RUNS)
    _assert_identical(result)
    for name, run in result.items():
        assert run["lowest"] < 0.2, f"{name}: no wheel ever read ice"  # both FMUs estimated the ice


PARAMETER_SETS = [
    {},
    {"input_set": 4, "buffer_length": 8},
    {"input_set": 5, "sample_time": 0.02, "brake_pressure_threshold": 5.0, "mu_default": 0.5},
    {
        "wheel_radius": 0.33,
        "wheel_inertia": 0.9,
        "brake_gain_front": 30.0,
        "brake_gain_rear": 14.0,
        "wheelbase": 3.0,
        "cg_to_front": 1.2,
        "cg_height": 0.6,
    },
]


def test_a_trace_replayed_at_10_ms(fmu_dir, vehicle_fmu, tmp_path):
    trace = np.concatenate(
        [vehicle_trace(vehicle_fmu, name, decimation=10) for name in ("cycles_snow", "jump_60")]
    )
    trace["time"] = np.arange(len(trace)) * 0.01
    np.save(tmp_path / "trace.npy", trace)
    result = run_fresh(
        f"""
        import json
        import numpy as np
        from roadmu.evaluation.replay import run_fmu
        trace = np.load({str(tmp_path / "trace.npy")!r})
        for index, parameters in enumerate({PARAMETER_SETS!r}):
            result, _ = run_fmu({str(fmu_dir / "FrictionEstimator.fmu")!r}, trace, parameters)
            np.save({str(tmp_path)!r} + f"/python_{{index}}.npy", result)
        print(json.dumps("done"))
        """
    )
    assert result == "done"
    for index, parameters in enumerate(PARAMETER_SETS):
        python = np.load(tmp_path / f"python_{index}.npy")
        native, _ = run_fmu(fmu_dir / "FrictionEstimatorNative.fmu", trace, parameters)
        for name in python.dtype.names:
            difference = np.abs(python[name].astype(float) - native[name].astype(float)).max()
            assert difference <= TOLERANCE, f"{parameters}: {name} differs by {difference}"
        assert native["mu_valid_fl"].mean() > 0.05 and (native["road_class_fl"] > 0).any()


# A car other than the paper's, so that every calibration parameter enters set 7's features.
CALIBRATION = {"wheel_inertia": 1.6, "brake_gain_front": 28.0, "brake_gain_rear": 13.0, "cg_height": 0.62}


def _random_weights(directory, per_wheel: bool, seed: int) -> None:
    """Weight files of the shipped format with random weights (scaled so every tanh works)."""
    rng = np.random.default_rng(seed)
    directory.mkdir(parents=True, exist_ok=True)
    k = (4,) if per_wheel else ()
    for input_set in (4, 5, 6, 7):
        n = INPUT_SET_FEATURES[input_set]
        with np.load(weights_path(min(input_set, 6), WEIGHTS_DIR)) as shipped:
            # the shipped format without its training domain (the domain's width is the input set's)
            arrays = {k: shipped[k] for k in shipped.files if not k.startswith(("domain_", "calibration_"))}
        if n > 6:  # set 7 (no shipped weights needed): the physics features' maxima of config.toml
            arrays["feature_names"] = np.array(FEATURE_NAMES)
            arrays["feature_max"] = TrainConfig.load().feature_max
            arrays["input_set"] = np.array(7)
        shapes = layer_shapes(n)
        for name, shape in shapes.items():
            arrays[name] = rng.normal(0.0, 0.8, k + shape)
        arrays["b4"] = arrays["b4"] + 0.5
        save_weights(weights_path(input_set, directory), arrays)
        assert Network.load(weights_path(input_set, directory)).per_wheel == per_wheel


@pytest.mark.parametrize("per_wheel", [False, True], ids=["shared", "per-wheel"])
def test_retrained_weights_are_regenerated_into_the_native_fmu(tmp_path, per_wheel):
    weights = tmp_path / "weights"
    _random_weights(weights, per_wheel, seed=6 + per_wheel)
    native = build_native_estimator(NATIVE_SOURCE, tmp_path / "fmu", weights_dir=weights)
    shutil.copy(native, tmp_path / "native.fmu")
    traces = [braking(decel=6.5, slip=0.07, pressure_rate=400.0, pressure_max=80.0, duration=5.0), cycles()]
    for trace in traces:
        for input_set in (4, 5, 6, 7):
            fmu, _ = run_fmu(native, trace.structured(), {"input_set": input_set, **CALIBRATION})
            # The Python estimator in this process (no FMU: the random weights are not in it).
            estimator = FrictionEstimator(
                EstimatorParams(input_set=input_set, **CALIBRATION), weights_dir=weights
            )
            mu, classes = [], []
            for k in range(len(trace.time) - 1):
                estimator.step(*trace.row(k))
                mu.append(estimator.mu_hat.copy())
                classes.append(estimator.road_class.copy())
            native_mu = np.column_stack([fmu[f"mu_hat_{w}"] for w in WHEELS])
            assert np.abs(native_mu - np.array(mu)).max() <= TOLERANCE
            np.testing.assert_array_equal(np.column_stack([fmu[f"road_class_{w}"] for w in WHEELS]), classes)
            assert np.ptp(native_mu) > 0.05  # the random network did produce varying estimates
            if per_wheel:
                assert np.ptp(native_mu[-1]) > 1e-3  # and the wheels' networks differ
