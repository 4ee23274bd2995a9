"""The co-simulation runner: same trajectory as fmpy, by-name connections, recording, status checks,
and no NaN anywhere over the whole scenario catalogue."""

from __future__ import annotations

import logging
import textwrap
from pathlib import Path

import fmpy
import numpy as np
import pytest

from roadmu.cosim import Component, CoSimulation, FmiError, read_csv, simulate_scenario, write_csv
from roadmu.cosim import master as cosim_module
from roadmu.fmi import fmi_logging
from roadmu.fmi.c_fmu import build_c_fmu
from roadmu.fmi.cross_compile import HOST
from roadmu.fmi.fmpy_raw import raw_functions
from roadmu.scenarios import PiecewiseLinear, get_scenario, load_catalogue

# A C FMU that listens to the vehicle: inputs named like vehicle outputs, echoed to its outputs.
# p_fl has max 50 bar so heavy braking makes the wrapper clip it with a warning; fail_at makes
# fmi2DoStep fail on request.
PROBE_INTERFACE = """
[model]
name = "Probe"
description = "Test sink: echoes vehicle signals it is connected to"

[[variable]]
name = "vx"
causality = "input"
unit = "m/s"
start = 0.0
description = "Connected by name to the vehicle's vx"

[[variable]]
name = "p_fl"
causality = "input"
unit = "bar"
start = 0.0
max = 50.0
description = "Connected by name to the vehicle's p_fl"

[[variable]]
name = "abs_active"
type = "Boolean"
causality = "input"
start = false
description = "Connected by name to the vehicle's abs_active"

[[variable]]
name = "spare"
causality = "input"
unit = "1"
start = 0.5
description = "Matches no vehicle output: stays unconnected"

[[variable]]
name = "fail_at"
causality = "parameter"
unit = "s"
start = 1.0e9
description = "fmi2DoStep returns fmi2Error from this time on"

[[variable]]
name = "vx_seen"
causality = "output"
unit = "m/s"
description = "vx at the last step"

[[variable]]
name = "abs_seen"
causality = "output"
unit = "1"
description = "abs_active at the last step, as 0/1"

[[variable]]
name = "ax"
causality = "output"
unit = "m/s2"
description = "2 * vx: clashes with the vehicle's ax"
"""

PROBE_MODEL_H = """
#ifndef PROBE_MODEL_H
#define PROBE_MODEL_H
#include "variables.h"
typedef struct { ModelVariables var; } ModelData;
#endif
"""

PROBE_MODEL_C = """
#include "fmu_model.h"

static void echo(ModelData *m)
{
    m->var.vx_seen = m->var.vx;
    m->var.abs_seen = m->var.abs_active ? 1.0 : 0.0;
    m->var.ax = 2.0 * m->var.vx;
}

void model_reset(ModelData *m) { set_start_values(&m->var); }

fmi2Status model_initialize(ModelData *m, const FmuLogger *log)
{
    (void)log;
    echo(m);
    return fmi2OK;
}

fmi2Status model_do_step(ModelData *m, double time, double step, const FmuLogger *log)
{
    if (time + step > m->var.fail_at) {
        fmu_log(log, fmi2Error, "logStatusError", "probe failure requested at t = %g s", time);
        return fmi2Error;
    }
    echo(m);
    return fmi2OK;
}
"""


@pytest.fixture(scope="module")
def probe_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    source = tmp_path_factory.mktemp("probe_src")
    (source / "interface.toml").write_text(textwrap.dedent(PROBE_INTERFACE))
    (source / "model.h").write_text(PROBE_MODEL_H)
    (source / "model.c").write_text(PROBE_MODEL_C)
    return build_c_fmu(source, tmp_path_factory.mktemp("probe_fmu"), platforms=HOST)


@pytest.fixture(scope="module")
def catalogue():
    return load_catalogue()


def test_vehicle_alone_matches_fmpy_simulate(vehicle_fmu):
    # An ABS run: its thresholds would amplify any difference in the master's time handling (fmpy's
    # step sizes differ from the exact step in the last bit; the FMU rounds the step to whole ns).
    scenario = get_scenario("split_25")
    ours = simulate_scenario(scenario, vehicle_fmu)
    theirs = fmpy.simulate_fmu(
        str(vehicle_fmu),
        start_values=dict(scenario.parameters),
        input=scenario.input_array(),
        output_interval=1e-3,
        stop_time=scenario.duration,
    )
    assert len(ours) == len(theirs)
    np.testing.assert_allclose(ours["time"], theirs["time"], atol=1e-12)
    for name in ("vx", "omega_fl", "omega_rr", "p_fl", "p_rr", "yaw_rate", "x", "y", "abs_active"):
        np.testing.assert_allclose(
            ours[name].astype(float), theirs[name].astype(float), atol=1e-9, err_msg=name
        )


