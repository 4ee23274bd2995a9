"""Build a C FMU (FMI 2.0 or FMI 3.0 Co-Simulation) from an interface.toml and C sources.

Layout of a C FMU's source folder (the same for every one, like the Reference FMUs)::

    <Name>/interface.toml        variables, units, descriptions (the single definition)
    <Name>/model.h               ModelData: the variables plus internal state
    <Name>/*.c                   the model
    roadmu/fmi/c_runtime/        the runtime every C FMU shares: the version-neutral core
                                 fmu_instance.c with fmi2_cosim.c (FMI 2) or fmi3_cosim.c
                                 (FMI 3) on top, behind the same fmu_model.h

The packed FMU holds modelDescription.xml, one binary per target (FMI 2: binaries/linux64/<Name>.so
and binaries/win64/<Name>.dll; FMI 3: binaries/x86_64-linux and binaries/x86_64-windows) and
sources/ (all C files, the generated variables.h and the FMI headers) so that it can be recompiled
on another platform. The Windows DLL is cross-compiled with mingw-w64 (Debian package
gcc-mingw-w64-x86-64); where that compiler is missing the FMU ships without it and the build says
so once (see :func:`windows_compiler`).

The compilers are called directly rather than through fmpy's CMake build: one compiler call per
binary is all it takes, and it avoids CMake's missing ``-lm`` trap (see docs/toolchain.md).
Compiling in the staging folder with relative file names and, for the DLL, without the PE
timestamp keeps both binaries byte-identical between builds.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import fmpy

from roadmu.fmi.archive import write_fmu_archive
from roadmu.fmi.c_variables import c_variables_header
from roadmu.fmi.fmu_documentation import documentation_files
from roadmu.fmi.interface import Interface, load_interface
from roadmu.fmi.model_description import CoSimulationCapabilities, content_guid, model_description_xml
from roadmu.fmi.model_description_fmi3 import build_description_xml

COMMON_DIR = Path(__file__).resolve().parent / "c_runtime"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"  # FMI 2 and FMI 3 headers
FMI2_HEADERS = FMI_HEADERS
GUID_HEADER = "fmu_guid.h"
FMI2_HEADER_NAMES = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
FMI3_HEADER_NAMES = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", "-fvisibility=default")
MINGW_GCC = "x86_64-w64-mingw32-gcc"
# No PE timestamp (reproducible), no symbol table (it names the staging folder), libgcc linked in.
WINDOWS_CFLAGS = (
    *("-std=c99", "-O2", "-shared", "-Wall", "-Wextra", "-Werror"),
    *("-s", "-static-libgcc", "-Wl,--no-insert-timestamp"),
)
# The categories the C runtimes (c_runtime/fmi*_cosim.c) and the models log under.
LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with fmi2Warning status."),
    ("logStatusError", "Log messages with fmi2Error status."),
    ("logAll", "Log all messages (only when logging is on)."),
)


@dataclass(frozen=True)
class FmiLayer:
    """One FMI version of the C runtime: its wrapper source, headers and binary folders."""

    name: str
    runtime: tuple[str, ...]  # its files in c_runtime/; the other version's are left out
    headers: tuple[str, ...]
    linux_dir: str
    windows_dir: str


# The model contract (fmu_model.h) speaks fmi2Status, so FMI 3 builds ship the FMI 2 headers too.
FMI2 = FmiLayer("fmi2", ("fmi2_cosim.c", "fmu_instance.c"), FMI2_HEADER_NAMES, "linux64", "win64")
FMI3 = FmiLayer(
    "fmi3",
    ("fmi3_cosim.c", "fmu_instance.c"),
    FMI2_HEADER_NAMES + FMI3_HEADER_NAMES,
    "x86_64-linux",
    "x86_64-windows",
)
_WARNED_NO_MINGW: list[bool] = []


def windows_compiler() -> str | None:
    """The mingw-w64 cross compiler's path, or None (then say once, on stderr, what is skipped)."""
    path = shutil.which(MINGW_GCC)
    if path is None and not _WARNED_NO_MINGW:
        _WARNED_NO_MINGW.append(True)
        print(
            f"build: {MINGW_GCC} not found, C FMUs ship without Windows binaries "
            "(apt-get install gcc-mingw-w64-x86-64 to build them)",
            file=sys.stderr,
        )
    return path


def _collect_sources(model_dir: Path, extra_sources: Sequence[Path], layer: FmiLayer) -> list[Path]:
    sources = sorted(model_dir.glob("*.c")) + sorted(model_dir.glob("*.h"))
    runtimes = set(FMI2.runtime + FMI3.runtime) - set(layer.runtime)
    sources += [p for p in sorted(COMMON_DIR.glob("*.c")) if p.name not in runtimes]
    sources += sorted(COMMON_DIR.glob("*.h"))
    return sources + list(extra_sources)


