"""``roadmu regress``: the committed golden results pass on freshly built FMUs, one perturbed weight of
the shipped network fails them and is named; the tolerance tube and the settings file."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO_ROOT, run_roadmu

from roadmu.estimator.network import save_weights
from roadmu.evaluation.regression import (
    REFERENCE_DIR,
    SETTINGS_NAME,
    Settings,
    Tolerance,
    compare,
    read_reference,
    read_settings,
    write_reference,
    write_settings,
)
from roadmu.fmi.python_fmu import build_python_fmu

FMU_SRC = REPO_ROOT / "fmu_src"


def regress(*args) -> subprocess.CompletedProcess:
    return run_roadmu("regress", *args, timeout=600)


def test_the_committed_references_pass_on_freshly_built_fmus(fmu_dir):
    result = regress("--fmu-dir", fmu_dir)
    assert result.returncode == 0, (
        f"{result.stdout}\n{result.stderr}\nIf the change is deliberate: python build.py && roadmu regress --update"
    )
    assert "passed, no drift" in result.stdout


def perturbed_estimator(dest: Path, input_set: int = 6, factor: float = 1.1) -> tuple[Path, str]:
    """Build FrictionEstimator.fmu with the largest output-layer weight of one input set's shipped
    network scaled by ``factor`` (one value changed); return the FMU and which weight it was."""
    src = dest / "src"
    (src / "FrictionEstimator").mkdir(parents=True)
    for name in ("interface.toml", "FrictionEstimator.py"):
        shutil.copy(FMU_SRC / "FrictionEstimator" / name, src / "FrictionEstimator" / name)
    shutil.copytree(FMU_SRC / "estimator", src / "estimator", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(FMU_SRC / "fmi2_rules", src / "fmi2_rules", ignore=shutil.ignore_patterns("__pycache__"))
    path = src / "estimator" / "weights" / f"input_set_{input_set}.npz"
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    w4 = arrays["W4"].astype(float)  # this copy only
    index = np.unravel_index(np.argmax(np.abs(w4)), w4.shape)
    w4[index] *= factor
    arrays["W4"] = w4
    save_weights(path, arrays)
    return build_python_fmu(src / "FrictionEstimator", dest / "fmu"), f"W4{list(map(int, index))}"


def test_one_perturbed_weight_fails_and_the_drift_is_named(fmu_dir, tmp_path):
    fmu, weight = perturbed_estimator(tmp_path)
    result = regress("--fmu-dir", fmu_dir, "--fmu", fmu, "--scenarios", "asphalt_50,split_25")
    assert result.returncode == 1, f"{weight} x 1.1 went unnoticed:\n{result.stdout}\n{result.stderr}"
    drifts = [line for line in result.stdout.splitlines() if line.startswith("DRIFT")]
    assert drifts and all(" set6." in line for line in drifts), result.stdout  # sets 4 and 5 untouched
    assert any("set6.mu_hat_" in line and "first at t =" in line and "max |dev|" in line for line in drifts)
    assert "weights differ from the references' (input_set_6.npz)" in result.stdout
    assert "regress --update" in result.stdout


def test_the_tube_tolerates_float_noise_and_one_sample_of_shift_but_not_more(tmp_path):
    time = np.arange(0.0, 1.0, 0.01)
    reference = np.zeros(
        time.size, dtype=[("time", float), ("set6.mu_hat_fl", float), ("set6.braking", bool)]
    )
    reference["time"] = time
    reference["set6.mu_hat_fl"] = np.where(time < 0.5, 0.9, 0.3)
    reference["set6.braking"] = time >= 0.2
    read_back = read_reference(write_reference(tmp_path / "x_ref.csv", reference))
    assert compare("x", reference, read_back, Tolerance()) == []
    result = reference.copy()
    result["set6.mu_hat_fl"] += 0.009  # inside +/- 0.01
    result["set6.braking"] = time >= 0.21  # switches one sample late
    assert compare("x", result, read_back, Tolerance()) == []
    result["set6.mu_hat_fl"][70:] += 0.05
    result["set6.braking"] = time >= 0.23  # three samples late
    drifts = {d.variable: d for d in compare("x", result, read_back, Tolerance())}
    assert drifts["set6.mu_hat_fl"].first_time == pytest.approx(0.70)
    assert drifts["set6.mu_hat_fl"].max_deviation == pytest.approx(0.059)
    assert drifts["set6.braking"].first_time == pytest.approx(0.21) and drifts["set6.braking"].outside == 2
    shorter = compare("x", result[:-1], read_back, Tolerance())
    assert [d.variable for d in shorter] == ["time"]


def test_settings_round_trip(tmp_path):
    settings = Settings(
        scenarios=("a", "b"),
        tolerance=Tolerance(0.02, 0.0, 2),
        estimator_guid="{g}",
        vehicle_guid="{v}",
        weights_status="trained",
        weights_sha256={"input_set_6.npz": "ab"},
    )
    assert read_settings(write_settings(tmp_path / SETTINGS_NAME, settings)) == settings


def test_the_committed_settings_cover_the_catalogue():
    from roadmu.scenarios import scenario_names

    settings = read_settings(REFERENCE_DIR / SETTINGS_NAME)
    assert list(settings.scenarios) == scenario_names()
    for name in settings.scenarios:
        assert (REFERENCE_DIR / f"{name}_ref.csv").exists()
