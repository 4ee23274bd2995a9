"""The package as a user installs it: a wheel built from the repository's files, installed into a fresh
venv, run from an unrelated folder, building its FMUs on first use into a private cache folder.

The venv borrows the running interpreter's site-packages for the heavy dependencies (numpy, fmpy,
pythonfmu, ...) through a .pth file listing them, so the test is fast and needs no network; the wheel
goes in with ``--no-deps --no-index``. A .pth file rather than ``--system-site-packages``: that would
give the base interpreter's packages, not those of the venv the tests run in (CI installs the
dependencies into a venv); and the listed folders are not site folders, so an editable roadmu
installed there (its own .pth finder) stays inactive and the wheel's copy is the one imported. The test proves the package data is complete: the commands run
from the installed copy (not the checkout: the test checks where ``roadmu`` is imported from) and
compile every FMU they need from the sources inside the wheel.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def _repository_copy(dest: Path) -> Path:
    """The repository's files (tracked and new, not ignored) copied to ``dest``: a clean build tree
    without stale build/ or egg-info folders."""
    listed = (
        subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=REPO_ROOT,
            capture_output=True,
            check=True,
        )
        .stdout.decode()
        .split("\0")
    )
    for name in filter(None, listed):
        source = REPO_ROOT / name
        if source.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)
    return dest


def _can_build_here() -> bool:
    """True if this interpreter has what pyproject.toml's build-system asks for (setuptools >= 64, wheel)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return int(version("setuptools").split(".")[0]) >= 64 and bool(version("wheel"))
    except PackageNotFoundError:
        return False


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("package")
    source = _repository_copy(root / "source")
    wheels = root / "wheels"
    # Offline with this interpreter's setuptools when it can build (a venv that sees the base site-packages);
    # else pip's isolated build, which fetches setuptools (a CI venv without the wheel package).
    isolation = [] if _can_build_here() else ["--use-pep517"]
    no_isolation = ["--no-build-isolation"] if not isolation else []
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            *no_isolation,
            *isolation,
            "-q",
            "-w",
            str(wheels),
            str(source),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("roadmu-*.whl")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    (site_packages,) = venv.glob("lib/python*/site-packages")
    borrowed = [p for p in sys.path if p.endswith("site-packages") and Path(p).is_dir()]
    (site_packages / "borrowed_dependencies.pth").write_text("\n".join(borrowed) + "\n")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(python),
            "install",
            "-q",
            "--no-deps",
            "--no-index",
            str(wheel),
        ],
        check=True,
        capture_output=True,
    )
    work = root / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["ROADMU_CACHE_DIR"] = str(root / "cache")
    return {
        "wheel": wheel,
        "python": python,
        "roadmu": venv / "bin" / "roadmu",
        "cwd": work,
        "env": env,
        "root": root,
    }


def _run(installed: dict, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(installed["roadmu"]), *args],
        capture_output=True,
        text=True,
        cwd=installed["cwd"],
        env=installed["env"],
        timeout=300,
    )


def test_wheel_is_pure_and_holds_the_fmu_sources(installed):
    assert installed["wheel"].name.endswith("-py3-none-any.whl")
    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    for path in (
        "roadmu/sources/vehicle_fmus/VehicleDynamics/interface.toml",
        "roadmu/sources/fmu_src/FrictionEstimator/FrictionEstimator.py",
        "roadmu/sources/fmu_src/estimator/weights/input_set_6.npz",
        "roadmu/scenarios/catalogue.toml",
        "roadmu/training/grid.toml",
        "roadmu/fmi/c_runtime/fmi2_cosim.c",
        "roadmu/cosim/c_stepper.c",
        "roadmu/examples/signal_map.toml",
    ):
        assert path in names, path


def test_installed_copy_is_the_one_imported(installed):
    result = subprocess.run(
        [
            str(installed["python"]),
            "-c",
            "import roadmu.paths as p; print(p.PACKAGE_DIR); print(p.IN_CHECKOUT)",
        ],
        capture_output=True,
        text=True,
        cwd=installed["cwd"],
        env=installed["env"],
        check=True,
    )
    package_dir, in_checkout = result.stdout.split()
    assert Path(package_dir).is_relative_to(installed["root"] / "venv") and in_checkout == "False"


def test_version_and_scenarios(installed):
    assert _run(installed, "--version").stdout.strip() == "roadmu 0.1.0"
    result = _run(installed, "scenarios")
    assert result.returncode == 0, result.stderr
    assert result.stdout.split()[0] == "asphalt_50"


def test_simulate_and_replay_build_their_fmus_on_first_use(installed):
    result = _run(installed, "simulate", "asphalt_50", "--out", "out")
    assert result.returncode == 0, result.stderr
    assert (
        "building VehicleDynamics.fmu" in result.stderr and "building FrictionEstimator.fmu" in result.stderr
    )
    # The co-simulation's C step loop was compiled on first use into the user cache folder.
    assert list((installed["root"] / "cache" / "cosim_stepper").glob("cosim_stepper-*.so"))
    trace = installed["cwd"] / "out" / "asphalt_50.csv"
    assert (installed["cwd"] / "out" / "asphalt_50.png").exists()
    replayed = _run(installed, "replay", str(trace), "--out", "estimates.csv")
    assert replayed.returncode == 0, replayed.stderr
    assert "building" not in replayed.stderr  # the cached FMU is reused
    simulated = np.genfromtxt(trace, delimiter=",", names=True)
    estimates = np.genfromtxt(installed["cwd"] / "estimates.csv", delimiter=",", names=True)
    # The replay of the simulated drive gives the co-simulation's own estimates (row k after row k).
    np.testing.assert_allclose(estimates["mu_hat_fl"], simulated["mu_hat_fl"][1:], atol=1e-6)
