"""VehicleDynamics.fmu as an FMI artefact: validation, reproducible build, parameter and input
checks, FMU state, several instances."""

from __future__ import annotations

import math
import shutil

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
from vehicle_runs import brake_run, uniform_road

from roadmu.fmi import fmi_logging
from roadmu.fmi.c_fmu import build_c_fmu
from roadmu.paths import REPO_ROOT


def test_fmpy_validate_finds_no_problems(vehicle_fmu):
    assert validate_fmu(str(vehicle_fmu)) == []


def test_every_variable_has_a_description_and_reals_have_units(vehicle_fmu):
    description = fmpy.read_model_description(str(vehicle_fmu))
    assert description.coSimulation.needsExecutionTool is False
    assert float(description.defaultExperiment.stepSize) == 1e-3
    units = {unit.name for unit in description.unitDefinitions}
    assert "bar" in units
    for variable in description.modelVariables:
        assert variable.description, variable.name
        if variable.type == "Real":
            assert variable.unit in units, variable.name
    pressure = next(v for v in description.modelVariables if v.name == "p_fl")
    assert pressure.unit == "bar"


def test_the_build_is_reproducible(tmp_path):
    first = build_c_fmu(REPO_ROOT / "vehicle_fmus" / "VehicleDynamics", tmp_path / "a")
    second = build_c_fmu(REPO_ROOT / "vehicle_fmus" / "VehicleDynamics", tmp_path / "b")
    assert first.read_bytes() == second.read_bytes()


def test_sources_in_the_fmu_compile_on_their_own(vehicle_fmu, tmp_path):
    import subprocess

    unzipped = fmpy.extract(str(vehicle_fmu), str(tmp_path / "fmu"))
    sources = tmp_path / "fmu" / "sources"
    build_line = (sources / "BUILD.txt").read_text().split("Compile with: ", 1)[1].strip()
    assert unzipped
    result = subprocess.run(build_line, shell=True, cwd=sources, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert (sources / "VehicleDynamics.so").stat().st_size > 0


@pytest.mark.parametrize(
    "name, value",
    [
        ("vehicle_mass", 0.0),
        ("vehicle_mass", -100.0),
        ("mu_left", -0.1),
        ("mu_right_after", -1.0),
        ("wheel_radius", 0.0),
        ("v0", -1.0),
        ("cg_to_front", 3.0),
    ],
)
def test_a_bad_parameter_fails_initialisation_naming_it(vehicle_fmu, unzipped, name, value):
    slave, vrs = _slave(vehicle_fmu, unzipped)
    with fmi_logging.capture() as messages, pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        _start(slave, vrs, {name: value})
    errors = [m.message for m in messages if m.status == 3]
    assert any(f"parameter {name} = " in message for message in errors), messages
    slave.freeInstance()


def _slave(fmu_path, unzipped, name="vehicle"):
    description = fmpy.read_model_description(str(fmu_path))
    slave = FMU2Slave(
        guid=description.guid,
        unzipDirectory=unzipped,
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName=name,
    )
    slave.instantiate(callbacks=fmi_logging.callbacks())
    vrs = {v.name: v.valueReference for v in description.modelVariables}
    return slave, vrs


def _start(slave, vrs, parameters):
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in parameters.items():
        slave.setReal([vrs[name]], [value])
    slave.exitInitializationMode()


@pytest.fixture
def unzipped(vehicle_fmu, tmp_path):
    directory = fmpy.extract(str(vehicle_fmu), str(tmp_path / "unzipped"))
    yield directory
    shutil.rmtree(directory, ignore_errors=True)


def test_a_nan_input_is_an_error_that_stops_the_instance_until_reset(vehicle_fmu, unzipped):
    slave, vrs = _slave(vehicle_fmu, unzipped)
    _start(slave, vrs, {"v0": 20.0})
    slave.setReal([vrs["p_demand"]], [50.0])
    slave.doStep(0.0, 0.01)
    with pytest.raises(Exception, match="fmi2SetReal"):
        slave.setReal([vrs["p_demand"]], [math.nan])
    # fmi2Error puts the instance in the error state (FMI 2.0.4 section 2.1.3): no further step,
    # but the outputs stay readable for debugging and hold the last finite step.
    with pytest.raises(Exception, match="fmi2DoStep"):
        slave.doStep(0.01, 0.01)
    outputs = slave.getReal([v for n, v in vrs.items() if n in ("vx", "p_fl", "omega_fl", "ax", "x")])
    assert all(math.isfinite(value) for value in outputs)
    assert slave.getReal([vrs["p_fl"]])[0] > 0.0
    slave.reset()
    _start(slave, vrs, {"v0": 20.0})
    slave.doStep(0.0, 0.01)
    assert slave.getReal([vrs["vx"]])[0] == pytest.approx(20.0, abs=0.5)
    slave.terminate()
    slave.freeInstance()


def test_out_of_range_inputs_are_clipped_with_a_warning(vehicle_fmu, unzipped):
    slave, vrs = _slave(vehicle_fmu, unzipped)
    _start(slave, vrs, {"v0": 20.0})
    status = slave.fmi2SetReal(
        slave.component, (fmpy.fmi2.fmi2ValueReference * 1)(vrs["throttle"]), 1, (fmpy.fmi2.fmi2Real * 1)(3.0)
    )
    assert status == 1  # fmi2Warning
    slave.terminate()
    slave.freeInstance()


def test_fmu_state_restores_a_run_bit_identically(vehicle_fmu, unzipped):
    slave, vrs = _slave(vehicle_fmu, unzipped)
    _start(
        slave, vrs, {"v0": 22.0, "noise_vx": 0.05, "noise_omega": 0.1, "noise_p": 0.3, **uniform_road(0.35)}
    )
    outputs = [vrs[n] for n in ("vx", "omega_fl", "p_fl", "p_rr", "x", "yaw_rate")]

    def run(t0, steps):
        rows = []
        for k in range(steps):
            slave.setReal([vrs["p_demand"]], [150.0])
            slave.doStep(t0 + k * 1e-3, 1e-3)
            rows.append(slave.getReal(outputs))
        return np.array(rows)

    run(0.0, 700)
    state = slave.getFMUstate()
    serialized = slave.serializeFMUstate(state)
    first = run(0.7, 500)
    slave.setFMUstate(state)
    second = run(0.7, 500)
    restored = slave.deSerializeFMUstate(serialized)
    slave.setFMUstate(restored)
    third = run(0.7, 500)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, third)
    slave.freeFMUstate(state)
    slave.freeFMUstate(restored)
    slave.terminate()
    slave.freeInstance()


