"""Shared fixtures: FMUs are built once per test session into a private folder and tested as
built artefacts; code that loads a pythonfmu FMU runs in a fresh interpreter (see
docs/toolchain.md: such FMUs share the host's sys.modules)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def run_roadmu(*args: object, timeout: float = 600) -> subprocess.CompletedProcess:
    """``roadmu ARGS`` (``python -m roadmu.cli``) in a fresh interpreter at the repository root."""
    command = [sys.executable, "-m", "roadmu.cli", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, cwd=REPO_ROOT, timeout=timeout)


def run_evaluate(
    fmu_dir: Path, out: Path, *options: str, timeout: float = 300
) -> subprocess.CompletedProcess:
    """``roadmu evaluate OPTIONS`` in a fresh interpreter on ``fmu_dir``'s FMUs, writing into ``out``."""
    fmus = [
        "--fmu",
        str(fmu_dir / "FrictionEstimator.fmu"),
        "--vehicle-dynamics",
        str(fmu_dir / "VehicleDynamics.fmu"),
    ]
    return run_roadmu("evaluate", *options, "--out", out, *fmus, timeout=timeout)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding every FMU of the project, freshly built by ``python build.py``."""
    dest = tmp_path_factory.mktemp("fmus")
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / "build.py"), "--dest", str(dest)],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
    )
    assert result.returncode == 0, f"build.py failed:\n{result.stdout}\n{result.stderr}"
    return dest


@pytest.fixture(scope="session")
def vehicle_fmu(fmu_dir: Path) -> Path:
    return fmu_dir / "VehicleDynamics.fmu"


def run_fresh(code: str, timeout: float = 300) -> dict:
    """Run ``code`` in a new Python process and return the JSON it prints on its last line.

    The code must end by printing one JSON document (``print(json.dumps(...))``). The process then
    ends through roadmu.fmi.pythonfmu_exit (pythonfmu 0.7.0 can crash in its exit-time finaliser).
    """
    code = textwrap.dedent(code) + "\nimport sys, os\nsys.stdout.flush()\nsys.stderr.flush()\nos._exit(0)\n"
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        timeout=timeout,
    )
    assert result.returncode == 0, f"subprocess failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}"
    return json.loads(result.stdout.strip().splitlines()[-1])
