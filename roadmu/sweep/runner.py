"""Running a sweep's cases where the executor says, with a cache that makes reruns resume.

Every finished case is written as ``OUT/cases/<key>.json`` (its content and metrics, written to a
temporary file and renamed, so a file is whole or absent) by this process as the result arrives.
A run first reads the cases already there and submits only the missing ones, each key once; an
interrupted sweep (Ctrl-C, a dead worker, a lost cluster) therefore resumes where it stopped, and
a task Ray retried after its worker died still yields one file. The table is always built from the
case files, so a resumed sweep's table equals a clean run's.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from roadmu.cosim.executors import map_unordered
from roadmu.sweep.case import METRICS, Case, run_case
from roadmu.sweep.spec import Sweep


@dataclass
class SweepRun:
    """The table (one dict per row of ``sweep.rows``) and how many cases ran now or came cached."""

    rows: list[dict]
    ran: int
    cached: int


def case_path(out: Path, key: str) -> Path:
    return out / "cases" / f"{key}.json"


def _load(path: Path, key: str) -> dict | None:
    """The metrics of a cached case; None if absent or not a whole case file of this key."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return (
        data["metrics"] if data.get("key") == key and set(data.get("metrics", {})) == set(METRICS) else None
    )


def _store(out: Path, key: str, case: Case, metrics: dict) -> None:
    path = case_path(out, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as stream:
        json.dump({"key": key, "case": case.content(), "metrics": metrics}, stream, indent=1)
        temporary = Path(stream.name)
    os.replace(temporary, path)


def run_sweep(
    sweep: Sweep,
    out: Path,
    executor: str = "local",
    jobs: int = 2,
    address: str | None = None,
    progress: bool = True,
    runner: Callable = run_case,
) -> SweepRun:
    """Run the cases of ``sweep`` not yet cached in ``out`` and return the whole table.

    ``runner(case, fmu_bytes) -> metrics`` runs one case in a worker (tests wrap it).
    """
    out = Path(out)
    results = {key: _load(case_path(out, key), key) for key in sweep.cases}
    missing = [key for key, metrics in results.items() if metrics is None]
    cached = len(results) - len(missing)
    if missing:
        blobs = sweep.fmu_bytes()
        items = [sweep.cases[key] for key in missing]
        bar = tqdm(total=len(results), initial=cached, unit="case", desc="sweep", disable=not progress)
        try:
            for index, metrics in map_unordered(runner, items, blobs, executor, jobs, address):
                key = missing[index]
                _store(out, key, sweep.cases[key], metrics)
                results[key] = metrics
                bar.update()
        finally:
            bar.close()
    rows = []
    for row in sweep.rows:
        axis = sweep.axes[row.axis]
        rows.append(
            {
                "axis": axis.target,
                "value": row.value,
                "scenario": row.scenario,
                "kind": row.kind,
                "estimator": row.estimator,
                **results[row.key],
                "case": row.key,
            }
        )
    return SweepRun(rows, ran=len(missing), cached=cached)
