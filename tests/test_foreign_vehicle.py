"""Bring your own vehicle FMU: ForeignCar.fmu, built here around VehicleDynamics.fmu, speaks km/h, rpm
and MPa under other names (BrakeDemand, InitSpeed, RoadMuLeft, VehSpd, WhlSpd_FL, BrkPrs_FL, ...).
Driven through a signal map it gives the same co-simulation as VehicleDynamics itself, and a map
that disagrees with its declared units is refused."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO_ROOT, run_fresh, run_roadmu

from roadmu.estimator.inputs import WHEELS
from roadmu.fmi.python_fmu import build_python_fmu

HERE = Path(__file__).resolve().parent
RPM = 60 / (2 * math.pi)
# VehicleDynamics name -> (ForeignCar name, unit, scale: foreign = inner * scale)
RENAMED = {
    "p_demand": ("BrakeDemand", "MPa", 0.1),
    "v0": ("InitSpeed", "km/h", 3.6),
    "mu_left": ("RoadMuLeft", "1", 1.0),
    "mu_right": ("RoadMuRight", "1", 1.0),
    "vx": ("VehSpd", "km/h", 3.6),
    "mass": ("VehMass", "kg", 1.0),
    **{f"omega_{w}": (f"WhlSpd_{w.upper()}", "rpm", RPM) for w in WHEELS},
    **{f"p_{w}": (f"BrkPrs_{w.upper()}", "MPa", 0.1) for w in WHEELS},
    **{f"mu_{w}": (f"Mu_{w.upper()}", "1", 1.0) for w in WHEELS},
}


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def signal_map_text(units: dict[str, str] | None = None) -> str:
    units = units or {}
    lines = ["[signals]"]
    for signal, (name, unit, _) in RENAMED.items():
        unit = units.get(signal, unit)
        lines.append(f'{signal} = {{ name = "{name}"' + (f', unit = "{unit}" }}' if unit != "1" else " }"))
    return "\n".join(lines) + "\n"


def build_foreign_car(vehicle_fmu: Path, dest: Path) -> Path:
    """ForeignCar.fmu: the VehicleDynamics interface with RENAMED's names, units and start values."""
    source = tomllib.loads((REPO_ROOT / "vehicle_fmus" / "VehicleDynamics" / "interface.toml").read_text())
    model_dir = dest / "ForeignCar"
    (model_dir / "adapter").mkdir(parents=True)
    shutil.copy(HERE / "foreign_vehicle" / "ForeignCar.py", model_dir / "ForeignCar.py")
    shutil.copy(vehicle_fmu, model_dir / "adapter" / "VehicleDynamics.fmu")
    adapter, lines = {}, []
    lines += [
        "[model]",
        'name = "ForeignCar"',
        'description = "VehicleDynamics behind other names and units (tests)"',
    ]
    lines += [f"{k} = {_toml(v)}" for k, v in source["model"].items() if k not in ("name", "description")]
    lines += ['python_packages = { adapter = "adapter" }', ""]
    for variable in source["variable"]:
        name, unit, scale = RENAMED.get(variable["name"], (variable["name"], variable.get("unit"), 1.0))
        adapter[name] = [variable["name"], scale]
        entry = {k: v for k, v in variable.items() if k not in ("min", "max")}
        entry["name"] = name
        if unit is not None and variable.get("type", "Real") == "Real":
            entry["unit"] = unit
        if "start" in entry and variable.get("type", "Real") == "Real":
            entry["start"] = float(entry["start"]) * scale
        lines.append("[[variable]]")
        lines += [f"{k} = {_toml(v)}" for k, v in entry.items()]
        lines.append("")
    (model_dir / "interface.toml").write_text("\n".join(lines))
    (model_dir / "adapter" / "adapter.json").write_text(json.dumps(adapter))
    return build_python_fmu(model_dir, dest / "fmus")