def test_two_instances_in_one_process_are_independent(vehicle_fmu, unzipped):
    a, vrs = _slave(vehicle_fmu, unzipped, "a")
    b, _ = _slave(vehicle_fmu, unzipped, "b")
    _start(a, vrs, {"v0": 20.0, **uniform_road(0.9)})
    _start(b, vrs, {"v0": 20.0, **uniform_road(0.1)})
    for k in range(1000):
        a.setReal([vrs["p_demand"]], [150.0])
        b.setReal([vrs["p_demand"]], [150.0])
        a.doStep(k * 1e-3, 1e-3)
        b.doStep(k * 1e-3, 1e-3)
    va, vb = a.getReal([vrs["vx_true"]])[0], b.getReal([vrs["vx_true"]])[0]
    alone = brake_run(vehicle_fmu, v0=20.0, stop_time=1.5, **uniform_road(0.1))
    assert va < vb - 5.0  # asphalt brakes much harder than ice
    # instance b behaves as if it ran alone (brake applied at 0 s here, at 0.5 s in brake_run)
    assert vb == pytest.approx(alone["vx_true"][-1], abs=0.2)
    for slave in (a, b):
        slave.terminate()
        slave.freeInstance()


def test_sensor_noise_is_reproducible_from_its_seed(vehicle_fmu):
    noisy = dict(noise_vx=0.05, noise_omega=0.1, noise_p=0.3, v0=20.0, stop_time=0.5)
    a = brake_run(vehicle_fmu, noise_seed=7, **noisy)
    b = brake_run(vehicle_fmu, noise_seed=7, **noisy)
    c = brake_run(vehicle_fmu, noise_seed=8, **noisy)
    np.testing.assert_array_equal(a["vx"], b["vx"])
    assert not np.array_equal(a["vx"], c["vx"])
    assert np.std(a["vx"] - a["vx_true"]) == pytest.approx(0.05, rel=0.15)


def test_a_pressure_sensor_offset_shifts_every_measured_pressure_but_not_the_car(vehicle_fmu):
    # pressure_offset is a sensor's zero error: the reading is max(0, p + offset), at zero pressure too,
    # while brakes and ABS act on the true pressure (so the car brakes exactly as without it)
    plain = brake_run(vehicle_fmu, p_demand=40.0, stop_time=2.0, v0=20.0)
    high = brake_run(vehicle_fmu, p_demand=40.0, stop_time=2.0, v0=20.0, pressure_offset=3.0)
    low = brake_run(vehicle_fmu, p_demand=40.0, stop_time=2.0, v0=20.0, pressure_offset=-3.0)
    np.testing.assert_array_equal(plain["vx_true"], high["vx_true"])
    np.testing.assert_array_equal(plain["omega_fl"], low["omega_fl"])
    for wheel in ("fl", "fr", "rl", "rr"):
        p = plain[f"p_{wheel}"]
        assert p[0] == 0.0 and p.max() > 30.0
        np.testing.assert_allclose(high[f"p_{wheel}"], p + 3.0, atol=1e-12)
        np.testing.assert_allclose(low[f"p_{wheel}"], np.maximum(p - 3.0, 0.0), atol=1e-12)


def _vx_noise(run: np.ndarray) -> dict[float, float]:
    """Measured minus true vx by output time [s] (rounded to 1 us), where the sensor does not clip."""
    moving = run["vx_true"] > 1.0
    times = np.round(run["time"][moving], 6)
    return dict(zip(times.tolist(), (run["vx"] - run["vx_true"])[moving].tolist(), strict=True))


def test_the_noise_at_a_time_does_not_depend_on_the_communication_step(vehicle_fmu):
    # Sensor noise lives on a 1 ms grid of simulation time (noise.h): a 7 ms or 10 ms step shows at
    # t the noise the 1 ms run shows there, a 0.5 ms step holds the noise of the grid point before it.
    noisy = dict(noise_vx=0.05, noise_omega=0.1, noise_p=0.3, v0=20.0, stop_time=1.4, noise_seed=5)
    reference = _vx_noise(brake_run(vehicle_fmu, step=1e-3, **noisy))
    for step in (7e-3, 1e-2):
        coarse = _vx_noise(brake_run(vehicle_fmu, step=step, **noisy))
        assert len(coarse) > 100
        gaps = [abs(noise - reference[t]) for t, noise in coarse.items()]
        assert max(gaps) <= 1e-12, step  # the vx values differ (other driver-input sampling), the noise not
    fine = _vx_noise(brake_run(vehicle_fmu, step=5e-4, **noisy))
    held = [t for t in fine if round(t * 1e3 % 1, 3) == 0.5 and round(t - 5e-4, 6) in fine]
    assert len(held) > 500
    assert max(abs(fine[t] - fine[round(t - 5e-4, 6)]) for t in held) <= 1e-12
    assert np.std(list(reference.values())) == pytest.approx(0.05, rel=0.15)