def guid_header(guid: str) -> str:
    """The generated header that gives the C runtime the modelDescription's GUID (FMI 3: the
    instantiationToken), so that the FMU's sources/ build with a plain compiler line, no -D flag."""
    return (
        "/* Generated by roadmu build.py: the guid of this FMU's modelDescription.xml. Do not edit. */\n"
        "#ifndef FMU_GUID_H\n#define FMU_GUID_H\n"
        f'#define MODEL_GUID "{guid}"\n'
        "#endif\n"
    )


def _compile(
    compiler: str,
    flags: Sequence[str],
    work: Path,
    sources: list[str],
    out: str,
    libs: Sequence[str] = ("-lm",),
) -> bytes:
    command = [compiler, *flags, "-I.", *sources, "-o", out, *libs]
    result = subprocess.run(command, capture_output=True, text=True, cwd=work)
    if result.returncode != 0:
        raise RuntimeError(f"{compiler} failed in {work}:\n{' '.join(command)}\n{result.stderr}")
    return (work / out).read_bytes()


def _model_description(interface: Interface, guid: str, layer: FmiLayer, source_names: list[str]) -> bytes:
    if layer is FMI3:
        capabilities = CoSimulationCapabilities(log_categories=LOG_CATEGORIES)
        return model_description_xml(interface, guid=guid, capabilities=capabilities, fmi_version="3.0")
    capabilities = CoSimulationCapabilities(source_files=tuple(source_names), log_categories=LOG_CATEGORIES)
    return model_description_xml(interface, guid=guid, capabilities=capabilities)


def build_c_fmu(
    model_dir: Path,
    dest_dir: Path,
    extra_sources: Sequence[Path] = (),
    generated: dict[str, str] | None = None,
    layer: FmiLayer = FMI2,
    windows: bool | None = None,
) -> Path:
    """Compile ``model_dir`` into ``dest_dir/<Name>.fmu`` and return its path.

    ``generated`` maps extra file names to contents written next to the generated
    variables.h (for example weight tables generated from training output). ``layer`` is the
    FMI version (FMI2 or FMI3). ``windows``: add the mingw-w64 DLL (default: when the cross
    compiler is installed; True without it raises).
    """
    model_dir = Path(model_dir)
    interface_path = model_dir / "interface.toml"
    interface = load_interface(interface_path)
    name = interface.name
    sources = _collect_sources(model_dir, extra_sources, layer)
    generated = dict(generated or {})
    generated["variables.h"] = c_variables_header(interface)
    guid = content_guid(
        interface_path.read_bytes(),
        *(source.read_bytes() for source in sources),
        *(text.encode() for _, text in sorted(generated.items())),
    )
    generated[GUID_HEADER] = guid_header(guid)  # after the GUID: it is not part of the hash
    source_names = [s.name for s in sources if s.suffix == ".c"]
    mingw = windows_compiler() if windows is not False else None
    if windows and mingw is None:
        raise RuntimeError(f"{MINGW_GCC} not found: apt-get install gcc-mingw-w64-x86-64")

    with tempfile.TemporaryDirectory(prefix=f"roadmu-{name}-") as tmp:
        work = _stage(Path(tmp), generated, layer, sources)
        files = {"modelDescription.xml": _model_description(interface, guid, layer, source_names)}
        files.update(_binaries(work, name, layer, source_names, mingw))
        files.update(_source_files(work, name, source_names))
        files.update(documentation_files(model_dir, name))

    return write_fmu_archive(Path(dest_dir) / f"{name}.fmu", files)


def _stage(work: Path, generated: dict[str, str], layer: FmiLayer, sources: Sequence[Path]) -> Path:
    """Write the generated files, the FMI headers and the sources into the build folder ``work``."""
    for file_name, text in generated.items():
        (work / file_name).write_text(text)
    for header in layer.headers:
        shutil.copy(FMI_HEADERS / header, work / header)
    for source in sources:
        shutil.copy(source, work / source.name)
    return work


def _binaries(
    work: Path, name: str, layer: FmiLayer, source_names: list[str], mingw: str | None
) -> dict[str, bytes]:
    """The FMU's shared libraries by archive path: Linux always, Windows with the mingw-w64 compiler."""
    files = {
        f"binaries/{layer.linux_dir}/{name}.so": _compile("gcc", CFLAGS, work, source_names, f"{name}.so")
    }
    if mingw:
        dll = _compile(mingw, WINDOWS_CFLAGS, work, source_names, f"{name}.dll")
        files[f"binaries/{layer.windows_dir}/{name}.dll"] = dll
    return files


def _source_files(work: Path, name: str, source_names: list[str]) -> dict[str, bytes]:
    """sources/: every C file and header as compiled, the compile line and buildDescription.xml."""
    files = {
        f"sources/{path.name}": path.read_bytes()
        for path in sorted(work.iterdir())
        if path.suffix in (".c", ".h")
    }
    files["sources/BUILD.txt"] = (
        f"Compile with: gcc {' '.join(CFLAGS)} -I. {' '.join(source_names)} -o {name}.so -lm\n"
    ).encode()
    files["sources/buildDescription.xml"] = build_description_xml(name, tuple(source_names))
    return files
