"""Build a pythonfmu FMU (FMI 2.0 Co-Simulation) reproducibly from an interface.toml and a script.

Layout of a Python FMU's source folder::

    fmu_src/<Name>/interface.toml   variables, units, descriptions (the single definition); its
                                    [model] python_packages = { import_name = "relative/folder" }
                                    lists packages to stage into the FMU's resources; or
                                    ``variables_from`` another FMU's interface.toml (see
                                    roadmu/fmi/derived_interface.py)
    fmu_src/<Name>/<Name>.py        the Fmi2Slave subclass <Name>; registers its variables from
                                    resources/interface.json in file order

Steps: stage the script, ``interface.json`` (interface.toml as JSON, so the script needs no TOML
reader) and the packages in a temporary folder; run ``pythonfmu build --no-external-tool`` there in a
fresh interpreter (pythonfmu imports the script, and a package imported into this process would be
cached: see docs/toolchain.md); then replace pythonfmu's modelDescription.xml, which fails
``fmpy validate``, has no units and a new uuid1 GUID and date on every build, by
:func:`roadmu.fmi.model_description.model_description_xml` with a GUID hashed from the FMU's
content, and rewrite the archive with sorted entries and fixed timestamps. The same sources give a
byte-identical FMU.

Last, pythonfmu's library is renamed and a C guard compiled in its place
(:mod:`roadmu.fmi.pythonfmu_guard`): it keeps the C runtime's FMI 2 call rules and checks the GUID
against the one written here, which is hashed from pythonfmu's files and the guard's sources (the
compiled guard embeds the GUID, so it cannot be part of the hash). Replacing pythonfmu's GUID is safe:
pythonfmu 0.7.0's binary ignores the GUID passed to fmi2Instantiate and its Python side only writes
``Fmi2Slave.guid`` into the XML at build time.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

from roadmu.fmi.archive import write_fmu_archive
from roadmu.fmi.derived_interface import derived_interface_text, is_derived
from roadmu.fmi.fmu_documentation import documentation_files
from roadmu.fmi.interface import Interface, load_interface
from roadmu.fmi.model_description import CoSimulationCapabilities, content_guid, model_description_xml
from roadmu.fmi.pythonfmu_guard import guard_binaries, guard_sources
from roadmu.paths import FMU_SOURCES

INTERFACE_JSON = "interface.json"
# State get/set works once the script overrides _get_fmu_state/_set_fmu_state to save everything.
# Log categories of pythonfmu's Fmi2Slave: a message with status s goes to logStatus<S>, else logAll.
CAPABILITIES = CoSimulationCapabilities(
    can_get_and_set_fmu_state=True,
    can_serialize_fmu_state=True,
    can_handle_variable_communication_step_size=True,
    log_categories=(
        ("logStatusWarning", "Log messages with fmi2Warning status."),
        ("logStatusDiscard", "Log messages with fmi2Discard status."),
        ("logStatusError", "Log messages with fmi2Error status."),
        ("logStatusFatal", "Log messages with fmi2Fatal status."),
        ("logAll", "Log all messages."),
    ),
)


def interface_json(interface: Interface) -> bytes:
    """The variable list the script registers from (deterministic bytes)."""
    data = {
        "name": interface.name,
        "description": interface.description,
        "variables": [
            {
                "name": v.name,
                "type": v.type,
                "causality": v.causality,
                "variability": v.variability,
                "start": v.start,
            }
            for v in interface.variables
        ],
    }
    return (json.dumps(data, indent=1, sort_keys=True) + "\n").encode()


def _stage_package(source: Path, dest: Path) -> None:
    shutil.copytree(source, dest, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))


def _replace_weights(staged: Path, weights_dir: Path) -> None:
    """Put ``weights_dir``'s weight files and model card in place of a staged ``weights`` folder."""
    files = sorted(weights_dir.glob("input_set_*.npz"))
    if not files:
        raise FileNotFoundError(f"{weights_dir}: no input_set_<n>.npz weight files")
    shutil.rmtree(staged)
    staged.mkdir()
    for path in [*files, weights_dir / "model_card.json"]:
        if path.exists():
            shutil.copy(path, staged / path.name)


