"""Every FMU of the project by name, how to build it, and building on first use.

``build.py`` builds them all into ``build/fmus/``; the command line builds the one it needs when its
default FMU is missing (:func:`ensure_fmu`), so an installed package works without a build step.
"""

from __future__ import annotations

import fcntl
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

from roadmu import paths
from roadmu.fmi.c_fmu import FMI2, FMI3, FmiLayer, build_c_fmu
from roadmu.fmi.native_estimator import native_estimator_builder
from roadmu.fmi.python_fmu import python_builder

Builder = Callable[..., Path]  # builder(dest_dir, weights_dir=None) -> the built FMU's path


def _c_builder(source_dir: Path, layer: FmiLayer = FMI2) -> Builder:
    def build(dest: Path, weights_dir: Path | None = None) -> Path:  # no network: weights do not apply
        return build_c_fmu(source_dir, dest, layer=layer)

    return build


def _in_subfolder(folder: str, builder: Builder) -> Builder:
    def build(dest: Path, weights_dir: Path | None = None) -> Path:
        return builder(dest / folder, weights_dir=weights_dir)

    return build


# Name -> builder, in build order. weights_dir (a `roadmu train --out` folder) reaches the estimators.
BUILDERS: dict[str, Builder] = {
    "VehicleDynamics": _c_builder(paths.VEHICLE_SOURCES / "VehicleDynamics"),
    "EmptyC": _c_builder(paths.FMU_SOURCES / "EmptyC"),
    "FrictionEstimator": python_builder("FrictionEstimator"),
    "EmptyPython": python_builder("EmptyPython"),
    "FrictionEstimatorNative": native_estimator_builder(paths.FMU_SOURCES / "FrictionEstimatorNative"),
    "FrictionEstimatorModelBased": python_builder("FrictionEstimatorModelBased"),
    # the driver-input signal source of the SSP systems (roadmu ssp)
    "DriverInputs": _c_builder(paths.FMU_SOURCES / "DriverInputs"),
    # FMI 3.0 variants of the C FMUs, from the same sources and interface.toml.
    "fmi3/VehicleDynamics": _in_subfolder(
        "fmi3", _c_builder(paths.VEHICLE_SOURCES / "VehicleDynamics", FMI3)
    ),
    "fmi3/FrictionEstimatorNative": _in_subfolder(
        "fmi3", native_estimator_builder(paths.FMU_SOURCES / "FrictionEstimatorNative", FMI3)
    ),
}


def _stale(path: Path) -> bool:
    """True if the FMU at ``path`` is missing or, in a checkout, older than a source it is built from
    (an installed package keys its FMU folder by the sources' hash instead, paths.sources_key)."""
    if not path.exists():
        return True
    return paths.IN_CHECKOUT and path.stat().st_mtime < paths.newest_source_time()


def ensure_fmu(path: Path) -> Path:
    """``path`` itself; when it is one of the default FMUs (``paths.FMU_DIR/<Name>.fmu``) and missing
    or older than its sources, build it there first. Concurrent callers wait on a lock instead of
    building twice."""
    path = Path(path)
    root = paths.FMU_DIR.resolve()
    if not path.resolve().is_relative_to(root) or not _stale(path):
        return path
    name = path.resolve().relative_to(root).with_suffix("").as_posix()  # e.g. fmi3/VehicleDynamics
    if name not in BUILDERS:
        return path
    root.mkdir(parents=True, exist_ok=True)
    with open(root / ".build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if _stale(path):
            why = "its sources changed" if path.exists() else "first use"
            print(f"building {name}.fmu into {root} ({why})", file=sys.stderr)
            staging = root / f".staging-{path.stem}"
            staged = BUILDERS[name](staging)
            path.parent.mkdir(parents=True, exist_ok=True)
            staged.replace(path)
            shutil.rmtree(staging, ignore_errors=True)
    return path
