"""Write an FMU archive reproducibly (sorted entries, fixed timestamps and permissions), and hash
what defines its behaviour (:func:`behaviour_digest`).

The same files give a byte-identical .fmu, so a build's hash (and its content GUID) only changes
when its content does.
"""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

ZIP_DATE = (2026, 1, 1, 0, 0, 0)
# The folders of the binaries that run here (FMI 2, FMI 3): what a binary-only FMU is hashed by.
HOST_BINARIES = ("binaries/linux64/", "binaries/x86_64-linux/")


def write_fmu_archive(path: Path, files: dict[str, bytes]) -> Path:
    """Zip ``files`` (archive name -> bytes) into ``path``; return it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, files[name])
    return path


def behaviour_digest(path: Path) -> bytes:
    """SHA-256 of the entries of the FMU at ``path`` that define what it computes: modelDescription.xml,
    sources/ (with the compile line), resources/ and whatever else it ships, but no documentation/
    and no binaries/, which are compiled from the sources: another compiler or another platform's
    binary does not change it. An FMU without sources/ is hashed with its binaries for this
    platform (:data:`HOST_BINARIES`), the only definition of it there is."""
    with zipfile.ZipFile(path) as archive:
        names = sorted(info.filename for info in archive.infolist() if not info.is_dir())
        has_sources = any(name.startswith("sources/") for name in names)
        digest = hashlib.sha256()
        for name in names:
            if name.startswith("documentation/"):
                continue
            if name.startswith("binaries/") and (has_sources or not name.startswith(HOST_BINARIES)):
                continue
            digest.update(name.encode() + b"\0" + hashlib.sha256(archive.read(name)).digest())
    return digest.digest()