@pytest.fixture(scope="module")
def foreign(fmu_dir, tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("foreign")
    fmu = build_foreign_car(fmu_dir / "VehicleDynamics.fmu", folder)
    (folder / "foreign.toml").write_text(signal_map_text())
    return {"fmu": fmu, "map": folder / "foreign.toml", "folder": folder}


COSIM = """
import json
import numpy as np
from pathlib import Path
from roadmu.cosim import Component, CoSimulation
from roadmu.scenarios import get_scenario
from roadmu.data.signal_map import load_signal_map
signal_map = load_signal_map({map!r}) if {map!r} else None
vehicle = Component(Path({vehicle!r}), name="VehicleDynamics", signal_map=signal_map)
estimator = Component(Path({estimator!r}))
scenario = get_scenario({scenario!r})
with CoSimulation([vehicle, estimator], step=1e-3) as cosim:
    result = cosim.run(scenario.duration, scenario.signals, {{"VehicleDynamics": scenario.parameters}})
names = ["time", "vx", "omega_fl", "p_rr", "mass", "mu_fl", "mu_rr",
         "mu_hat_fl", "mu_hat_rr", "mu_valid_fl", "slip_fl"]
print(json.dumps({{n: np.asarray(result[n], float).tolist() for n in names}}))
"""


@pytest.mark.parametrize("scenario", ["asphalt_50", "split_25"])
def test_foreign_car_gives_the_same_cosimulation(foreign, fmu_dir, scenario):
    estimator = str(fmu_dir / "FrictionEstimator.fmu")
    ours = run_fresh(
        COSIM.format(
            map="", vehicle=str(fmu_dir / "VehicleDynamics.fmu"), estimator=estimator, scenario=scenario
        )
    )
    theirs = run_fresh(
        COSIM.format(
            map=str(foreign["map"]), vehicle=str(foreign["fmu"]), estimator=estimator, scenario=scenario
        )
    )
    assert np.ptp(ours["vx"]) > 5 and np.mean(ours["mu_valid_fl"]) > 0.05  # a real braking run
    for name, values in ours.items():
        np.testing.assert_allclose(theirs[name], values, rtol=1e-9, atol=1e-9, err_msg=name)


def test_map_against_the_declared_units_is_refused(foreign, fmu_dir):
    bad = foreign["folder"] / "bad.toml"
    bad.write_text(signal_map_text({"vx": "m/s"}))
    code = f"""
import json
from pathlib import Path
from roadmu.cosim import Component, CoSimulation
from roadmu.data.signal_map import SignalMapError, load_signal_map
try:
    CoSimulation([Component(Path({str(foreign["fmu"])!r}), signal_map=load_signal_map({str(bad)!r}))])
    print(json.dumps("accepted"))
except SignalMapError as error:
    # A refused FMU leaves nothing loaded: its library is not mapped into this process.
    loaded = [line for line in open("/proc/self/maps") if "ForeignCar" in line]
    print(json.dumps({{"error": str(error), "loaded": loaded}}))
"""
    refused = run_fresh(code)
    message = refused["error"]
    assert "signal vx" in message and "'m/s'" in message and "'km/h'" in message
    assert refused["loaded"] == []


def roadmu(*args) -> subprocess.CompletedProcess:
    return run_roadmu(*args, timeout=600)


def test_simulate_cli_with_the_foreign_car(foreign, fmu_dir, tmp_path):
    estimator = fmu_dir / "FrictionEstimator.fmu"
    common = ("simulate", "snow_45", "--estimator", estimator, "--step", "0.002")
    ours = roadmu(*common, "--vehicle-dynamics", fmu_dir / "VehicleDynamics.fmu", "--out", tmp_path / "ours")
    theirs = roadmu(
        *common, "--vehicle-fmu", foreign["fmu"], "--signals", foreign["map"], "--out", tmp_path / "theirs"
    )
    assert ours.returncode == 0, ours.stderr
    assert theirs.returncode == 0, theirs.stderr
    a = np.genfromtxt(tmp_path / "ours" / "snow_45.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "theirs" / "snow_45.csv", delimiter=",", names=True)
    for name in ("vx", "omega_fl", "p_fl", "mu_hat_fl", "mu_hat_rr"):
        np.testing.assert_allclose(b[name], a[name], rtol=1e-7, err_msg=name)  # the CSV prints 9 digits
    assert "--signals" in roadmu("simulate", "snow_45", "--vehicle-fmu", foreign["fmu"]).stderr


def test_dataset_and_evaluate_with_the_foreign_car(foreign, fmu_dir, tmp_path):
    from training_support import write_grid

    grid = write_grid(tmp_path)
    vehicle = ("--vehicle-dynamics", fmu_dir / "VehicleDynamics.fmu")
    byo = ("--vehicle-fmu", foreign["fmu"], "--signals", foreign["map"])
    for name, options in (("ours", vehicle), ("theirs", byo)):
        result = roadmu(
            "dataset", "--grid", grid, "--jobs", 1, "--no-progress", "--cache-dir", tmp_path / name, *options
        )
        assert result.returncode == 0, result.stderr
    ours, theirs = (np.load(next((tmp_path / n).glob("dataset-*.npz"))) for n in ("ours", "theirs"))
    np.testing.assert_allclose(theirs["features"], ours["features"], rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(theirs["mu"], ours["mu"])
    scores = {}
    for name, options in (("ours", vehicle), ("theirs", byo)):
        out = tmp_path / f"report-{name}"
        result = roadmu(
            "evaluate",
            "--scenarios",
            "ice_30",
            "--input-set",
            6,
            "--jobs",
            1,
            "--out",
            out,
            "--fmu",
            fmu_dir / "FrictionEstimator.fmu",
            *options,
        )
        assert result.returncode == 0, result.stderr
        scores[name] = (out / "outliers_6-input.csv").read_text()
    assert scores["theirs"] == scores["ours"]
