"""The FMI 3.0 variants of the C FMUs (build/fmus/fmi3/): valid, the FMI 2 variants' variables typed
the FMI 3 way, the same ModelStructure dependencies, reproducible, bit-identical outputs to the FMI 2
variants on a catalogue run, and the FMI 3 call rules (instantiationToken, step size, parameters
after initialisation, FMU state, recovery from the error state)."""

from __future__ import annotations

import shutil
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.build import build_platform_binary
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from roadmu.cosim import simulate_scenario
from roadmu.fmi.c_fmu import FMI3, build_c_fmu
from roadmu.fmi.cross_compile import HOST
from roadmu.fmi.model_description_fmi3 import FMI3_TYPES
from roadmu.paths import REPO_ROOT
from roadmu.scenarios.catalogue import get_scenario

NAMES = ("VehicleDynamics", "FrictionEstimatorNative")
SCENARIO = "split_25"  # 4 s, split mu: both sides of the estimator move


@pytest.fixture(scope="module")
def catalogue_run(fmu_dir):
    """The FMI 2 co-simulation of the scenario: the reference every FMI 3 output must equal."""
    scenario = get_scenario(SCENARIO)
    result = simulate_scenario(
        scenario, fmu_dir / "VehicleDynamics.fmu", [fmu_dir / "FrictionEstimatorNative.fmu"]
    )
    return scenario, result


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validate_finds_no_problems(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / "fmi3" / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", NAMES)
def test_the_variables_are_the_fmi2_variants_typed_for_fmi3(fmu_dir, name):
    fmi2 = fmpy.read_model_description(str(fmu_dir / f"{name}.fmu"))
    fmi3 = fmpy.read_model_description(str(fmu_dir / "fmi3" / f"{name}.fmu"))
    assert fmi3.fmiVersion == "3.0" and fmi3.instantiationToken != fmi2.guid
    ours = {v.name: v for v in fmi3.modelVariables}
    time = ours.pop("time")
    assert (time.causality, time.unit, time.valueReference) == ("independent", "s", len(fmi2.modelVariables))
    assert list(ours) == [v.name for v in fmi2.modelVariables]
    for old in fmi2.modelVariables:
        new = ours[old.name]
        assert new.type == FMI3_TYPES[old.type], old.name
        same = (
            "valueReference",
            "causality",
            "variability",
            "initial",
            "start",
            "unit",
            "min",
            "max",
            "description",
        )
        assert [getattr(new, a) for a in same] == [getattr(old, a) for a in same], old.name
    assert {u.name for u in fmi3.unitDefinitions} >= {v.unit for v in fmi3.modelVariables if v.unit}
    assert [o.variable.name for o in fmi3.outputs] == [o.variable.name for o in fmi2.outputs]


@pytest.mark.parametrize("name", NAMES)
def test_outputs_have_the_dependencies_of_the_fmi2_variant(fmu_dir, name):
    fmi2 = fmpy.read_model_description(str(fmu_dir / f"{name}.fmu"))
    fmi3 = fmpy.read_model_description(str(fmu_dir / "fmi3" / f"{name}.fmu"))
    for old, new in zip(fmi2.outputs, fmi3.outputs, strict=True):
        assert new.dependencies is not None, new.variable.name  # listed, not "depends on everything"
        assert [v.name for v in new.dependencies] == [v.name for v in old.dependencies]


def test_a_feed_through_output_lists_its_input_by_value_reference(tmp_path):
    # No shipped output feeds through (all are []), so a copy of EmptyC declares y = f(u).
    source = shutil.copytree(REPO_ROOT / "fmu_src" / "EmptyC", tmp_path / "EmptyC")
    toml = source / "interface.toml"
    toml.write_text(toml.read_text().replace('name = "y"\n', 'name = "y"\ndepends_on = ["u"]\n'))
    fmus = {
        "fmi2": build_c_fmu(source, tmp_path / "fmi2", platforms=HOST),
        "fmi3": build_c_fmu(source, tmp_path / "fmi3", layer=FMI3, platforms=HOST),
    }
    for fmu in fmus.values():
        assert validate_fmu(str(fmu)) == []
        (output,) = fmpy.read_model_description(str(fmu)).outputs
        assert (output.variable.name, [v.name for v in output.dependencies]) == ("y", ["u"])
    with zipfile.ZipFile(fmus["fmi3"]) as archive:
        xml = archive.read("modelDescription.xml").decode()
    assert '<Output valueReference="1" dependencies="0" />' in xml  # u's value reference, not its index


def test_the_build_is_reproducible(tmp_path):
    # Every platform the compilers here build: the Mach-O libraries carry a UUID and the arm64 one a code
    # signature, which must come from the content, not from the build's folder or time.
    source = REPO_ROOT / "vehicle_fmus" / "VehicleDynamics"
    first = build_c_fmu(source, tmp_path / "a", layer=FMI3)
    second = build_c_fmu(source, tmp_path / "b", layer=FMI3)
    assert first.read_bytes() == second.read_bytes()


def _simulate_vehicle(path, scenario):
    return fmpy.simulate_fmu(
        str(path),
        stop_time=scenario.duration,
        output_interval=1e-3,
        input=scenario.input_array(),
        start_values=dict(scenario.parameters),
    )


def test_fmpy_compile_rebuilds_the_binary_from_the_sources_alone(fmu_dir, catalogue_run, tmp_path):
    scenario, _ = catalogue_run
    fmu = shutil.copy(fmu_dir / "fmi3" / "VehicleDynamics.fmu", tmp_path / "VehicleDynamics.fmu")
    unzipped = tmp_path / "unzipped"
    fmpy.extract(str(fmu), str(unzipped))
    (unzipped / "binaries" / "x86_64-linux" / "VehicleDynamics.so").unlink()
    build_platform_binary(unzipped)  # CMake from buildDescription.xml, no -D flags
    rebuilt = _simulate_vehicle(unzipped, scenario)
    original = _simulate_vehicle(fmu_dir / "fmi3" / "VehicleDynamics.fmu", scenario)
    for name in original.dtype.names:
        np.testing.assert_array_equal(rebuilt[name], original[name], err_msg=name)


def test_the_vehicle_gives_the_fmi2_outputs_bit_for_bit(fmu_dir, catalogue_run):
    scenario, reference = catalogue_run
    result = fmpy.simulate_fmu(
        str(fmu_dir / "fmi3" / "VehicleDynamics.fmu"),
        stop_time=scenario.duration,
        output_interval=1e-3,
        input=scenario.input_array(),
        start_values=dict(scenario.parameters),
    )
    description = fmpy.read_model_description(str(fmu_dir / "VehicleDynamics.fmu"))
    outputs = [o.variable.name for o in description.outputs]
    assert len(result) == len(reference)
    for name in outputs:
        np.testing.assert_array_equal(result[name], reference[name], err_msg=name)


def test_the_native_estimator_gives_the_fmi2_outputs_bit_for_bit(fmu_dir, catalogue_run):
    scenario, reference = catalogue_run
    description = fmpy.read_model_description(str(fmu_dir / "fmi3" / "FrictionEstimatorNative.fmu"))
    inputs = [v.name for v in description.modelVariables if v.causality == "input"]
    replay = np.zeros(len(reference), dtype=[("time", np.float64)] + [(n, np.float64) for n in inputs])
    replay["time"] = reference["time"]
    for name in inputs:
        replay[name] = reference[name]
    result = fmpy.simulate_fmu(
        str(fmu_dir / "fmi3" / "FrictionEstimatorNative.fmu"),
        stop_time=scenario.duration,
        output_interval=1e-3,
        input=replay,
    )
    outputs = [o.variable.name for o in description.outputs]
    assert "mu_hat_fl" in outputs
    moved = reference["mu_hat_fl"].max() - reference["mu_hat_fl"].min()
    assert moved > 0.1  # the comparison covers a working estimator, not a constant
    for name in outputs:
        np.testing.assert_array_equal(result[name], reference[name], err_msg=name)


class _Messages(list):
    def __call__(self, environment, status, category, message):
        self.append((status, message.decode()))


@pytest.fixture
def vehicle3(fmu_dir, tmp_path):
    path = fmu_dir / "fmi3" / "VehicleDynamics.fmu"
    description = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path), str(tmp_path / "fmu"))
    slave = FMU3Slave(
        guid=description.instantiationToken,
        unzipDirectory=unzipped,
        modelIdentifier="VehicleDynamics",
        instanceName="car",
    )
    refs = {v.name: v.valueReference for v in description.modelVariables}
    messages = _Messages()
    yield slave, refs, messages
    slave.freeLibrary()


