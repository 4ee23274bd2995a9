"""Where things live in a checkout of the project."""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
BUILD_DIR = REPO_ROOT / "build"
FMU_DIR = BUILD_DIR / "fmus"
VEHICLE_FMU = FMU_DIR / "VehicleDynamics.fmu"
ESTIMATOR_FMU = FMU_DIR / "FrictionEstimator.fmu"