def test_downstream_inputs_connect_by_name(vehicle_fmu, probe_fmu, caplog):
    scenario = get_scenario("asphalt_80")
    with caplog.at_level(logging.WARNING, logger="roadmu.cosim"):
        result = simulate_scenario(scenario, vehicle_fmu, downstream=[probe_fmu])
    names = result.dtype.names
    assert names[:4] == ("time", "p_demand", "throttle", "steer")
    assert {"vx", "omega_fl", "p_rr", "mu_fl", "slip_rr", "abs_active", "vx_seen", "abs_seen"} <= set(names)
    # The probe's ax clashes with the vehicle's: the downstream one is prefixed.
    assert "ax" in names and "Probe.ax" in names
    # Jacobi master: the probe's output after a step is the vehicle's output before it.
    np.testing.assert_array_equal(result["vx_seen"][1:], result["vx"][:-1])
    np.testing.assert_array_equal(result["Probe.ax"][1:], 2.0 * result["vx"][:-1])
    assert result["abs_active"].dtype == np.bool_
    # p_fl (70 bar) beyond the probe's max 50: the FMU warns, the runner logs and carries on.
    assert any("p_fl" in record.getMessage() for record in caplog.records)


def test_unconnected_inputs_are_reported(vehicle_fmu, probe_fmu):
    scenario = get_scenario("split_25")
    with CoSimulation([Component(vehicle_fmu, name="VehicleDynamics"), probe_fmu]) as cosim:
        cosim.run(0.01, scenario.signals, {"VehicleDynamics": scenario.parameters})
        assert cosim.unconnected_inputs == {"Probe": ["spare"]}
        cosim.run(0.01)  # without driver signals the vehicle's own inputs are unconnected too
        assert cosim.unconnected_inputs == {
            "VehicleDynamics": ["p_demand", "throttle", "steer"],
            "Probe": ["spare"],
        }


def test_external_inputs_drive_a_single_fmu(fmu_dir):
    with CoSimulation([fmu_dir / "EmptyC.fmu"], step=0.01) as cosim:
        result = cosim.run(1.0, {"u": PiecewiseLinear((0.0, 1.0), (0.0, 1.0))})
    assert result.dtype.names == ("time", "u", "y")
    np.testing.assert_allclose(result["u"], result["time"], atol=1e-12)
    np.testing.assert_allclose(result["y"][1:], result["u"][:-1], atol=1e-12)


def test_decimation_records_every_nth_point(vehicle_fmu):
    scenario = get_scenario("split_25")
    full = simulate_scenario(scenario, vehicle_fmu)
    coarse = simulate_scenario(scenario, vehicle_fmu, decimation=10)
    assert len(coarse) == (len(full) - 1) // 10 + 1
    np.testing.assert_array_equal(coarse["vx"], full["vx"][::10])
    np.testing.assert_allclose(coarse["time"], full["time"][::10])


def test_repeated_runs_in_one_cosimulation_are_identical(vehicle_fmu):
    scenario = get_scenario("split_25")
    with CoSimulation([Component(vehicle_fmu, name="VehicleDynamics")]) as cosim:
        first = cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
        second = cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
    for name in first.dtype.names:
        np.testing.assert_array_equal(first[name], second[name], err_msg=name)


def test_an_fmu_error_raises_with_the_fmus_log(vehicle_fmu, probe_fmu):
    scenario = get_scenario("split_25")
    probe = Component(probe_fmu, parameters={"fail_at": 0.5})
    with pytest.raises(FmiError) as error:
        simulate_scenario(scenario, vehicle_fmu, downstream=[probe])
    message = str(error.value)
    assert "Probe" in message and "fmi2DoStep" in message
    assert "probe failure requested" in message


