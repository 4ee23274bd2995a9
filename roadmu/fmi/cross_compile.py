"""Which compiler builds an FMU's shared library for which FMI platform, and how to call it.

Every C library of the project (the C FMUs and the guard in front of pythonfmu's library) is compiled
by one compiler call per platform in a staging folder with relative file names:

- linux64 (FMI 3: x86_64-linux), the host: gcc;
- win64 (x86_64-windows), darwin64 (x86_64-darwin) and aarch64-darwin (FMI 3 only; FMI 2 names no
  arm64 macOS platform): zig's C compiler from the PyPI package ``ziglang`` (``pip install ziglang``,
  in the ``test`` and ``cross`` extras), which brings the Windows and macOS C runtime headers and
  libraries itself;
- win64 again with mingw-w64 (Debian gcc-mingw-w64-x86-64) where ziglang is not installed.

A build that lacks a compiler ships the platforms it has and says once, on stderr, what is missing
and how to get it (:func:`warn_missing`). zig keeps its compiled C runtimes in its global cache
(``~/.cache/zig``, or ``ZIG_GLOBAL_CACHE_DIR``): the first Windows build of a machine pays for it
(one to four minutes here), later builds take about a second per library. Both compilers give
byte-identical libraries for the same sources (no PE timestamp, no symbol table naming the staging
folder); see docs/toolchain.md.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

MINGW_GCC = "x86_64-w64-mingw32-gcc"
ZIG_PACKAGE = "ziglang"
# Warnings are errors on every platform: the sources compile cleanly with gcc, mingw and zig alike.
COMMON_FLAGS = ("-std=c99", "-O2", "-shared", "-Wall", "-Wextra", "-Werror")


@dataclass(frozen=True)
class Platform:
    """One platform an FMU ships a library for: its ``binaries/`` folder in FMI 2 (None: FMI 2 has
    none) and FMI 3, the library's suffix and zig's target triple (None: the host, built with gcc)."""

    fmi2_dir: str | None
    fmi3_dir: str
    suffix: str
    zig_target: str | None

    @property
    def name(self) -> str:
        """The platform's name in messages: its FMI 2 folder where it has one, else its FMI 3 folder."""
        return self.fmi2_dir or self.fmi3_dir

    def folder(self, fmi_version: str) -> str | None:
        """The ``binaries/`` subfolder for ``fmi_version`` ("2.0" or "3.0"); None if it has none."""
        return self.fmi3_dir if fmi_version.startswith("3") else self.fmi2_dir


LINUX64 = Platform("linux64", "x86_64-linux", ".so", None)
WIN64 = Platform("win64", "x86_64-windows", ".dll", "x86_64-windows-gnu")
DARWIN64 = Platform("darwin64", "x86_64-darwin", ".dylib", "x86_64-macos")
DARWIN_ARM64 = Platform(None, "aarch64-darwin", ".dylib", "aarch64-macos")
PLATFORMS = (LINUX64, WIN64, DARWIN64, DARWIN_ARM64)
HOST = (LINUX64,)


@dataclass(frozen=True)
class Compiler:
    """A C compiler for one platform: the command that starts it and the flags and libraries every
    library it builds needs beyond :data:`COMMON_FLAGS`."""

    command: tuple[str, ...]
    flags: tuple[str, ...]
    libs: tuple[str, ...]

    def line(
        self, sources: Sequence[str], out: str, flags: Sequence[str] = (), libs: Sequence[str] = ()
    ) -> list[str]:
        """The command that compiles ``sources`` (in the current folder) into the library ``out``
        (a path; a macOS library's install name is its file name alone, as in the FMU)."""
        if out.endswith(".dylib"):
            flags = (*flags, f"-Wl,-install_name,{Path(out).name}")
        return [
            *self.command,
            *COMMON_FLAGS,
            *self.flags,
            *flags,
            "-I.",
            *sources,
            "-o",
            out,
            *self.libs,
            *libs,
        ]


GCC = Compiler(("gcc",), ("-fPIC",), ("-lm",))
# zig: -s leaves out the symbol table and the PDB, which name the staging folder; its linker writes no
# timestamp. The C runtime comes from zig itself (Windows: the UCRT, api-ms-win-crt-*), libm included.
# macOS: only the FMI functions (FMI2_Export/FMI3_Export) are exported, as the DLL's dllexport does.
ZIG_FLAGS = {
    WIN64: ("-s",),
    DARWIN64: ("-s", "-fvisibility=hidden"),
    DARWIN_ARM64: ("-s", "-fvisibility=hidden"),
}
# mingw-w64: no PE timestamp (reproducible), no symbol table (it names the staging folder), libgcc in.
MINGW = Compiler((MINGW_GCC,), ("-s", "-static-libgcc", "-Wl,--no-insert-timestamp"), ("-lm",))
_warned: set[str] = set()


