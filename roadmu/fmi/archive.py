"""Write an FMU archive reproducibly: sorted entries, fixed timestamps and permissions.

The same files give a byte-identical .fmu, so a build's hash (and its content GUID) only changes
when its content does.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

ZIP_DATE = (2026, 1, 1, 0, 0, 0)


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
