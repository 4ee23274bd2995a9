"""``roadmu ssp``: a scenario as an SSP 1.0 archive (DriverInputs -> VehicleDynamics ->
FrictionEstimatorNative) that libcosim loads and runs to roadmu's own co-simulation results, and the
DriverInputs FMU that plays the driver inputs as numpy.interp does."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from roadmu import cli
from roadmu.cosim import simulate_scenario
from roadmu.cosim.ssp import NAMESPACES, driver_parameters, write_ssp
from roadmu.fmi import fmi_logging
from roadmu.fmi.libcosim_runner import run_ssp
from roadmu.scenarios.catalogue import SIGNALS, get_scenario

SCENARIO = "split_25"  # 4 s of ABS braking on split friction: ramps, ABS cycling, four estimates
# libcosim's communication points are integer nanoseconds turned into seconds (k*1e6/1e9, correctly
# rounded), roadmu's are k*0.001 in double: on a ramp the driver input then differs in its last bits
# (measured: 2.4e-13 bar at most) and the coupled outputs by at most 6.2e-14 (p_fl, bar).
TOLERANCE = 1e-12
NS = {"ssd": NAMESPACES["ssd"], "ssv": NAMESPACES["ssv"], "ssc": NAMESPACES["ssc"]}


@pytest.fixture(scope="module")
def archive(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp") / f"{SCENARIO}.ssp"
    command = [
        sys.executable,
        "-m",
        "roadmu.cli",
        "ssp",
        SCENARIO,
        "--out",
        str(out),
        "--fmu-dir",
        str(fmu_dir),
    ]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return out


def test_the_driver_fmu_is_valid(fmu_dir):
    assert validate_fmu(str(fmu_dir / "DriverInputs.fmu")) == []


def test_the_archive_couples_three_fmus_by_name_with_the_scenarios_parameters(archive, fmu_dir):
    scenario = get_scenario(SCENARIO)
    with zipfile.ZipFile(archive) as ssp:
        names = set(ssp.namelist())
        ssd = ET.fromstring(ssp.read("SystemStructure.ssd"))
        vehicle_set = ET.fromstring(ssp.read("resources/VehicleDynamics.ssv"))
        assert ssp.read("resources/VehicleDynamics.fmu") == (fmu_dir / "VehicleDynamics.fmu").read_bytes()
    assert {
        "resources/DriverInputs.fmu",
        "resources/FrictionEstimatorNative.fmu",
        "resources/DriverInputs.ssv",
    } <= names
    components = [c.get("name") for c in ssd.iterfind(".//ssd:Component", NS)]
    assert components == ["DriverInputs", "VehicleDynamics", "FrictionEstimatorNative"]
    connections = {
        (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
        for c in ssd.iterfind(".//ssd:Connection", NS)
    }
    estimator_inputs = (
        "vx",
        "omega_fl",
        "omega_fr",
        "omega_rl",
        "omega_rr",
        "p_fl",
        "p_fr",
        "p_rl",
        "p_rr",
        "mass",
    )
    assert connections == {("DriverInputs", s, "VehicleDynamics", s) for s in SIGNALS} | {
        ("VehicleDynamics", n, "FrictionEstimatorNative", n) for n in estimator_inputs
    }
    written = {}
    for parameter in vehicle_set.iterfind(".//ssv:Parameter", NS):
        (typed,) = list(parameter)
        written[parameter.get("name")] = typed.get("value")
    expected = {
        k: ("true" if v else "false")
        if isinstance(v, bool)
        else str(v)
        if isinstance(v, int)
        else repr(float(v))
        for k, v in scenario.parameters.items()
    }
    assert written == expected
    step = ssd.find(".//{http://opensimulationplatform.com/SSP/OSPAnnotations}FixedStepAlgorithm")
    assert float(step.get("baseStepSize")) == 1e-3
    assert float(ssd.find("ssd:DefaultExperiment", NS).get("stopTime")) == scenario.duration


def test_writing_twice_gives_the_same_bytes(fmu_dir, tmp_path):
    scenario = get_scenario(SCENARIO)
    first = write_ssp(scenario, tmp_path / "a.ssp", fmu_dir)
    second = write_ssp(scenario, tmp_path / "b.ssp", fmu_dir)
    assert first.read_bytes() == second.read_bytes()


def test_libcosim_runs_the_archive_to_roadmus_own_cosimulation(archive, fmu_dir):
    scenario = get_scenario(SCENARIO)
    reference = simulate_scenario(
        scenario, fmu_dir / "VehicleDynamics.fmu", [fmu_dir / "FrictionEstimatorNative.fmu"]
    )
    outputs = {
        instance: [
            o.variable.name for o in fmpy.read_model_description(str(fmu_dir / f"{instance}.fmu")).outputs
        ]
        for instance in ("VehicleDynamics", "FrictionEstimatorNative")
    }
    result = run_ssp(archive, scenario.duration, 1e-3, outputs)
    np.testing.assert_allclose(result["time"], reference["time"][1:], rtol=0, atol=1e-12)
    assert np.ptp(reference["mu_hat_fl"]) > 0.1 and np.ptp(reference["p_fl"]) > 10  # a working, braking run
    for instance, names in outputs.items():
        for name in names:
            ours, theirs = result[f"{instance}.{name}"], reference[name][1:]
            if theirs.dtype.kind == "f":
                np.testing.assert_allclose(ours, theirs, rtol=TOLERANCE, atol=TOLERANCE, err_msg=name)
            else:
                np.testing.assert_array_equal(ours.astype(theirs.dtype), theirs, err_msg=name)


def _driver(fmu_dir, tmp_path, parameters):
    path = fmu_dir / "DriverInputs.fmu"
    description = fmpy.read_model_description(str(path))
    refs = {v.name: v for v in description.modelVariables}
    slave = FMU2Slave(
        guid=description.guid,
        unzipDirectory=fmpy.extract(str(path), str(tmp_path / "driver")),
        modelIdentifier="DriverInputs",
        instanceName="driver",
    )
    slave.instantiate(callbacks=fmi_logging.callbacks())
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in parameters.items():
        setter = slave.setInteger if refs[name].type == "Integer" else slave.setReal
        setter([refs[name].valueReference], [value])
    return slave, refs


def test_the_driver_plays_breakpoints_exactly_as_numpy_interp(fmu_dir, tmp_path):
    times, values = [0.0, 0.3, 0.3, 0.71, 1.0], [0.0, 0.0, 40.0, 120.5, 80.0]  # a step at 0.3 s
    parameters = {"p_demand_n": len(times), "steer_n": 1, "steer_v_1": -0.1}
    parameters.update({f"p_demand_t_{k}": t for k, t in enumerate(times, 1)})
    parameters.update({f"p_demand_v_{k}": v for k, v in enumerate(values, 1)})
    slave, refs = _driver(fmu_dir, tmp_path, parameters)
    slave.exitInitializationMode()
    step, got = 7e-3, []
    grid = np.arange(200) * step
    for t in grid:
        slave.doStep(t, step)
        got.append(slave.getReal([refs[n].valueReference for n in ("p_demand", "throttle", "steer")]))
    got = np.array(got)
    ends = grid + step
    np.testing.assert_array_equal(got[:, 0], np.interp(ends, times, values))
    assert np.all(got[:, 1] == 0.0) and np.all(got[:, 2] == -0.1)
    slave.terminate()
    slave.freeInstance()


def test_decreasing_breakpoint_times_fail_initialisation_with_the_reason(fmu_dir, tmp_path):
    parameters = {"throttle_n": 2, "throttle_t_1": 1.0, "throttle_t_2": 0.5}
    with fmi_logging.capture() as messages:
        slave, _ = _driver(fmu_dir, tmp_path, parameters)
        with pytest.raises(FMICallException):
            slave.exitInitializationMode()
    assert any("throttle_t_2 = 0.5 s is before throttle_t_1 = 1 s" in m.message for m in messages)
    slave.freeInstance()


def test_a_scenario_with_more_breakpoints_than_the_driver_holds_is_refused(fmu_dir):
    scenario = get_scenario("cycles_asphalt")
    parameters = driver_parameters(scenario, fmu_dir / "DriverInputs.fmu")
    assert parameters["p_demand_n"] == len(scenario.signals["p_demand"].times) == 15
    long = type(scenario.signals["p_demand"])(tuple(range(17)), (0.0,) * 17)
    crowded = type(scenario)(**{**scenario.__dict__, "signals": {**scenario.signals, "p_demand": long}})
    with pytest.raises(ValueError, match="p_demand has 17 breakpoints, DriverInputs.fmu plays at most 16"):
        driver_parameters(crowded, fmu_dir / "DriverInputs.fmu")


@pytest.mark.parametrize(
    "argv",
    [["nope", "--out", "x.ssp"], [SCENARIO, "--out", "x.zip"], [SCENARIO, "--out", "x.ssp", "--step", "0"]],
)
def test_cli_misuse_exits_2_with_one_line(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    try:
        status = cli.main(["ssp", *argv])
    except SystemExit as exit_:  # argparse rejects a bad number itself: a usage line, then the error
        status = exit_.code
    assert status == 2
    error = capsys.readouterr().err
    assert error.splitlines()[-1].startswith("roadmu ssp: error:") and "Traceback" not in error, error
    assert not list(tmp_path.iterdir())