def _start(slave, messages):
    slave.instantiate(logMessage=messages)
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()


def test_a_wrong_instantiation_token_is_refused(vehicle3):
    slave, _, messages = vehicle3
    slave.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):  # fmpy raises a bare Exception
        slave.instantiate(logMessage=messages)
    assert "does not match this binary" in messages[-1][1]


def test_a_non_positive_step_is_an_error_and_leaves_the_instance_in_error_state(vehicle3):
    slave, refs, messages = vehicle3
    _start(slave, messages)
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 0.0)
    assert "must be positive" in messages[-1][1]
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 1e-3)
    assert "not allowed in state error" in messages[-1][1]
    assert slave.getFloat64([refs["vx"]])[0] == pytest.approx(22.2222222, abs=1e-6)  # getters stay allowed
    slave.freeInstance()


def test_fixed_parameters_after_initialisation_are_refused_and_time_is_the_independent_variable(vehicle3):
    slave, refs, messages = vehicle3
    _start(slave, messages)
    with pytest.raises(FMICallException):
        slave.setFloat64([refs["vehicle_mass"]], [1000.0])
    assert "can only be set before initialization ends" in messages[-1][1]
    slave.reset()
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    for k in range(5):
        slave.doStep(k * 1e-3, 1e-3)
    assert slave.getFloat64([refs["time"]]) == [pytest.approx(5e-3, abs=1e-15)]
    slave.terminate()
    slave.freeInstance()


