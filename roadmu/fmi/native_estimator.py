"""Build FrictionEstimatorNative.fmu: the Python FrictionEstimator's interface, estimator in C.

The native FMU's own ``interface.toml`` holds only its ``[model]`` name and description plus
``variables_from``, the Python FMU's interface.toml. The build merges the two (the Python FMU's model
settings and every variable, verbatim; the native name and description) into a staged interface.toml,
so both FMUs have one definition of their variables and cannot drift apart. It then generates the
estimator constants and the weight tables from the Python package (see c_estimator_constants.py and
c_weights.py) and compiles the staged folder with :func:`roadmu.fmi.c_fmu.build_c_fmu`.
"""

from __future__ import annotations

import shutil
import tempfile
import tomllib
from collections.abc import Callable
from pathlib import Path

from roadmu.estimator.network import WEIGHTS_DIR
from roadmu.fmi import c_estimator_constants, c_weights
from roadmu.fmi.c_fmu import FMI2, FmiLayer, build_c_fmu
from roadmu.fmi.derived_interface import derived_interface_text
from roadmu.fmi.interface import Interface, load_interface

# [model] keys of the Python FMU that make no sense for a C FMU.
_PYTHON_ONLY_KEYS = ("python_packages",)


def merged_interface_text(model_dir: Path) -> str:
    """The interface.toml text of the native FMU: its [model] name and description on top of the
    Python FMU's [model] and variables (``variables_from`` in ``model_dir/interface.toml``)."""
    return derived_interface_text(model_dir, omit_model_keys=_PYTHON_ONLY_KEYS)


def check_same_variables(native: Interface, python: Interface) -> None:
    """Raise ValueError unless both interfaces have identical variables (all attributes, same order)."""
    if native.variables != python.variables:
        raise ValueError(f"{native.name} and {python.name} variables differ")


def build_native_estimator(
    model_dir: Path, dest_dir: Path, weights_dir: Path = WEIGHTS_DIR, layer: FmiLayer = FMI2
) -> Path:
    """Build ``dest_dir/FrictionEstimatorNative.fmu`` from ``model_dir``; return its path.

    ``weights_dir`` holds ``input_set_{4,5,6}.npz`` (default: the weights the Python FMU ships);
    ``layer`` is the FMI version (see roadmu.fmi.c_fmu).
    """
    model_dir = Path(model_dir)
    with tempfile.TemporaryDirectory(prefix="roadmu-native-stage-") as tmp:
        stage = Path(tmp) / model_dir.name
        stage.mkdir()
        for path in sorted(model_dir.iterdir()):
            if path.is_file() and path.suffix in (".c", ".h", ".md"):
                shutil.copy(path, stage / path.name)
        (stage / "interface.toml").write_text(merged_interface_text(model_dir))
        interface = load_interface(stage / "interface.toml")
        with (model_dir / "interface.toml").open("rb") as stream:
            source = (model_dir / tomllib.load(stream)["model"]["variables_from"]).resolve()
        check_same_variables(interface, load_interface(source))
        generated = {
            c_estimator_constants.HEADER_NAME: c_estimator_constants.constants_header(
                interface, c_weights.hidden_width(weights_dir)
            ),
            c_weights.HEADER_NAME: c_weights.weights_header(weights_dir),
            c_weights.DOMAIN_HEADER_NAME: c_weights.domain_header(weights_dir),
        }
        return build_c_fmu(stage, Path(dest_dir), generated=generated, layer=layer)


def native_estimator_builder(model_dir: Path, layer: FmiLayer = FMI2) -> Callable[..., Path]:
    """A build.py builder for the native estimator in ``model_dir`` (FMI version ``layer``):
    ``builder(dest, weights_dir=None)``, None being the shipped weights."""

    def build(dest: Path, weights_dir: Path | None = None) -> Path:
        return build_native_estimator(model_dir, dest, weights_dir or WEIGHTS_DIR, layer=layer)

    return build
