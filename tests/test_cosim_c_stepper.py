"""The co-simulation's C step loop (roadmu.cosim.c_stepper): the Python loop's outputs bit for bit,
its warnings and errors word for word, and the Python loop wherever the C one cannot run."""

from __future__ import annotations

import logging
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import run_fresh

from roadmu.cosim import Component, CoSimulation, FmiError
from roadmu.cosim import c_stepper as cosim_stepper
from roadmu.fmi.c_fmu import build_c_fmu
from roadmu.fmi.cross_compile import HOST
from roadmu.scenarios import get_scenario

# A C FMU with an input, an output and a parameter of every FMI type the loop converts: p_fl has
# max 50 bar (hard braking makes fmi2SetReal clip it with a warning); from fail_at on, fmi2DoStep
# returns fail_status (1 warning, 2 discard, 3 error) with a message in the FMU's log.
RELAY_INTERFACE = """
[model]
name = "Relay"
description = "Test sink: relays vehicle signals of every FMI type"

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
name = "fail_at"
causality = "parameter"
unit = "s"
start = 1.0e9
description = "fmi2DoStep returns fail_status from this time on"

[[variable]]
name = "fail_status"
type = "Integer"
causality = "parameter"
start = 3
description = "The fmi2Status fmi2DoStep returns from fail_at on"

[[variable]]
name = "p_seen"
causality = "output"
unit = "bar"
description = "p_fl as set (clipped)"

[[variable]]
name = "steps_done"
type = "Integer"
causality = "output"
description = "fmi2DoStep calls so far"

[[variable]]
name = "abs_seen"
type = "Boolean"
causality = "output"
description = "abs_active at the last step"

[[variable]]
name = "vx_twice"
causality = "output"
unit = "m/s"
description = "2 * vx at the last step"
"""

RELAY_MODEL_H = """
#ifndef RELAY_MODEL_H
#define RELAY_MODEL_H
#include "variables.h"
typedef struct { ModelVariables var; } ModelData;
#endif
"""

RELAY_MODEL_C = """
#include "fmu_model.h"

static void relay(ModelData *m)
{
    m->var.p_seen = m->var.p_fl;
    m->var.abs_seen = m->var.abs_active;
    m->var.vx_twice = 2.0 * m->var.vx;
}

void model_reset(ModelData *m) { set_start_values(&m->var); }

fmi2Status model_initialize(ModelData *m, const FmuLogger *log)
{
    (void)log;
    relay(m);
    return fmi2OK;
}

fmi2Status model_do_step(ModelData *m, double time, double step, const FmuLogger *log)
{
    relay(m);
    m->var.steps_done += 1;
    if (time + step > m->var.fail_at) {
        fmi2Status status = (fmi2Status)m->var.fail_status;
        fmu_log(log, status, status == fmi2Warning ? "logStatusWarning" : "logStatusError",
                "relay failure requested at t = %g s", time);
        return status;
    }
    return fmi2OK;
}
"""


@pytest.fixture(scope="module")
def relay_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    source = tmp_path_factory.mktemp("relay_src")
    (source / "interface.toml").write_text(textwrap.dedent(RELAY_INTERFACE))
    (source / "model.h").write_text(RELAY_MODEL_H)
    (source / "model.c").write_text(RELAY_MODEL_C)
    return build_c_fmu(source, tmp_path_factory.mktemp("relay_fmu"), platforms=HOST)


def _components(fmu_dir: Path, relay_fmu: Path) -> list[Component]:
    return [
        Component(fmu_dir / "VehicleDynamics.fmu", name="VehicleDynamics"),
        Component(fmu_dir / "FrictionEstimatorNative.fmu"),
        Component(fmu_dir / "EmptyC.fmu"),
        Component(relay_fmu),
    ]


def _run_both(components, scenario_name: str, duration: float, decimation: int = 1, relay=None):
    """The same run in the C loop and the Python loop: (C result, Python result)."""
    scenario = get_scenario(scenario_name)
    parameters = {"VehicleDynamics": scenario.parameters, **({"Relay": relay} if relay else {})}
    results = []
    for c_stepper in (True, False):
        with CoSimulation(components, decimation=decimation, c_stepper=c_stepper) as cosim:
            results.append(cosim.run(duration, scenario.signals, parameters))
            assert cosim.stepped_in == ("C" if c_stepper else "Python")
    return results


def _assert_identical(c_result: np.ndarray, python_result: np.ndarray) -> None:
    assert c_result.dtype == python_result.dtype
    for name in c_result.dtype.names:
        assert c_result[name].tobytes() == python_result[name].tobytes(), name