def test_a_failed_run_frees_every_instance_and_leaves_the_next_run_as_a_fresh_one(vehicle_fmu, probe_fmu):
    scenario = get_scenario("split_25")
    vehicle = Component(vehicle_fmu, name="VehicleDynamics")
    with CoSimulation([vehicle, probe_fmu]) as cosim:
        with pytest.raises(FmiError, match="probe failure requested"):
            cosim.run(
                scenario.duration,
                scenario.signals,
                {"VehicleDynamics": scenario.parameters, "Probe": {"fail_at": 0.5}},
            )
        assert [slave.fmu.component for slave in cosim.slaves] == [None, None]
        after = cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
    fresh = simulate_scenario(scenario, vehicle_fmu, downstream=[probe_fmu])
    for name in fresh.dtype.names:
        np.testing.assert_array_equal(after[name], fresh[name], err_msg=name)


def test_unknown_parameter_is_refused(vehicle_fmu):
    with CoSimulation([vehicle_fmu]) as cosim, pytest.raises(ValueError, match="no_such_parameter"):
        cosim.run(0.01, parameters={"VehicleDynamics": {"no_such_parameter": 1.0}})


def test_csv_round_trip(vehicle_fmu, tmp_path):
    result = simulate_scenario(get_scenario("split_25"), vehicle_fmu, decimation=50)
    back = read_csv(write_csv(result, tmp_path / "run.csv"))
    assert back.dtype.names == result.dtype.names
    np.testing.assert_allclose(back["vx"], result["vx"], rtol=1e-8)
    np.testing.assert_array_equal(back["abs_active"], result["abs_active"].astype(float))


def test_no_nan_anywhere_over_the_whole_catalogue(vehicle_fmu, catalogue):
    with CoSimulation([Component(vehicle_fmu, name="VehicleDynamics")]) as cosim:
        for scenario in catalogue.values():
            result = cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
            for name in result.dtype.names:
                assert np.isfinite(result[name].astype(float)).all(), f"{scenario.name}: {name} not finite"
            # Each run lasts until the car has stood still for a while.
            still = result["time"] > scenario.duration - 0.3
            assert (result["vx_true"][still] < 0.05).all(), f"{scenario.name}: car still moving at the end"


def test_an_input_in_another_unit_than_the_output_it_connects_to_is_refused(vehicle_fmu, tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    interface = textwrap.dedent(PROBE_INTERFACE).replace(
        'unit = "m/s"\nstart = 0.0\ndescription = "Connected',
        'unit = "km/h"\nstart = 0.0\ndescription = "Connected',
        1,
    )
    assert 'unit = "km/h"' in interface
    (source / "interface.toml").write_text(interface)
    (source / "model.h").write_text(PROBE_MODEL_H)
    (source / "model.c").write_text(PROBE_MODEL_C)
    kmh_probe = build_c_fmu(source, tmp_path / "fmu", platforms=HOST)
    with CoSimulation([Component(vehicle_fmu, name="VehicleDynamics"), kmh_probe]) as cosim:
        with pytest.raises(
            ValueError, match=r"Probe\.vx is declared in km/h but the output it is connected to is in m/s"
        ):
            cosim.run(0.01)


def test_duplicate_instance_names_are_refused_without_leaking_folders_or_the_log_listener(
    vehicle_fmu, monkeypatch
):
    extracted = []
    real_extract = cosim_module.extract

    def recording_extract(path):
        extracted.append(real_extract(path))
        return extracted[-1]

    monkeypatch.setattr(cosim_module, "extract", recording_extract)
    listeners = list(fmi_logging._listeners)
    twice = [Component(vehicle_fmu, name="car"), Component(vehicle_fmu, name="car")]
    with pytest.raises(ValueError, match="instance names must be unique"):
        CoSimulation(twice)
    assert extracted and not any(Path(folder).exists() for folder in extracted)
    assert fmi_logging._listeners == listeners


def test_the_raw_fmi_functions_report_every_status_that_fmpys_wrappers_drop(vehicle_fmu):
    with CoSimulation([vehicle_fmu]) as cosim:
        slave = cosim.slaves[0]
        slave.instantiate()
        raw = raw_functions(slave.fmu)
        vr = (fmpy.fmi2.fmi2ValueReference * 1)(slave.variables["vx"].valueReference)
        # Setting an output is fmi2Error (3) in every FMU built on roadmu's C runtime; fmpy would raise.
        assert raw["fmi2SetReal"](slave.fmu.component, vr, 1, (fmpy.fmi2.fmi2Real * 1)(1.0)) == 3
        slave.free_instance()
