"""The binaries of every FMU for the platforms that cannot run here, cross-built by
roadmu.fmi.cross_compile (zig's C compiler from the ziglang package; mingw-w64 for win64 without it):
every C FMU ships one per platform of its FMI version, each in its platform's format (PE32+ x86-64
DLL; Mach-O x86_64 or arm64 dylib), exporting every function of the FMI headers and nothing else and
importing nothing beyond the platform's C runtime; the Python FMUs' win64 guard the same; and, under
wine, the win64 DLLs give the linux64 binary's outputs through the same small C host (dll_host.c).

The formats are read with pefile and macholib (PyPI) rather than a parser of our own. Skipped with
the reason where the cross compiler or wine is missing; the wine prefix lives in build/wine-prefix so
only the first run pays for creating it.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pefile
import pytest
from macholib import mach_o
from macholib.MachO import MachO
from macholib.SymbolTable import SymbolTable

from roadmu.cosim import simulate_scenario
from roadmu.fmi import cross_compile, pythonfmu_guard
from roadmu.fmi.c_fmu import FMI_HEADERS
from roadmu.fmi.cross_compile import DARWIN64, DARWIN_ARM64, LINUX64, PLATFORMS, WIN64, Platform
from roadmu.fmi.interface import load_interface
from roadmu.fmi.pythonfmu_guard import PYTHON_SUFFIX, guard_sources
from roadmu.paths import BUILD_DIR, REPO_ROOT
from roadmu.scenarios.catalogue import get_scenario

HOST_SOURCE = REPO_ROOT / "tests" / "dll_host.c"
# (FMU file in the build folder, its FMI version)
C_FMUS = (
    *(
        (f"{name}.fmu", "2.0")
        for name in ("VehicleDynamics", "EmptyC", "FrictionEstimatorNative", "DriverInputs")
    ),
    *((f"fmi3/{name}.fmu", "3.0") for name in ("VehicleDynamics", "FrictionEstimatorNative")),
)
PYTHON_FMUS = ("FrictionEstimator.fmu", "EmptyPython.fmu", "FrictionEstimatorModelBased.fmu")
FOREIGN = (WIN64, DARWIN64, DARWIN_ARM64)
# Windows: zig links the Universal C Runtime (api-ms-win-crt-*), mingw-w64 msvcrt.dll.
WINDOWS_RUNTIME = re.compile(r"(kernel32|msvcrt|api-ms-win-crt-\w+-l1-1-0)\.dll", re.IGNORECASE)
MACOS_RUNTIME = {"/usr/lib/libSystem.B.dylib"}
# Symbols the macOS linker defines in every dylib (the image header, the C runtime's handle).
MACOS_LINKER_SYMBOLS = {"__mh_dylib_header", "___dso_handle"}
MACHO_CPU = {DARWIN64: "x86_64", DARWIN_ARM64: "ARM64"}
# mingw's libm and glibc's round some of sin/atan/exp/tanh differently in the last bit, so the outputs
# are not bit-identical: on split_25, measured, 99.5 % of the vehicle's and 64 % of the estimator's
# values are equal and the largest difference is 1.4e-14 (vx, m/s).
TOLERANCE = 1e-12


def _needs(platform: Platform):
    return pytest.mark.skipif(
        cross_compile.compiler_for(platform) is None,
        reason=f"no compiler for {platform.name} (pip install ziglang): FMUs ship without its binaries",
    )


needs_wine = pytest.mark.skipif(
    shutil.which("wine") is None, reason="wine not installed (apt-get install wine64)"
)


def _header_functions(header: str) -> set[str]:
    """The functions an FMI header declares (``fmi2FooTYPE fmi2Foo;``), for FMI 2 without the Model
    Exchange block (a Co-Simulation FMU need not have it); FMI 3 requires every one."""
    text = (FMI_HEADERS / header).read_text()
    if header.startswith("fmi2"):
        before, after = text.rsplit("Functions for FMI2 for Model Exchange", 1)
        text = before + after.split("Functions for FMI2 for Co-Simulation", 1)[1]
    return set(re.findall(r"FMI[23]_Export\s+\w+TYPE\s+(fmi[23]\w+)\s*;", text))


FMI_FUNCTIONS = {"2.0": _header_functions("fmi2Functions.h"), "3.0": _header_functions("fmi3Functions.h")}


def test_the_function_lists_are_the_standards():
    assert len(FMI_FUNCTIONS["2.0"]) == 34  # the FMI 2.0 common and Co-Simulation functions
    assert len(FMI_FUNCTIONS["3.0"]) == 75  # FMI 3.0: every function, whichever interface type


def _binary(fmu: Path, platform: Platform, version: str) -> bytes:
    name = fmu.stem
    with zipfile.ZipFile(fmu) as archive:
        return archive.read(f"binaries/{platform.folder(version)}/{name}{platform.suffix}")


def _pe(data: bytes) -> tuple[set[str], set[str]]:
    """(exported names, imported DLL names) of a PE32+ x86-64 DLL."""
    pe = pefile.PE(data=data)
    assert pe.FILE_HEADER.Machine == pefile.MACHINE_TYPE["IMAGE_FILE_MACHINE_AMD64"]
    assert pe.OPTIONAL_HEADER.Magic == pefile.OPTIONAL_HEADER_MAGIC_PE_PLUS
    assert pe.is_dll()
    exports = {symbol.name.decode() for symbol in pe.DIRECTORY_ENTRY_EXPORT.symbols}
    imports = {entry.dll.decode() for entry in pe.DIRECTORY_ENTRY_IMPORT}
    return exports, imports


def _macho(data: bytes, platform: Platform, tmp_path: Path) -> tuple[set[str], set[str], str]:
    """(exported C names, linked libraries, install name) of a 64-bit Mach-O dylib for ``platform``."""
    path = tmp_path / "library.dylib"
    path.write_bytes(data)
    macho = MachO(str(path))
    assert len(macho.headers) == 1  # one architecture per folder, not a universal binary
    header = macho.headers[0]
    assert header.header.magic == mach_o.MH_MAGIC_64 and header.header.filetype == mach_o.MH_DYLIB
    assert mach_o.CPU_TYPE_NAMES[header.header.cputype] == MACHO_CPU[platform]
    symbols = {name.decode() for _, name in SymbolTable(macho, header).extdefsyms}
    exports = {name[1:] for name in symbols - MACOS_LINKER_SYMBOLS}  # C names carry a leading _
    names = {mach_o.LC_LOAD_DYLIB: set(), mach_o.LC_ID_DYLIB: set()}
    for load, _, data in header.commands:
        if load.cmd in names:
            names[load.cmd].add(data.rstrip(b"\0").decode())
    (install_name,) = names[mach_o.LC_ID_DYLIB]
    return exports, names[mach_o.LC_LOAD_DYLIB], install_name


@pytest.mark.skipif(
    not cross_compile.has_zig(), reason="ziglang not installed: FMUs ship linux binaries only"
)
@pytest.mark.parametrize("fmu, version", C_FMUS)
def test_every_c_fmu_ships_a_binary_for_every_platform(fmu_dir, fmu, version):
    name = Path(fmu).stem
    with zipfile.ZipFile(fmu_dir / fmu) as archive:
        binaries = {n for n in archive.namelist() if n.startswith("binaries/")}
    expected = {f"binaries/{p.folder(version)}/{name}{p.suffix}" for p in PLATFORMS if p.folder(version)}
    assert binaries == expected
    assert len(expected) == {"2.0": 3, "3.0": 4}[version]


@_needs(WIN64)
@pytest.mark.parametrize("fmu, version", C_FMUS)
def test_every_dll_exports_the_fmi_functions_and_imports_only_the_c_runtime(fmu_dir, fmu, version):
    exports, imports = _pe(_binary(fmu_dir / fmu, WIN64, version))
    assert exports == FMI_FUNCTIONS[version], sorted(exports ^ FMI_FUNCTIONS[version])
    assert all(WINDOWS_RUNTIME.fullmatch(dll) for dll in imports), sorted(imports)


@_needs(WIN64)
@pytest.mark.parametrize("fmu", PYTHON_FMUS)
def test_the_python_fmus_win64_guard_exports_the_fmi2_functions(fmu_dir, fmu):
    name = Path(fmu).stem
    with zipfile.ZipFile(fmu_dir / fmu) as archive:
        guard = archive.read(f"binaries/win64/{name}.dll")
        assert f"binaries/win64/{name}{PYTHON_SUFFIX}.dll" in archive.namelist()
        assert not any(n.startswith("binaries/darwin") for n in archive.namelist())  # pythonfmu has none
    exports, imports = _pe(guard)
    assert exports == FMI_FUNCTIONS["2.0"], sorted(exports ^ FMI_FUNCTIONS["2.0"])
    assert all(WINDOWS_RUNTIME.fullmatch(dll) for dll in imports), sorted(imports)


@pytest.mark.parametrize(
    "fmu, version, platform",
    [(f, v, p) for f, v in C_FMUS for p in (DARWIN64, DARWIN_ARM64) if p.folder(v)],
    ids=lambda x: x.fmi3_dir if isinstance(x, Platform) else str(x),
)
def test_every_dylib_exports_the_fmi_functions_and_links_only_libsystem(
    fmu_dir, fmu, version, platform, tmp_path
):
    if cross_compile.compiler_for(platform) is None:
        pytest.skip(f"no compiler for {platform.name} (pip install ziglang)")
    exports, dylibs, install_name = _macho(_binary(fmu_dir / fmu, platform, version), platform, tmp_path)
    assert exports == FMI_FUNCTIONS[version], sorted(exports ^ FMI_FUNCTIONS[version])
    assert dylibs <= MACOS_RUNTIME, sorted(dylibs)
    assert install_name == f"{Path(fmu).stem}.dylib"  # not the staging folder's path


@pytest.mark.skipif(
    not cross_compile.has_zig(), reason="ziglang not installed: FMUs ship linux binaries only"
)
@pytest.mark.parametrize("fmu, version", [C_FMUS[0], C_FMUS[4]], ids=["fmi2", "fmi3"])
def test_the_build_lines_in_sources_give_the_shipped_foreign_binaries(fmu_dir, fmu, version, tmp_path):
    """sources/BUILD.txt's line of each foreign platform, run in the extracted sources/, rebuilds that
    platform's binary byte for byte: the FMU can be rebuilt from what it ships."""
    with zipfile.ZipFile(fmu_dir / fmu) as archive:
        archive.extractall(tmp_path)
    sources = tmp_path / "sources"
    lines = re.findall(
        r"^# binaries/([\w-]+): python (.+)$", (sources / "BUILD.txt").read_text(), re.MULTILINE
    )
    assert [folder for folder, _ in lines] == [p.folder(version) for p in FOREIGN if p.folder(version)]
    for folder, command in lines:
        env = {**os.environ, "ZIG_LOCAL_CACHE_DIR": str(tmp_path / "zig-cache")}  # not the global cache
        built = subprocess.run(
            f"{sys.executable} {command}", shell=True, cwd=sources, capture_output=True, text=True, env=env
        )
        assert built.returncode == 0, built.stderr
        (shipped,) = (tmp_path / "binaries" / folder).iterdir()
        assert (sources / shipped.name).read_bytes() == shipped.read_bytes(), folder


