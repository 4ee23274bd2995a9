"""Every C FMU is self-contained: its sources/ rebuild with the plain cc line of its readme and with
`fmpy compile`, with no -D flag, into a binary that gives the shipped binary's outputs bit for bit; it
ships buildDescription.xml, documentation/index.html, and the project's version, author and license."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from estimator_traces import braking

from roadmu.evaluation.replay import run_fmu
from roadmu.fmi.archive import write_fmu_archive
from roadmu.paths import REPO_ROOT

C_FMUS = ("VehicleDynamics", "EmptyC", "FrictionEstimatorNative", "DriverInputs")


def _files(fmu: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as archive:
        return {name: archive.read(name) for name in archive.namelist() if not name.endswith("/")}


def _readme_build_line(files: dict[str, bytes]) -> str:
    readme = files["documentation/readme.md"].decode()
    lines = [line for line in readme.splitlines() if line.startswith("cd sources && cc ")]
    assert len(lines) == 1, "the readme gives one plain cc line"
    return lines[0].removeprefix("cd sources && ")


def _trace(fmu: Path) -> np.ndarray:
    """A run that exercises the FMU: a braking for the estimator, a brake-pressure ramp for the
    vehicle, a ramp for EmptyC (every input at its start value otherwise)."""
    description = fmpy.read_model_description(str(fmu))
    inputs = [v for v in description.modelVariables if v.causality == "input"]
    if description.modelName == "FrictionEstimatorNative":
        return braking(duration=3.0).structured()
    time = np.arange(0.0, 2.0, 1e-3)
    trace = np.zeros(len(time), dtype=[("time", float)] + [(v.name, float) for v in inputs])
    trace["time"] = time
    for v in inputs:
        trace[v.name] = float(v.start or 0.0)
    if inputs:  # p_demand of the vehicle, u of EmptyC; DriverInputs has none
        trace[inputs[0].name] = np.clip(time - 0.5, 0.0, None) * 40.0
    return trace


def _outputs(fmu: Path, trace: np.ndarray) -> np.ndarray:
    if len(trace.dtype.names) == 1:  # no inputs (DriverInputs): its own default experiment
        return fmpy.simulate_fmu(str(fmu), output_interval=1e-3)
    result, _ = run_fmu(fmu, trace)
    return result


def _without_binaries(files: dict[str, bytes]) -> dict[str, bytes]:
    return {name: data for name, data in files.items() if not name.startswith("binaries/")}


@pytest.mark.parametrize("name", C_FMUS)
def test_the_readmes_cc_line_rebuilds_an_identical_binary(fmu_dir, tmp_path, name):
    shipped = fmu_dir / f"{name}.fmu"
    files = _files(shipped)
    line = _readme_build_line(files)
    assert "-D" not in line
    sources = tmp_path / "sources"
    sources.mkdir()
    for entry, data in files.items():
        if entry.startswith("sources/"):
            (sources / Path(entry).name).write_bytes(data)
    result = subprocess.run(line, shell=True, cwd=sources, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    rebuilt = _without_binaries(files)
    rebuilt[f"binaries/linux64/{name}.so"] = (sources / f"{name}.so").read_bytes()
    fmu = write_fmu_archive(tmp_path / "rebuilt" / f"{name}.fmu", rebuilt)
    trace = _trace(shipped)
    np.testing.assert_array_equal(_outputs(fmu, trace), _outputs(shipped, trace))


@pytest.mark.parametrize("name", C_FMUS)
def test_fmpy_compile_rebuilds_an_identical_binary(fmu_dir, tmp_path, name):
    shipped = fmu_dir / f"{name}.fmu"
    fmu = write_fmu_archive(tmp_path / f"{name}.fmu", _without_binaries(_files(shipped)))
    result = subprocess.run(
        [sys.executable, "-m", "fmpy", "compile", str(fmu)], capture_output=True, text=True, cwd=tmp_path
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"binaries/linux64/{name}.so" in _files(fmu)
    trace = _trace(shipped)
    np.testing.assert_array_equal(_outputs(fmu, trace), _outputs(shipped, trace))


@pytest.mark.parametrize("name", C_FMUS)
def test_build_description_lists_the_source_files(fmu_dir, name):
    files = _files(fmu_dir / f"{name}.fmu")
    model = ET.fromstring(files["modelDescription.xml"])
    build = ET.fromstring(files["sources/buildDescription.xml"])
    listed = [e.get("name") for e in build.iter("SourceFile")]
    assert listed == [e.get("name") for e in model.find("CoSimulation/SourceFiles")]
    assert all(f"sources/{n}" in files for n in listed)
    assert not list(build.iter("PreprocessorDefinition"))


@pytest.mark.parametrize("name", [*C_FMUS, "FrictionEstimator", "EmptyPython"])
def test_every_fmu_carries_the_projects_version_author_and_license(fmu_dir, name):
    with (REPO_ROOT / "pyproject.toml").open("rb") as stream:
        project = tomllib.load(stream)["project"]
    description = fmpy.read_model_description(str(fmu_dir / f"{name}.fmu"))
    assert description.version == project["version"]
    assert description.author == project["authors"][0]["name"]
    license_ = project["license"]  # a table { text = ... } or, with setuptools >= 77, a string
    assert description.license == (license_["text"] if isinstance(license_, dict) else license_)


@pytest.mark.parametrize("name", C_FMUS)
def test_documentation_index_is_the_readme_as_html(fmu_dir, name):
    files = _files(fmu_dir / f"{name}.fmu")
    page = files["documentation/index.html"].decode()
    readme = files["documentation/readme.md"].decode()
    title = readme.splitlines()[0].removeprefix("# ")
    assert f"<h1>{title}</h1>" in page and "<pre><code>" in page
    headings = re.findall(r"^## (.+)$", readme, flags=re.M)
    assert headings and all(f"<h2>{h}</h2>" in page for h in headings if "`" not in h)
