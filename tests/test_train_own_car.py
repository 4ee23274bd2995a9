"""Retraining for one's own car, the steps a user takes: ``roadmu train --vehicle my_car.toml --out
DIR`` (misuse exits 2 with a one-line reason) and ``python build.py --weights DIR``, whose estimator
FMUs then carry exactly DIR's weights."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile

import numpy as np
from conftest import REPO_ROOT
from estimator_traces import braking
from test_simulate_cli import roadmu

from roadmu.estimator.calibration import CALIBRATION_NAMES, PAPER_CAR
from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from roadmu.estimator.inputs import WHEELS
from roadmu.estimator.network import WEIGHTS_DIR, save_weights, weights_path
from roadmu.evaluation.replay import run_fmu
from roadmu.training.fleet import read_vehicle_file
from roadmu.training.grid import load_grid

MY_CAR = "vehicle_mass = 1250.0\nwheel_radius = 0.30\nbrake_gain_front = 14.0\nbrake_gain_rear = 6.0\n"


def test_the_fleet_is_drawn_around_my_car(tmp_path):
    car = tmp_path / "my_car.toml"
    car.write_text(MY_CAR)
    grid = load_grid(around=read_vehicle_file(car))
    masses = [float(s.parameters["vehicle_mass"]) for s in grid.scenarios.values()]
    assert 1250.0 * 0.8 <= min(masses) and max(masses) <= 1250.0 * 1.2  # around my car, not 900-3500 kg
    radii = {v.calibration["wheel_radius"] for v in grid.vehicles.values()}
    assert min(radii) < 0.30 < max(radii) and max(radii) < PAPER_CAR["wheel_radius"]


def test_train_for_my_car_writes_weights_whose_domain_is_around_it(tmp_path, vehicle_fmu):
    from training_support import write_fleet_grid

    car = tmp_path / "my_car.toml"
    car.write_text(MY_CAR)
    out = tmp_path / "my_weights"
    result = roadmu(
        *("train", "--vehicle", str(car), "--grid", str(write_fleet_grid(tmp_path))),
        *("--vehicle-dynamics", str(vehicle_fmu), "--cache-dir", str(tmp_path / "cache")),
        *("--input-set", "7", "--epochs", "1", "--out", str(out), "--no-progress", "--no-foreign"),
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"python build.py --weights {out}" in result.stdout
    with np.load(weights_path(7, out)) as weights:
        low, high = weights["calibration_min"], weights["calibration_max"]
    radius = CALIBRATION_NAMES.index("wheel_radius")
    # around my 0.30 m wheels, not the paper car's
    assert 0.27 < low[radius] <= high[radius] < PAPER_CAR["wheel_radius"]


def test_misuse_exits_2_with_a_reason(tmp_path):
    car = tmp_path / "my_car.toml"
    car.write_text(MY_CAR)
    result = roadmu("train", "--vehicle", str(car), "--no-progress")
    assert result.returncode == 2 and "--vehicle needs --out DIR" in result.stdout
    car.write_text(MY_CAR + "mu_left = 0.3\n")
    result = roadmu("train", "--vehicle", str(car), "--out", str(tmp_path / "w"), "--no-progress")
    assert result.returncode == 2 and "mu_left is set per run by the training grid" in result.stdout


def test_build_packs_the_given_weights_into_both_estimators(tmp_path):
    weights = tmp_path / "weights"
    shutil.copytree(WEIGHTS_DIR, weights)
    with np.load(weights_path(6, weights)) as data:
        arrays = {name: data[name] for name in data.files}
    arrays["b4"] = arrays["b4"] - 0.3  # a visibly different network
    expected = save_weights(weights_path(6, weights), arrays)
    dest = tmp_path / "fmus"
    command = [
        sys.executable,
        "build.py",
        "FrictionEstimator",
        "FrictionEstimatorNative",
        "--weights",
        str(weights),
        "--dest",
        str(dest),
    ]
    result = subprocess.run(command, cwd=REPO_ROOT, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    with zipfile.ZipFile(dest / "FrictionEstimator.fmu") as archive:
        assert archive.read("resources/roadmu_estimator/weights/input_set_6.npz") == expected
    trace = braking(decel=6.0, slip=0.05, duration=3.0)
    native, _ = run_fmu(dest / "FrictionEstimatorNative.fmu", trace.structured(), {"input_set": 6})
    estimator = FrictionEstimator(EstimatorParams(input_set=6), weights_dir=weights)
    for k in range(len(trace.time) - 1):
        estimator.step(*trace.row(k))
    np.testing.assert_allclose([native[f"mu_hat_{w}"][-1] for w in WHEELS], estimator.mu_hat, atol=1e-6)
    shipped = FrictionEstimator(EstimatorParams(input_set=6))
    for k in range(len(trace.time) - 1):
        shipped.step(*trace.row(k))
    assert np.abs(shipped.mu_hat - estimator.mu_hat).max() > 0.05  # the FMU runs the given weights


def test_build_refuses_a_folder_without_weights(tmp_path):
    result = subprocess.run(
        [sys.executable, "build.py", "--weights", str(tmp_path)],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2 and "no input_set_<n>.npz weight files" in result.stderr