def test_a_build_without_cross_compilers_ships_linux_and_says_once_how_to_get_the_rest(monkeypatch, capsys):
    monkeypatch.setattr(cross_compile, "has_zig", lambda: False)
    monkeypatch.setattr(shutil, "which", lambda name: None)
    monkeypatch.setattr(cross_compile, "_warned", set())
    assert cross_compile.available() == (LINUX64,)
    assert cross_compile.available() == (LINUX64,)
    err = capsys.readouterr().err
    assert err.count("build: no compiler for win64, darwin64, aarch64-darwin") == 1
    assert "pip install ziglang" in err


def test_without_a_windows_compiler_the_python_fmus_keep_pythonfmus_dll_and_say_so_once(monkeypatch, capsys):
    monkeypatch.setattr(cross_compile, "has_zig", lambda: False)
    monkeypatch.setattr(shutil, "which", lambda name: None)
    monkeypatch.setattr(pythonfmu_guard, "_warned_unguarded", [])
    interface = load_interface(REPO_ROOT / "fmu_src" / "EmptyPython" / "interface.toml")
    shipped = {"binaries/linux64/EmptyPython.so": b"linux", "binaries/win64/EmptyPython.dll": b"windows"}
    for _ in range(2):
        files = pythonfmu_guard.guard_binaries(shipped, "EmptyPython", guard_sources(interface), "{guid}")
        assert files["binaries/win64/EmptyPython.dll"] == b"windows"  # unguarded, under its usual name
        assert files[f"binaries/linux64/EmptyPython{PYTHON_SUFFIX}.so"] == b"linux"
        assert files["binaries/linux64/EmptyPython.so"].startswith(b"\x7fELF")  # the guard
    err = capsys.readouterr().err
    assert err.count("the pythonfmu FMUs keep pythonfmu's unguarded win64 DLL (pip install ziglang") == 1