def test_the_fmu_state_round_trips_through_serialisation(vehicle3):
    slave, refs, messages = vehicle3
    _start(slave, messages)
    slave.setFloat64([refs["p_demand"]], [80.0])
    for k in range(100):
        slave.doStep(k * 1e-3, 1e-3)
    state = slave.deserializeFMUState(slave.serializeFMUState(slave.getFMUState()))
    for k in range(100, 200):
        slave.doStep(k * 1e-3, 1e-3)
    later = slave.getFloat64([refs["vx"], refs["p_fl"]])
    slave.setFMUState(state)
    for k in range(100, 200):
        slave.doStep(k * 1e-3, 1e-3)
    assert slave.getFloat64([refs["vx"], refs["p_fl"]]) == later
    assert later[1] > 10.0  # the brake pressure built up, so the replay covers a changing state
    slave.freeFMUState(state)
    slave.terminate()
    slave.freeInstance()


def test_restoring_an_earlier_fmu_state_leaves_the_error_state(vehicle3):
    # The shared core's rule for both versions: in the error state the FMU-state functions stay
    # allowed, and restoring a state taken before the error brings the instance back.
    slave, refs, messages = vehicle3
    _start(slave, messages)
    state = slave.getFMUState()
    with pytest.raises(FMICallException):
        slave.setFloat64([refs["vx"]], [0.0])  # an output
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 1e-3)
    assert "not allowed in state error" in messages[-1][1]
    slave.setFMUState(state)
    slave.doStep(0.0, 1e-3)
    assert slave.getFloat64([refs["time"]]) == [pytest.approx(1e-3, abs=1e-15)]
    slave.freeFMUState(state)
    slave.terminate()
    slave.freeInstance()
