"""roadmu.cosim.executors' blob files: a worker's copy of an FMU it was sent as bytes. Every item of a map
runs once and comes back by index; the copy lies in the user's roadmu cache folder under the SHA-256
of its bytes, one file per machine however many workers (and maps) use it, so no worker leaves a
folder behind when it is killed (as Ray's shutdown does)."""

from __future__ import annotations

import hashlib
from pathlib import Path

from roadmu.cosim.executors import blob_file, map_unordered

DATA = b"not really an FMU"


def blob_path_task(item: int, blobs) -> tuple[int, str]:
    """A task (top-level, so spawned workers import it): this worker's file of blob "fmu"."""
    path = blob_file("fmu", blobs)
    assert path.read_bytes() == DATA
    return item * item, str(path)


def test_every_worker_uses_one_content_addressed_copy_in_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ROADMU_CACHE_DIR", str(tmp_path))  # inherited by the spawned workers
    results = dict(map_unordered(blob_path_task, list(range(6)), {"fmu": DATA}, jobs=2))
    assert {index: square for index, (square, _) in results.items()} == {i: i * i for i in range(6)}
    paths = {path for _, path in results.values()}
    expected = tmp_path / "blobs" / f"{hashlib.sha256(DATA).hexdigest()}.fmu"
    assert paths == {str(expected)}
    written = expected.stat().st_mtime_ns
    again = dict(map_unordered(blob_path_task, [7], {"fmu": DATA}, jobs=1))
    assert again[0][1] == str(expected) and expected.stat().st_mtime_ns == written  # reused, not rewritten
    assert sorted(p.name for p in Path(tmp_path, "blobs").iterdir()) == [expected.name]  # no partial files
