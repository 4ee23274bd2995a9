"""What an estimator FMU carries, read from the archive without loading it: GUID, weights, model card."""

from __future__ import annotations

import hashlib
import json
import re
import zipfile
from pathlib import Path

import fmpy

WEIGHTS_FOLDER = "resources/roadmu_estimator/weights/"
WEIGHT_FILE = re.compile(r"input_set_\d+\.npz")


def guid(fmu: str | Path) -> str:
    """The GUID of the FMU's modelDescription.xml."""
    return fmpy.read_model_description(str(fmu)).guid


def weight_hashes(fmu: str | Path) -> dict[str, str]:
    """sha256 of every ``input_set_<n>.npz`` the FMU ships, by file name; empty for an FMU without
    weight files (e.g. a native FMU with compiled-in weights)."""
    with zipfile.ZipFile(fmu) as archive:
        return {
            Path(name).name: hashlib.sha256(archive.read(name)).hexdigest()
            for name in sorted(archive.namelist())
            if name.startswith(WEIGHTS_FOLDER) and WEIGHT_FILE.fullmatch(Path(name).name)
        }


def source_weight_hashes(weights_dir: str | Path) -> dict[str, str]:
    """sha256 of the ``input_set_<n>.npz`` files in a source folder (fmu_src/estimator/weights)."""
    return {
        path.name: hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(Path(weights_dir).glob("input_set_*.npz"))
    }


def model_card(fmu: str | Path) -> dict | None:
    """The weights' model_card.json inside the FMU, None if it has none."""
    with zipfile.ZipFile(fmu) as archive:
        name = WEIGHTS_FOLDER + "model_card.json"
        return json.loads(archive.read(name)) if name in archive.namelist() else None


def stale_weights(fmu: str | Path, weights_dir: str | Path) -> list[str]:
    """Weight files the FMU ships that differ from (or are missing in) ``weights_dir``: a build older
    than the sources. Empty for an FMU without weight files."""
    source = source_weight_hashes(weights_dir)
    return [name for name, digest in weight_hashes(fmu).items() if source.get(name) != digest]