def _run_pythonfmu(stage: Path, script: str, project_files: list[str], out_dir: Path) -> Path:
    command = [
        sys.executable,
        "-m",
        "pythonfmu",
        "build",
        "-f",
        script,
        "-d",
        str(out_dir),
        "--no-external-tool",
        "--handle-state",
        "--serialize-state",
        *project_files,
    ]
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    env.pop("PYTHONPATH", None)
    result = subprocess.run(command, cwd=stage, capture_output=True, text=True, env=env)
    fmus = list(out_dir.glob("*.fmu"))
    if result.returncode != 0 or len(fmus) != 1:
        raise RuntimeError(
            f"pythonfmu build failed in {stage}:\n{' '.join(command)}\n{result.stdout}\n{result.stderr}"
        )
    return fmus[0]


def _interface_text(model_dir: Path) -> str:
    """The FMU's interface.toml text; derived from another FMU's (roadmu.fmi.derived_interface) if it says so."""
    if is_derived(model_dir):
        return derived_interface_text(model_dir)
    return (model_dir / "interface.toml").read_text()


def build_python_fmu(model_dir: Path, dest_dir: Path, weights_dir: Path | None = None) -> Path:
    """Build ``model_dir`` (a folder as described above) into ``dest_dir/<Name>.fmu``; return its path.

    ``weights_dir``: a folder of weight files (``input_set_<n>.npz`` and ``model_card.json``, as
    ``roadmu train --out`` writes it) that replaces the ``weights`` folder of every staged package
    that has one (default: the shipped weights).
    """
    model_dir = Path(model_dir)
    interface_text = _interface_text(model_dir)
    with tempfile.TemporaryDirectory(prefix="roadmu-interface-") as tmp:
        (Path(tmp) / "interface.toml").write_text(interface_text)
        interface = load_interface(Path(tmp) / "interface.toml")
    name = interface.name
    script = model_dir / f"{name}.py"
    if not script.exists():
        raise FileNotFoundError(f"{script} missing: a Python FMU's script is named after the model")
    packages = {
        key: (model_dir / value).resolve()
        for key, value in interface.extra.get("python_packages", {}).items()
    }

    with tempfile.TemporaryDirectory(prefix=f"roadmu-{name}-") as tmp:
        stage = Path(tmp) / "stage"
        stage.mkdir()
        shutil.copy(script, stage / script.name)
        (stage / INTERFACE_JSON).write_bytes(interface_json(interface))
        for package, source in sorted(packages.items()):
            _stage_package(source, stage / package)
            if weights_dir is not None and (stage / package / "weights").is_dir():
                _replace_weights(stage / package / "weights", Path(weights_dir))
        built = _run_pythonfmu(stage, script.name, [INTERFACE_JSON, *sorted(packages)], Path(tmp) / "out")
        with zipfile.ZipFile(built) as archive:
            files = {
                info.filename: archive.read(info)
                for info in archive.infolist()
                if not info.is_dir() and info.filename != "modelDescription.xml"
            }

    sources = guard_sources(interface)
    guid = content_guid(
        interface_text.encode(),
        *(n.encode() + b"\0" + files[n] for n in sorted(files)),
        *(n.encode() + b"\0" + sources[n].encode() for n in sorted(sources)),
    )
    files = guard_binaries(files, name, sources, guid)
    files["modelDescription.xml"] = model_description_xml(interface, guid=guid, capabilities=CAPABILITIES)
    files.update(documentation_files(model_dir, name))
    return write_fmu_archive(Path(dest_dir) / f"{name}.fmu", files)


def python_builder(name: str) -> Callable[..., Path]:
    """A build.py builder for the Python FMU in ``fmu_src/<name>`` (see roadmu.paths):
    ``builder(dest, weights_dir=None)``."""
    return functools.partial(_build_named, name)


def _build_named(name: str, dest: Path, weights_dir: Path | None = None) -> Path:
    return build_python_fmu(FMU_SOURCES / name, dest, weights_dir)