def test_without_zig_mingw_builds_win64(monkeypatch):
    monkeypatch.setattr(cross_compile, "has_zig", lambda: False)
    monkeypatch.setattr(shutil, "which", lambda name: f"/usr/bin/{name}")
    assert cross_compile.compiler_for(WIN64) is cross_compile.MINGW
    assert cross_compile.compiler_for(DARWIN64) is None


@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> dict[str, Path]:
    """dll_host.c built for linux (gcc) and for Windows (the win64 cross compiler)."""
    folder = tmp_path_factory.mktemp("hosts")
    built = {}
    for platform, out, libs in ((LINUX64, "host", ["-ldl"]), (WIN64, "host.exe", [])):
        compiler = cross_compile.compiler_for(platform)
        command = [*compiler.command, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{FMI_HEADERS}"]
        result = subprocess.run(
            [*command, str(HOST_SOURCE), "-o", str(folder / out), *libs], capture_output=True, text=True
        )
        assert result.returncode == 0, result.stderr
        built[platform.name] = folder / out
    return built


@pytest.fixture(scope="module")
def traces(fmu_dir):
    """Input traces per FMU: the catalogue run's driver inputs and its recorded vehicle outputs."""
    scenario = get_scenario("split_25")
    run = simulate_scenario(
        scenario, fmu_dir / "VehicleDynamics.fmu", [fmu_dir / "FrictionEstimatorNative.fmu"]
    )
    driver = scenario.input_array()
    return {
        "VehicleDynamics": {n: driver[n] for n in ("time", "p_demand", "throttle", "steer")},
        "FrictionEstimatorNative": {n: run[n] for n in run.dtype.names},
    }


def _wine(program: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    """``program ARGS`` (a Windows executable) under wine in ``cwd``, with the tests' wine prefix."""
    prefix = BUILD_DIR / "wine-prefix"
    prefix.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all"}
    command = ["wine", str(program), *args]
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


@_needs(WIN64)
@needs_wine
def test_the_win64_guard_under_wine_refuses_a_wrong_guid_and_fails_instantiate_cleanly(
    fmu_dir, hosts, tmp_path
):
    """The guard's Windows code runs: its call rules judge fmi2Instantiate first, then it looks for
    pythonfmu's DLL beside itself; wine has no Windows Python, so that fails with a message, no crash."""
    name = "FrictionEstimator"
    fmu = fmu_dir / f"{name}.fmu"
    folder = tmp_path / "binaries" / "win64"
    folder.mkdir(parents=True)
    with zipfile.ZipFile(fmu) as archive:
        for library in (f"{name}.dll", f"{name}{PYTHON_SUFFIX}.dll"):
            (folder / library).write_bytes(archive.read(f"binaries/win64/{library}"))
    (folder / "trace.csv").write_text("time,u\n0,0\n0.001,0\n")
    guid = fmpy.read_model_description(str(fmu)).guid
    wrong = _wine(hosts["win64"], f"{name}.dll", "{wrong}", "trace.csv", "out.csv", "0", "0", cwd=folder)
    assert wrong.returncode == 1, wrong.stderr[-2000:]  # the host's "instantiate failed", not a crash
    assert f"fmi2Instantiate: GUID {{wrong}} does not match this binary ({guid})" in wrong.stderr
    right = _wine(hosts["win64"], f"{name}.dll", guid, "trace.csv", "out.csv", "0", "0", cwd=folder)
    assert right.returncode == 1, right.stderr[-2000:]
    assert "logStatusError: fmi2Instantiate: " in right.stderr and "GUID" not in right.stderr


@_needs(WIN64)
@needs_wine
@pytest.mark.parametrize("name", ("VehicleDynamics", "FrictionEstimatorNative"))
def test_the_dll_under_wine_gives_the_linux_outputs(fmu_dir, traces, hosts, name, tmp_path):
    fmu = fmu_dir / f"{name}.fmu"
    md = fmpy.read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    trace = traces[name]
    np.savetxt(
        tmp_path / "trace.csv",
        np.column_stack([trace[n] for n in ["time", *inputs]]),
        delimiter=",",
        header=",".join(["time", *inputs]),
        comments="",
        fmt="%.17g",
    )
    with zipfile.ZipFile(fmu) as archive:
        (tmp_path / f"{name}.so").write_bytes(archive.read(f"binaries/linux64/{name}.so"))
    dll = tmp_path / f"{name}.dll"
    dll.write_bytes(_binary(fmu, WIN64, "2.0"))
    vrs = [",".join(str(refs[n]) for n in names) for names in (inputs, outputs)]
    linux = subprocess.run(
        [str(hosts["linux64"]), str(tmp_path / f"{name}.so"), md.guid, "trace.csv", "linux.csv", *vrs],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert linux.returncode == 0, linux.stderr[-2000:]
    windows = _wine(hosts["win64"], dll.name, md.guid, "trace.csv", "windows.csv", *vrs, cwd=tmp_path)
    assert windows.returncode == 0, windows.stderr[-2000:]
    assert windows.stdout.split()[-2:] == linux.stdout.split()[-2:] == [str(len(trace["time"]) - 1), "steps"]
    ours = np.loadtxt(tmp_path / "windows.csv", delimiter=",", ndmin=2)
    theirs = np.loadtxt(tmp_path / "linux.csv", delimiter=",", ndmin=2)
    assert ours.shape == theirs.shape == (len(trace["time"]) - 1, 1 + len(outputs))
    assert np.ptp(theirs[:, 1:], axis=0).max() > 0.1  # the outputs move, so the comparison means something
    np.testing.assert_allclose(ours, theirs, rtol=TOLERANCE, atol=TOLERANCE)
