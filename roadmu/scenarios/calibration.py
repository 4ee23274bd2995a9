"""A vehicle's data-sheet calibration: the VehicleDynamics parameters an estimator is told.

A calibration engineer copies these (roadmu.estimator.calibration.CALIBRATION_NAMES, the estimator
FMUs' parameters of VehicleDynamics' names and units) from the car's data sheet. They are the nominal
values: what the data sheet cannot know (a worn tyre's rolling-radius error, the on-board mass
estimate's error, the tyre's force law) stays hidden in the vehicle's other parameters.
"""

from __future__ import annotations

from collections.abc import Mapping

from roadmu.estimator.calibration import CALIBRATION_NAMES
from roadmu.scenarios.catalogue import vehicle_default

__all__ = ["CALIBRATION_NAMES", "calibration_of"]


def calibration_of(parameters: Mapping[str, object]) -> dict[str, float]:
    """The data-sheet calibration of a vehicle given by (some of) its VehicleDynamics parameters;
    parameters it leaves out are the FMU's defaults (the paper's car)."""
    return {name: float(parameters.get(name, vehicle_default(name))) for name in CALIBRATION_NAMES}
