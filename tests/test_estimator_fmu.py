"""The built FrictionEstimator.fmu (and its EmptyPython baseline) as artefacts: validity, reproducible
build, same results as the in-process estimator, several instances beside the vehicle FMU."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from conftest import run_fresh
from estimator_traces import braking

from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from roadmu.estimator.inputs import WHEELS
from roadmu.fmi.interface import load_interface
from roadmu.fmi.python_fmu import build_python_fmu
from roadmu.paths import FMU_SOURCES as FMU_SRC

PYTHON_FMUS = ("FrictionEstimator", "EmptyPython")


@pytest.mark.parametrize("name", PYTHON_FMUS)
def test_fmpy_validate_finds_no_problems(fmu_dir, name):
    result = run_fresh(
        f"""
        import json
        from fmpy.validation import validate_fmu
        print(json.dumps(validate_fmu({str(fmu_dir / f"{name}.fmu")!r})))
        """
    )
    assert result == []


@pytest.mark.parametrize("name", PYTHON_FMUS)
def test_model_description_is_the_generated_one(fmu_dir, name):
    result = run_fresh(
        f"""
        import json
        import fmpy
        md = fmpy.read_model_description({str(fmu_dir / f"{name}.fmu")!r})
        print(json.dumps({{
            "tool": md.generationTool, "needs_tool": md.coSimulation.needsExecutionTool,
            "state": md.coSimulation.canGetAndSetFMUstate, "stop": md.defaultExperiment.stopTime,
            "names": [v.name for v in md.modelVariables],
            "refs": [v.valueReference for v in md.modelVariables],
            "real_units": [v.declaredType.unit if v.declaredType else v.unit
                           for v in md.modelVariables if v.type == "Real"],
            "descriptions": [bool(v.description) for v in md.modelVariables],
        }}))
        """
    )
    interface = load_interface(FMU_SRC / name / "interface.toml")
    assert result["tool"] == "roadmu build.py"
    assert result["needs_tool"] is False and result["state"] is True
    assert result["names"] == interface.names
    assert result["refs"] == list(range(len(interface.names)))
    assert all(result["real_units"]) and all(result["descriptions"])


@pytest.mark.parametrize("causality", ["input", "output"])
def test_the_empty_baseline_has_the_estimators_inputs_and_outputs(causality):
    # pythonfmu calls one getter or setter per value reference: a baseline with fewer outputs would
    # charge the estimator for FMI plumbing of its own (roadmu bench's ratio).
    def signature(name: str) -> list[tuple[str, str]]:
        return [
            (v.name, v.type)
            for v in load_interface(FMU_SRC / name / "interface.toml").by_causality(causality)
        ]

    assert signature("EmptyPython") == signature("FrictionEstimator")


def test_build_is_reproducible(tmp_path):
    first = build_python_fmu(FMU_SRC / "FrictionEstimator", tmp_path / "a")
    second = build_python_fmu(FMU_SRC / "FrictionEstimator", tmp_path / "b")
    assert first.read_bytes() == second.read_bytes()
    with zipfile.ZipFile(first) as archive:
        names = archive.namelist()
        xml = archive.read("modelDescription.xml").decode()
    assert names == sorted(names)
    assert "resources/roadmu_estimator/weights/input_set_6.npz" in names
    assert "resources/roadmu_estimator/weights/model_card.json" in names
    assert 'guid="{' in xml and "uuid" not in xml


def test_guid_depends_on_the_content(tmp_path):
    source = tmp_path / "src"
    import shutil

    shutil.copytree(FMU_SRC / "EmptyPython", source / "EmptyPython")
    shutil.copytree(FMU_SRC / "fmi2_rules", source / "fmi2_rules")  # its python_packages
    before = build_python_fmu(source / "EmptyPython", tmp_path / "a")
    script = source / "EmptyPython" / "EmptyPython.py"
    script.write_text(script.read_text() + "\n# changed\n")
    after = build_python_fmu(source / "EmptyPython", tmp_path / "b")

    def guid(path):
        with zipfile.ZipFile(path) as archive:
            xml = archive.read("modelDescription.xml").decode()
        return xml.split('guid="', 1)[1].split('"', 1)[0]

    assert guid(before) != guid(after)


def test_fmu_gives_the_in_process_estimator_results(fmu_dir, tmp_path):
    trace = braking(decel=6.5, slip=0.07, pressure_rate=400.0, pressure_max=80.0, duration=5.0)
    np.save(tmp_path / "trace.npy", trace.structured())
    for input_set in (4, 6):
        result = run_fresh(
            f"""
            import json
            import numpy as np
            from roadmu.evaluation.replay import run_fmu
            trace = np.load({str(tmp_path / "trace.npy")!r})
            result, _ = run_fmu({str(fmu_dir / "FrictionEstimator.fmu")!r}, trace, {{"input_set": {input_set}}})
            np.save({str(tmp_path / f"fmu_{input_set}.npy")!r}, result)
            print(json.dumps(len(result)))
            """
        )
        fmu = np.load(tmp_path / f"fmu_{input_set}.npy")
        assert result == len(trace.time) - 1
        estimator = FrictionEstimator(EstimatorParams(input_set=input_set))
        mu, valid = [], []
        for k in range(len(trace.time) - 1):
            estimator.step(*trace.row(k))
            mu.append(estimator.mu_hat.copy())
            valid.append(estimator.valid.copy())
        np.testing.assert_array_equal(np.column_stack([fmu[f"mu_hat_{w}"] for w in WHEELS]), mu)
        np.testing.assert_array_equal(np.column_stack([fmu[f"mu_valid_{w}"] for w in WHEELS]), valid)
        before_braking = fmu["time"] < 1.0
        assert np.all(fmu["mu_hat_fl"][before_braking] == 0.9)  # documented default
        assert np.all(fmu["road_class_fl"][before_braking] == 0)
        assert np.all(fmu["mu_hat_fl"][fmu["mu_valid_fl"].astype(bool)] != 0.9)  # the network ran


def test_several_instances_and_the_vehicle_in_one_process(fmu_dir):
    result = run_fresh(
        f"""
        import json
        import fmpy
        from fmpy.fmi2 import FMU2Slave
        from roadmu.fmi import fmi_logging

        def open_fmu(name, instance):
            path = {str(fmu_dir)!r} + "/" + name + ".fmu"
            md = fmpy.read_model_description(path)
            slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path),
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance)
            slave.instantiate(callbacks=fmi_logging.callbacks())
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            return slave, {{v.name: v.valueReference for v in md.modelVariables}}

        vehicle, vrefs = open_fmu("VehicleDynamics", "car")
        vehicle.exitInitializationMode()
        estimators = []
        for instance, threshold in (("a", 2.0), ("b", 500.0)):
            slave, refs = open_fmu("FrictionEstimator", instance)
            slave.setReal([refs["brake_pressure_threshold"]], [threshold])
            slave.exitInitializationMode()
            estimators.append((slave, refs))
        empty, erefs = open_fmu("EmptyPython", "empty")
        empty.exitInitializationMode()
        signals = ["vx", "omega_fl", "omega_fr", "omega_rl", "omega_rr", "p_fl", "p_fr", "p_rl", "p_rr", "mass"]
        step = 1e-3
        for k in range(3000):
            t = k * step
            vehicle.setReal([vrefs["p_demand"]], [0.0 if t < 0.5 else 80.0])
            vehicle.doStep(t, step)
            values = vehicle.getReal([vrefs[n] for n in signals])
            for slave, refs in estimators:
                slave.setReal([refs[n] for n in signals], values)
                slave.doStep(t, step)
            empty.setReal([erefs[n] for n in signals], values)
            empty.doStep(t, step)
        report = []
        for slave, refs in estimators:
            report.append({{"braking": slave.getBoolean([refs["braking"]])[0],
                            "mu": slave.getReal([refs["mu_hat_fl"]])[0]}})
        print(json.dumps({{"estimators": report, "vx": values[0]}}))
        """
    )
    braked, never = result["estimators"]
    assert braked["braking"] and braked["mu"] != 0.9  # this instance estimated
    assert not never["braking"] and never["mu"] == 0.9  # the other, with its own threshold, did not
    assert result["vx"] < 20.0


def test_invalid_parameter_fails_initialisation(fmu_dir):
    result = run_fresh(
        f"""
        import json
        import fmpy
        from fmpy.fmi2 import FMU2Slave
        from roadmu.fmi import fmi_logging
        path = {str(fmu_dir / "FrictionEstimator.fmu")!r}
        md = fmpy.read_model_description(path)
        refs = {{v.name: v.valueReference for v in md.modelVariables}}
        slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path),
                          modelIdentifier="FrictionEstimator", instanceName="bad")
        with fmi_logging.capture() as messages:
            slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=True)
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.setInteger([refs["input_set"]], [8])
            try:
                slave.exitInitializationMode()
                failed = False
            except Exception:
                failed = True
        print(json.dumps({{"failed": failed, "messages": [m.message for m in messages]}}))
        """
    )
    assert result["failed"]
    assert any("input_set must be one of" in m for m in result["messages"])
