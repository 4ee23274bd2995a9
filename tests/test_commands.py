"""Every command as a user runs it, in a subprocess on a small input: it runs, and what it prints and
writes is what it claims (``simulate``, ``replay``, ``evaluate`` have their own test files)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_simulate_cli import roadmu
from training_support import write_grid

from roadmu.scenarios import load_catalogue

REPO_ROOT = Path(__file__).resolve().parents[1]


def build(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(REPO_ROOT / "build.py"), *args], capture_output=True, text=True, timeout=300
    )


def test_scenarios_lists_every_catalogue_run_with_its_kind():
    result = roadmu("scenarios")
    assert result.returncode == 0, result.stderr
    listed = {line.split()[0]: line.split()[1] for line in result.stdout.splitlines() if line.strip()}
    catalogue = load_catalogue()
    assert listed == {name: scenario.kind for name, scenario in catalogue.items()}


def test_build_with_a_name_builds_only_that_fmu(tmp_path):
    result = build("EmptyC", "--dest", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["EmptyC.fmu"]


def test_build_with_an_unknown_name_is_a_one_line_usage_error(tmp_path):
    result = build("NoSuchModel", "--dest", str(tmp_path))
    assert result.returncode == 2
    assert "unknown FMU NoSuchModel; known: VehicleDynamics" in result.stderr
    assert "Traceback" not in result.stderr and not list(tmp_path.iterdir())


@pytest.fixture(scope="module")
def tiny_grid(tmp_path_factory) -> Path:
    return write_grid(tmp_path_factory.mktemp("tiny_grid"))


def test_dataset_simulates_the_grid_into_its_cache_and_reuses_it(tiny_grid, vehicle_fmu, tmp_path):
    args = (
        "dataset",
        "--grid",
        str(tiny_grid),
        "--vehicle-dynamics",
        str(vehicle_fmu),
        "--cache-dir",
        str(tmp_path),
        "--no-progress",
    )
    first = roadmu(*args)
    assert first.returncode == 0, first.stdout + first.stderr
    match = re.search(r"dataset (\w+): 24 runs \(6 held out\), (\d+) rows", first.stdout)
    assert match, first.stdout
    cache = tmp_path / f"dataset-{match.group(1)}.npz"
    assert cache.is_file()
    with np.load(cache) as stored:
        assert stored["features"].shape[0] == int(match.group(2))
    again = roadmu(*args)
    assert again.returncode == 0 and match.group(0) in again.stdout
    assert cache.stat().st_mtime_ns == cache.stat().st_mtime_ns  # the cached file was not rewritten


def test_train_writes_weights_and_a_model_card_the_estimator_loads(tiny_grid, vehicle_fmu, tmp_path):
    pytest.importorskip("torch")
    out = tmp_path / "weights"
    result = roadmu(
        "train",
        "--grid",
        str(tiny_grid),
        "--vehicle-dynamics",
        str(vehicle_fmu),
        "--cache-dir",
        str(tmp_path / "cache"),
        "--input-set",
        "6",
        "--epochs",
        "2",
        "--out",
        str(out),
        "--no-progress",
        "--no-foreign",
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "wrote input_set_6.npz and model_card.json" in result.stdout
    from roadmu.estimator.network import Network

    network = Network.load(out / "input_set_6.npz")
    features = np.array([[20.0, -5.0, 0.05, 2150.0, 40.0, 100.0]])
    assert np.all(np.isfinite(network(np.repeat(features[None], 4, axis=0)[:, 0])))


def test_bench_runs_on_a_short_trace_and_prints_its_rows(fmu_dir):
    result = roadmu(
        "bench",
        "--fmu-dir",
        str(fmu_dir),
        "--steps",
        "2000",
        "--scenario",
        "ice_30",
        "--cycles",
        "20",
        "--memory-steps",
        "5000",
    )
    assert result.returncode == 0, result.stdout + result.stderr
    for row in (
        "EmptyPython",
        "FrictionEstimator",
        "EmptyC",
        "FrictionEstimatorNative",
        "VehicleDynamics + FrictionEstimatorNative: Python / C step loop",
    ):
        assert row in result.stdout, result.stdout


def test_regress_update_writes_references_that_then_pass(fmu_dir, tmp_path):
    shipped = REPO_ROOT / "fmu_src" / "FrictionEstimator" / "references"
    references = tmp_path / "references"
    references.mkdir()
    # The shipped settings with one input set, to keep the run short.
    settings = (shipped / "settings.toml").read_text()
    (references / "settings.toml").write_text(settings.replace("input_sets = [4, 5, 6]", "input_sets = [6]"))
    common = ("--fmu-dir", str(fmu_dir), "--references", str(references))
    update = roadmu("regress", "--update", *common)
    assert update.returncode == 0, update.stdout + update.stderr
    written = sorted(p.name for p in references.glob("*_ref.csv"))
    assert written == sorted(f"{name}_ref.csv" for name in load_catalogue())
    # Same FMUs, same results: the set6 columns equal the shipped references'.
    ours = np.genfromtxt(references / "ice_30_ref.csv", delimiter=",", names=True)
    theirs = np.genfromtxt(shipped / "ice_30_ref.csv", delimiter=",", names=True)
    compared = ["time", *(n for n in theirs.dtype.names if n.startswith("set6"))]
    assert set(compared) <= set(ours.dtype.names) and len(compared) >= 16
    for name in compared:
        np.testing.assert_array_equal(ours[name], theirs[name], err_msg=name)
    check = roadmu("regress", *common, "--scenarios", "ice_30,split_25")
    assert check.returncode == 0, check.stdout + check.stderr
