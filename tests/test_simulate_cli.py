"""``roadmu simulate`` as a user runs it: in a subprocess, writing a CSV and a PNG and printing a summary."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from roadmu.scenarios import scenario_names

REPO_ROOT = Path(__file__).resolve().parents[1]


def roadmu(*args: str, cwd: Path = REPO_ROOT) -> subprocess.CompletedProcess:
    script = shutil.which("roadmu", path=str(Path(sys.executable).parent))
    command = [script] if script else [sys.executable, "-m", "roadmu.cli"]
    return subprocess.run([*command, *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def test_simulate_writes_csv_png_and_summary(vehicle_fmu, tmp_path):
    out = tmp_path / "tmp"
    result = roadmu(
        "simulate", "asphalt_80", "--out", str(out), "--vehicle-dynamics", str(vehicle_fmu), "--no-estimator"
    )
    assert result.returncode == 0, result.stderr
    csv, png = out / "asphalt_80.csv", out / "asphalt_80.png"
    header = csv.read_text().splitlines()[0].split(",")
    assert header[0] == "time"
    assert {"p_demand", "vx", "omega_fl", "p_rr", "mu_fl", "slip_rr", "vx_true", "abs_active"} <= set(header)
    assert len(csv.read_text().splitlines()) == 1 + 7501  # header + 0..7.5 s at 1 ms
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for words in (
        "braking start",
        "stopping time",
        "stopping distance",
        "mean deceleration",
        "peak slip",
        "ABS active",
    ):
        assert words in result.stdout


def test_unknown_scenario_exits_2_listing_the_known_ones():
    result = roadmu("simulate", "asphalt_81")
    assert result.returncode == 2
    assert "asphalt_81" in result.stderr
    for name in scenario_names():
        assert name in result.stderr


def test_missing_fmu_says_to_build(tmp_path):
    result = roadmu(
        "simulate", "asphalt_80", "--vehicle-dynamics", str(tmp_path / "absent.fmu"), "--out", str(tmp_path)
    )
    assert result.returncode == 1
    assert "python build.py" in result.stderr


def test_list_shows_the_catalogue():
    result = roadmu("simulate", "--list")
    assert result.returncode == 0
    for name in scenario_names():
        assert name in result.stdout


def test_simulate_with_the_estimator(fmu_dir, vehicle_fmu, tmp_path):
    estimator = fmu_dir / "FrictionEstimator.fmu"
    if not estimator.exists():
        pytest.skip("build.py does not build FrictionEstimator.fmu yet")
    result = roadmu(
        "simulate",
        "asphalt_50",
        "--out",
        str(tmp_path),
        "--vehicle-dynamics",
        str(vehicle_fmu),
        "--estimator",
        str(estimator),
    )
    assert result.returncode == 0, result.stderr
    header = (tmp_path / "asphalt_50.csv").read_text().splitlines()[0].split(",")
    assert any(name.endswith("mu_hat_fl") for name in header)
    assert "friction estimate" in result.stdout