@pytest.mark.parametrize(
    ("scenario", "duration", "decimation"), [("split_25", 4.0, 1), ("abs_snow_80", 2.5, 3)]
)
def test_the_c_loop_records_every_output_of_the_python_loop_bit_for_bit(
    fmu_dir, relay_fmu, scenario, duration, decimation
):
    c_result, python_result = _run_both(_components(fmu_dir, relay_fmu), scenario, duration, decimation)
    _assert_identical(c_result, python_result)
    # Not vacuous: the estimator estimated, the Boolean and Integer outputs moved.
    assert c_result["mu_valid_fl"].any() and c_result["abs_seen"].any()
    np.testing.assert_array_equal(c_result["steps_done"], np.round(c_result["time"] / 1e-3))


def test_warnings_are_logged_as_in_the_python_loop_and_the_loop_goes_on(fmu_dir, relay_fmu, caplog):
    relay = {"fail_at": 1.5, "fail_status": 1}  # doStep warns from 1.5 s on, p_fl clips under braking
    records = []
    for c_stepper in (True, False):
        caplog.clear()
        with caplog.at_level(logging.WARNING):
            with CoSimulation(_components(fmu_dir, relay_fmu), c_stepper=c_stepper) as cosim:
                scenario = get_scenario("split_25")
                result = cosim.run(
                    2.0, scenario.signals, {"VehicleDynamics": scenario.parameters, "Relay": relay}
                )
        records.append(([(r.name, r.levelname, r.getMessage()) for r in caplog.records], result))
    (c_log, c_result), (python_log, python_result) = records
    assert c_log == python_log
    assert any("fmi2DoStep at t = 1.5 s returned warning" in m for _, _, m in c_log)
    assert any("fmi2SetReal" in m and "returned warning" in m for _, _, m in c_log)
    _assert_identical(c_result, python_result)


@pytest.mark.parametrize(("status", "name"), [(2, "discard"), (3, "error")])
def test_a_failing_step_raises_the_python_loops_error_with_the_fmus_log(fmu_dir, relay_fmu, status, name):
    scenario = get_scenario("split_25")
    parameters = {"VehicleDynamics": scenario.parameters, "Relay": {"fail_at": 0.5, "fail_status": status}}
    messages = []
    for c_stepper in (True, False):
        with CoSimulation(_components(fmu_dir, relay_fmu), c_stepper=c_stepper) as cosim:
            with pytest.raises(FmiError) as error:
                cosim.run(scenario.duration, scenario.signals, parameters)
            assert [slave.fmu.component for slave in cosim.slaves] == [None] * 4
        messages.append(str(error.value))
    assert messages[0] == messages[1]
    assert f"Relay: fmi2DoStep at t = 0.5 s returned {name}" in messages[0]
    assert "relay failure requested at t = 0.5 s" in messages[0]


class _Halve:
    """An input hook: every Real input at half its value."""

    def bind(self, names):
        def hook(time, values):
            values *= 0.5

        return hook


def test_the_python_loop_runs_where_the_c_loop_cannot(fmu_dir, relay_fmu, monkeypatch):
    scenario = get_scenario("split_25")
    with CoSimulation(_components(fmu_dir, relay_fmu)) as cosim:
        hooked = cosim.run(
            0.5, scenario.signals, {"VehicleDynamics": scenario.parameters}, {"Relay": _Halve()}
        )
        assert cosim.stepped_in == "Python"
        assert hooked["vx_twice"][-1] == pytest.approx(hooked["vx"][-2])  # half of 2 vx, one step late
        monkeypatch.setattr(cosim_stepper.shutil, "which", lambda name: None)
        cosim_stepper.library.cache_clear()
        try:
            assert cosim_stepper.library() is None
            cosim.run(0.5, scenario.signals, {"VehicleDynamics": scenario.parameters})
            assert cosim.stepped_in == "Python"
        finally:
            cosim_stepper.library.cache_clear()


def test_the_pythonfmu_estimator_steps_in_c_with_the_python_loops_outputs(fmu_dir):
    """pythonfmu's binary is an FMI 2 shared library like any other: the C loop calls it the same way."""
    result = run_fresh(
        f"""
        import json
        from pathlib import Path
        from roadmu.cosim import Component, CoSimulation
        from roadmu.scenarios import get_scenario
        fmus = Path({str(fmu_dir)!r})
        scenario = get_scenario("split_25")
        components = [Component(fmus / "VehicleDynamics.fmu", name="VehicleDynamics"),
                      Component(fmus / "FrictionEstimator.fmu")]
        runs, loops = [], []
        for c_stepper in (True, False):
            with CoSimulation(components, c_stepper=c_stepper) as cosim:
                runs.append(cosim.run(2.5, scenario.signals, {{"VehicleDynamics": scenario.parameters}}))
                loops.append(cosim.stepped_in)
        differing = [n for n in runs[0].dtype.names if runs[0][n].tobytes() != runs[1][n].tobytes()]
        estimated = bool(runs[0]["mu_valid_fl"].any())
        print(json.dumps({{"loops": loops, "differing": differing, "estimated": estimated}}))
        """
    )
    assert result == {"loops": ["C", "Python"], "differing": [], "estimated": True}
