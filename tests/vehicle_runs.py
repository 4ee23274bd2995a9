"""Small braking runs of VehicleDynamics.fmu for the vehicle tests (fmpy, no scenario catalogue:
these tests check the FMU itself)."""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from roadmu.fmi import fmi_logging

GRAVITY = 9.80665
BRAKE_START = 0.5  # [s] the pressure demand steps up here


def uniform_road(mu: float) -> dict[str, float]:
    return {"mu_left": mu, "mu_right": mu, "mu_left_after": mu, "mu_right_after": mu}


def brake_run(
    fmu: Path,
    p_demand: float = 150.0,
    stop_time: float = 10.0,
    step: float = 1e-3,
    ramp_time: float = 0.1,
    **parameters: float | bool,
) -> np.ndarray:
    """Simulate: cruise until BRAKE_START, then ramp p_demand [bar] up within ramp_time [s]."""
    signals = np.array(
        [(0.0, 0.0), (BRAKE_START, 0.0), (BRAKE_START + ramp_time, p_demand), (stop_time + 1.0, p_demand)],
        dtype=[("time", float), ("p_demand", float)],
    )
    return fmpy.simulate_fmu(
        str(fmu),
        stop_time=stop_time,
        output_interval=step,
        input=signals,
        start_values=dict(parameters),
    )


def stopping_distance(result: np.ndarray) -> float:
    """Distance [m] from the brake application until the car stands still."""
    start = np.searchsorted(result["time"], BRAKE_START)
    stopped = np.flatnonzero(result["vx_true"] <= 0.0)
    assert stopped.size, "the car did not stop within the run"
    return float(result["x"][stopped[0]] - result["x"][start])


def pressure_cycles(pressure: np.ndarray, min_amplitude: float = 1.0) -> int:
    """Number of rises and falls of more than min_amplitude [bar] (half-cycles counted once per cycle)."""
    turns = 0
    direction = 0
    anchor = pressure[0]
    for value in pressure[1:]:
        if direction >= 0 and value < anchor - min_amplitude:
            turns += direction > 0
            direction, anchor = -1, value
        elif direction <= 0 and value > anchor + min_amplitude:
            direction, anchor = 1, value
        elif (direction > 0 and value > anchor) or (direction < 0 and value < anchor):
            anchor = value
    return turns


def vehicle_parameters(fmu: Path) -> dict[str, float]:
    """The FMU's own parameter start values (numbers only), so closed forms use what the FMU runs with."""
    md = fmpy.read_model_description(str(fmu))
    values = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.type == "Real":
            values[v.name] = float(v.start)
    return values


def failed_initialisation_messages(fmu: Path, folder: Path, name: str, value: float | int) -> list[str]:
    """Set parameter ``name`` to ``value`` and return the messages of the fmi2ExitInitializationMode
    that must fail on it."""
    description = fmpy.read_model_description(str(fmu))
    slave = FMU2Slave(
        guid=description.guid,
        unzipDirectory=fmpy.extract(str(fmu), str(folder / "unzipped")),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="vehicle",
    )
    slave.instantiate(callbacks=fmi_logging.callbacks())
    variable = next(v for v in description.modelVariables if v.name == name)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    if variable.type == "Integer":
        slave.setInteger([variable.valueReference], [int(value)])
    else:
        slave.setReal([variable.valueReference], [float(value)])
    with fmi_logging.capture() as messages, pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        slave.exitInitializationMode()
    slave.freeInstance()
    return [m.message for m in messages]
