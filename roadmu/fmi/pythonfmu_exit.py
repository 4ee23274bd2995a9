"""End a process that loaded a pythonfmu FMU without running pythonfmu's exit-time finaliser.

pythonfmu 0.7.0's binary tears down its embedded-Python bookkeeping in a library destructor
(``finalizePythonInterpreter``, run by ``_dl_fini``) that reads an object the C++ exit handlers
have already freed. valgrind shows it on every such exit ("Invalid read ... 8 bytes inside a block
of size 128 free'd", allocated in ``pythonfmu::createInstance``); usually nothing happens, now and
then glibc aborts ("corrupted double-linked list") after all work is done, and the process exits
non-zero. The FMUs here have been freed by then and every file written, so a process that loaded
one ends with ``os._exit`` after flushing its streams: atexit handlers and library destructors are
skipped, the results and the exit code are kept.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

_loaded = False


def is_pythonfmu(unzipdir: str | Path) -> bool:
    """True if the extracted FMU in ``unzipdir`` was built with pythonfmu."""
    return (Path(unzipdir) / "resources" / "slavemodule.txt").exists()


def note_loaded(unzipdir: str | Path) -> None:
    """Remember that this process loaded the FMU extracted in ``unzipdir`` (if it is a pythonfmu one)."""
    global _loaded
    if is_pythonfmu(unzipdir):
        _loaded = True


def finish(code: int) -> int:
    """Return ``code``, or end the process with it at once if a pythonfmu FMU was loaded."""
    if not _loaded:
        return code
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