def has_zig() -> bool:
    """True if the ``ziglang`` package is importable by this Python."""
    return importlib.util.find_spec(ZIG_PACKAGE) is not None


def zig_compiler(platform: Platform, python: str = sys.executable) -> Compiler:
    """zig's C compiler for ``platform`` from the ``ziglang`` package (``python -m ziglang cc -target
    ...``), run by ``python`` (this interpreter; the build instructions in an FMU say ``python``)."""
    return Compiler(
        (python, "-m", ZIG_PACKAGE, "cc", "-target", str(platform.zig_target)), ZIG_FLAGS[platform], ()
    )


def compiler_for(platform: Platform) -> Compiler | None:
    """The compiler that builds ``platform``'s libraries here: gcc for the host, zig for the others,
    mingw-w64 for win64 without zig; None if none is installed."""
    if platform.zig_target is None:
        return GCC
    if has_zig():
        return zig_compiler(platform)
    if platform is WIN64 and shutil.which(MINGW_GCC):
        return MINGW
    return None


def available(platforms: Sequence[Platform] = PLATFORMS) -> tuple[Platform, ...]:
    """The ``platforms`` a compiler is installed for; says once (:func:`warn_missing`) which are not."""
    found = tuple(p for p in platforms if compiler_for(p) is not None)
    warn_missing([p for p in platforms if p not in found])
    return found


def warn_missing(missing: Sequence[Platform]) -> None:
    """Say once per process, on stderr, which platforms get no library and how to build them."""
    names = [p.name for p in missing if p.name not in _warned]
    if not names:
        return
    _warned.update(names)
    print(
        f"build: no compiler for {', '.join(names)}: the FMUs ship without those binaries "
        f"(pip install {ZIG_PACKAGE}, or roadmu[cross], builds every platform)",
        file=sys.stderr,
    )


def compile_library(
    platform: Platform,
    work: Path,
    sources: Sequence[str],
    out: str,
    flags: Sequence[str] = (),
    libs: Sequence[str] = (),
) -> bytes:
    """Compile ``sources`` (file names in the staging folder ``work``) into the library ``out`` (in
    ``work/<platform name>/``, so that the platforms can be built side by side) for ``platform`` and
    return its bytes. ``flags`` and ``libs`` are added for this library (gcc only: the cross
    compilers bring what they need). Raises RuntimeError with the compiler's messages."""
    compiler = compiler_for(platform)
    if compiler is None:
        raise RuntimeError(f"no compiler for {platform.name}: pip install {ZIG_PACKAGE}")
    env = None
    if compiler is not GCC:
        flags, libs = (), ()
        # zig's objects of this library in the staging folder (deleted with it): the global cache keeps
        # only the C runtimes, so it does not grow by a copy of every build.
        env = {**os.environ, "ZIG_LOCAL_CACHE_DIR": str(work / f".zig-cache-{platform.name}")}
    (work / platform.name).mkdir(exist_ok=True)
    command = compiler.line(sources, f"{platform.name}/{out}", flags, libs)
    result = subprocess.run(command, capture_output=True, text=True, cwd=work, env=env)
    if result.returncode != 0:
        raise RuntimeError(f"{platform.name} build failed in {work}:\n{' '.join(command)}\n{result.stderr}")
    return (work / platform.name / out).read_bytes()


def compile_libraries(
    platforms: Sequence[Platform],
    work: Path,
    sources: Sequence[str],
    stem: str,
    flags: Sequence[str] = (),
    libs: Sequence[str] = (),
) -> dict[Platform, bytes]:
    """:func:`compile_library` of ``sources`` into ``<stem><suffix>`` for each of ``platforms``, the
    compilers running side by side (one per core): the library of each platform."""
    jobs = max(1, min(len(platforms), os.cpu_count() or 1))
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {
            p: pool.submit(compile_library, p, work, sources, f"{stem}{p.suffix}", flags, libs)
            for p in platforms
        }
        return {p: future.result() for p, future in futures.items()}
