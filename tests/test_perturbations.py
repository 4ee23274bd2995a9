"""Perturbations between the vehicle and an estimator: closed forms through a real co-simulation
(an echo FMU behind VehicleDynamics), the noise's standard deviation, dropouts as held frames."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from roadmu.cosim import Component, CoSimulation
from roadmu.cosim.perturbations import Perturbation, PerturbationError
from roadmu.estimator.inputs import WHEELS
from roadmu.fmi.c_fmu import build_c_fmu
from roadmu.fmi.cross_compile import HOST
from roadmu.scenarios import get_scenario

ECHOED = ("vx", "omega_fl", "omega_fr", "omega_rl", "omega_rr", "p_fl", "p_fr", "p_rl", "p_rr", "mass")
UNITS = {"vx": "m/s", "omega": "rad/s", "p": "bar", "mass": "kg"}


def _unit(name: str) -> str:
    return UNITS[name.split("_")[0]]


def _echo_interface() -> str:
    lines = ['[model]\nname = "Echo"\ndescription = "Test sink: echoes the estimator inputs it reads"\n']
    for name in ECHOED:
        lines.append(
            f'[[variable]]\nname = "{name}"\ncausality = "input"\nunit = "{_unit(name)}"\nstart = 0.0\n'
            f'description = "Connected to the vehicle output {name}"\n'
        )
    for name in ECHOED:
        lines.append(
            f'[[variable]]\nname = "seen_{name}"\ncausality = "output"\nunit = "{_unit(name)}"\n'
            f'description = "{name} as read at the last step"\n'
        )
    return "\n".join(lines)


ECHO_MODEL_H = """
#ifndef ECHO_MODEL_H
#define ECHO_MODEL_H
#include "variables.h"
typedef struct { ModelVariables var; } ModelData;
#endif
"""

ECHO_MODEL_C = "\n".join(
    [
        '#include "fmu_model.h"',
        "static void echo(ModelData *m)",
        "{",
        *(f"    m->var.seen_{n} = m->var.{n};" for n in ECHOED),
        "}",
        "void model_reset(ModelData *m) { set_start_values(&m->var); }",
        "fmi2Status model_initialize(ModelData *m, const FmuLogger *log) { (void)log; echo(m); return fmi2OK; }",
        "fmi2Status model_do_step(ModelData *m, double time, double step, const FmuLogger *log)",
        "{ (void)time; (void)step; (void)log; echo(m); return fmi2OK; }",
    ]
)


@pytest.fixture(scope="module")
def echo_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    source = tmp_path_factory.mktemp("echo_src")
    (source / "interface.toml").write_text(_echo_interface())
    (source / "model.h").write_text(textwrap.dedent(ECHO_MODEL_H))
    (source / "model.c").write_text(ECHO_MODEL_C + "\n")
    return build_c_fmu(source, tmp_path_factory.mktemp("echo_fmu"), platforms=HOST)


def _run(vehicle_fmu: Path, echo_fmu: Path, perturbation: Perturbation | None, step: float = 1e-3):
    scenario = get_scenario("asphalt_50")
    with CoSimulation(
        [Component(vehicle_fmu, name="VehicleDynamics"), Component(echo_fmu, name="echo")], step
    ) as cosim:
        hooks = {"echo": perturbation} if perturbation is not None else None
        return cosim.run(
            scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters}, input_hooks=hooks
        )


def test_gains_and_offsets_reach_the_estimator_inputs_exactly(vehicle_fmu, echo_fmu):
    perturbation = Perturbation(
        mass_error=0.1, radius_error=(0.02, -0.01, 0.0, 0.03), pressure_offset=1.5, pressure_gain_error=-0.05
    )
    record = _run(vehicle_fmu, echo_fmu, perturbation)
    # The echo reports at t + h what it read at t: compare row k + 1 with the vehicle's row k.
    seen = {n: record[f"seen_{n}"][1:] for n in ECHOED}
    sent = {n: record[n][:-1] for n in ECHOED}
    np.testing.assert_allclose(seen["mass"], 1.1 * sent["mass"], rtol=1e-12)
    for wheel, error in zip(WHEELS, perturbation.radius_error, strict=True):
        np.testing.assert_allclose(seen[f"omega_{wheel}"], (1 + error) * sent[f"omega_{wheel}"], rtol=1e-12)
        np.testing.assert_allclose(seen[f"p_{wheel}"], 0.95 * sent[f"p_{wheel}"] + 1.5, rtol=1e-12)
    np.testing.assert_array_equal(seen["vx"], sent["vx"])
    assert sent["p_fl"].max() > 50.0  # the run brakes: the gain was tested on real pressures


def test_the_vehicle_is_untouched_and_no_hook_reads_the_bus(vehicle_fmu, echo_fmu):
    plain = _run(vehicle_fmu, echo_fmu, None)
    perturbed = _run(vehicle_fmu, echo_fmu, Perturbation(mass_error=0.3, pressure_offset=2.0))
    for name in ECHOED:
        np.testing.assert_array_equal(plain[name], perturbed[name])
        np.testing.assert_array_equal(plain[f"seen_{name}"][1:], plain[name][:-1])


def test_noise_scale_sets_the_total_standard_deviation():
    base = {"noise_vx": 0.05, "noise_omega": 0.1, "noise_p": 0.3}
    hook = Perturbation(noise_scale=3.0, base_noise=base, seed=4).bind(list(ECHOED))
    added = np.empty((20000, len(ECHOED)))
    for k in range(added.shape[0]):
        values = np.zeros(len(ECHOED))
        hook(k * 1e-3, values)
        added[k] = values
    extra = math.sqrt(3.0**2 - 1.0)  # variances add: sigma_total = 3 sigma_vehicle
    expected = [0.05] + [0.1] * 4 + [0.3] * 4 + [0.0]
    np.testing.assert_allclose(added.std(axis=0), extra * np.array(expected), rtol=0.02)
    assert np.all(added[:, -1] == 0.0)  # the mass estimate carries no sensor noise


def test_dropouts_hold_the_previous_frame_for_lost_frames():
    names = ["omega_fl", "omega_fr", "omega_rl", "omega_rr", "vx"]
    hook = Perturbation(dropout_rate=0.3, frame_period=0.01, seed=2).bind(names)
    step, frames = 1e-3, 4000
    seen = np.empty((frames * 10, len(names)))
    for k in range(seen.shape[0]):
        values = np.full(len(names), float(k))  # every signal reads its step index
        hook(k * step, values)
        seen[k] = values
    np.testing.assert_array_equal(seen[:, 4], np.arange(seen.shape[0]))  # vx is no wheel speed
    at_frames = seen[::10, :4]
    delivered = at_frames == np.arange(frames)[:, None] * 10
    assert delivered[0].all()
    assert abs(1.0 - delivered[1:].mean() - 0.3) < 0.02  # share of lost frames
    # Within a frame the value is the frame's; a lost frame keeps the last delivered one.
    np.testing.assert_array_equal(
        seen.reshape(frames, 10, len(names))[:, :, :4], np.repeat(at_frames[:, None], 10, 1)
    )
    for wheel in range(4):
        last = 0.0
        for frame in range(frames):
            if delivered[frame, wheel]:
                last = 10.0 * frame
            assert at_frames[frame, wheel] == last


def test_neutral_perturbation_binds_to_nothing_and_bad_values_are_refused():
    assert Perturbation(base_noise={"noise_p": 0.3}, seed=9).bind(list(ECHOED)) is None
    with pytest.raises(PerturbationError, match="noise_scale must be >= 1"):
        Perturbation(noise_scale=0.5)
    with pytest.raises(PerturbationError, match="dropout_rate"):
        Perturbation(dropout_rate=1.0)
    with pytest.raises(PerturbationError, match="unknown perturbation 'mass'"):
        Perturbation().with_value("mass", 0.1)
    assert Perturbation().with_value("radius_error_rl", 0.02).radius_error == (0.0, 0.0, 0.02, 0.0)


def test_hooks_for_an_unknown_instance_are_refused(vehicle_fmu, echo_fmu):
    with CoSimulation([Component(vehicle_fmu, name="VehicleDynamics")]) as cosim:
        with pytest.raises(ValueError, match="unknown FMU instance"):
            cosim.run(1.0, input_hooks={"estimator": Perturbation(mass_error=0.1)})
