"""Where things live: in a checkout of the project, or in an installed package (wheel, ``pip install .``).

The FMU sources (``vehicle_fmus/``, ``fmu_src/``: C files, interface.toml files, the estimator's
weights, the golden references) sit at the top of a checkout. A wheel ships the same two trees as
package data under ``roadmu/sources/``; :data:`SOURCE_ROOT` is whichever of the two holds them, so
every path below reads the same in both.

FMUs are built on first use (see :func:`roadmu.fmi.builders.ensure_fmu`), not shipped prebuilt: the
C FMUs are compiled by the host's gcc for the host's platform, and the pythonfmu FMU binds to the
Python that built it, so a prebuilt wheel would be platform- and interpreter-specific while the
sources keep the wheel pure (``py3-none-any``) and every build takes about a second. A checkout
builds into ``build/fmus/`` (as ``python build.py`` does); an installed package into a user cache
folder (``$ROADMU_CACHE_DIR``, else ``$XDG_CACHE_HOME/roadmu``, else ``~/.cache/roadmu``) under a
key hashed from the shipped sources, so an upgrade never runs a stale FMU.
"""

from __future__ import annotations

import hashlib
import os
from functools import cache
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_ROOT = PACKAGE_DIR.parent
# A checkout has pyproject.toml and the source trees beside the roadmu package.
IN_CHECKOUT = (REPO_ROOT / "pyproject.toml").is_file() and (REPO_ROOT / "fmu_src").is_dir()
SOURCE_ROOT = REPO_ROOT if IN_CHECKOUT else PACKAGE_DIR / "sources"
VEHICLE_SOURCES = SOURCE_ROOT / "vehicle_fmus"  # the plant: the test car
FMU_SOURCES = SOURCE_ROOT / "fmu_src"  # the estimators and the do-nothing baselines of the benchmarks
# training/ is the package roadmu.training: in a checkout beside roadmu/, installed inside it.
TRAINING_DIR = REPO_ROOT / "training" if IN_CHECKOUT else PACKAGE_DIR / "training"


def user_cache_dir() -> Path:
    """The user's cache folder for roadmu (FMU builds and datasets of an installed package)."""
    if os.environ.get("ROADMU_CACHE_DIR"):
        return Path(os.environ["ROADMU_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "roadmu"


_SOURCE_SUFFIXES = (".c", ".h", ".toml", ".py", ".npz", ".json")


def fmu_source_files() -> list[tuple[Path, Path]]:
    """(root, file) of every file the default FMUs are built from: the FMU sources, the estimator
    package and its weights, and the FMI build code (golden references excluded)."""
    return [
        (root, path)
        for root in (VEHICLE_SOURCES, FMU_SOURCES, PACKAGE_DIR / "fmi")
        for path in sorted(root.rglob("*"))
        if path.suffix in _SOURCE_SUFFIXES and "references" not in path.parts
    ]


@cache
def sources_key() -> str:
    """16 hex digits hashed from every FMU source file and the FMI build code: the cache folder of an
    installed package's FMUs, so a changed package never reuses FMUs built from other sources."""
    digest = hashlib.sha256()
    for root, path in fmu_source_files():
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def newest_source_time() -> float:
    """Modification time [s since the epoch] of the newest FMU source file (:func:`fmu_source_files`):
    in a checkout an FMU older than this was built from other sources."""
    return max(path.stat().st_mtime for _, path in fmu_source_files())


BUILD_DIR = REPO_ROOT / "build" if IN_CHECKOUT else user_cache_dir()
FMU_DIR = BUILD_DIR / "fmus" if IN_CHECKOUT else user_cache_dir() / "fmus" / sources_key()
VEHICLE_FMU = FMU_DIR / "VehicleDynamics.fmu"
ESTIMATOR_FMU = FMU_DIR / "FrictionEstimator.fmu"
DATASET_CACHE_DIR = (REPO_ROOT / ".cache" if IN_CHECKOUT else user_cache_dir()) / "datasets"
