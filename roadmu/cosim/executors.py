"""Where independent simulation tasks run: a local process pool, or Ray (one machine or a cluster).

One call, ``map_unordered(function, items, blobs, ...)``, yields ``(index, result)`` as tasks
finish, whatever runs them. ``function(item, blobs)`` is a top-level function of an importable
module; ``blobs`` maps names to bytes every task needs (the FMU files), so that no task depends on
a path that exists only on the submitting machine.

- ``local``: a ``concurrent.futures.ProcessPoolExecutor`` of ``jobs`` spawned processes (fresh
  interpreters: pythonfmu FMUs share their host's sys.modules, so the caller never loads one); the
  blobs go to each process once, through its initializer. A process that dies ends the map with
  ``ExecutorError`` (results already yielded are kept by the caller).
- ``ray``: Ray schedules, transfers and retries; nothing here queues or polls sockets. The blobs
  are put into the object store once (``ray.put``) and each task receives them as arguments; a
  task whose worker process dies is run again, up to ``max_retries`` times (Ray's own retry of
  system failures; an exception raised by the task itself is not retried but reported).
  ``address=None`` starts a local Ray with ``jobs`` CPUs unless this process is already connected;
  ``address="auto"`` or ``"ray://head:10001"`` joins an existing cluster (the README says how).

Processes that run tasks end through roadmu.fmi.pythonfmu_exit (``worker_exit_handler``): pythonfmu
0.7.0 can crash in its exit-time finaliser.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import hashlib
import multiprocessing
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from roadmu.paths import user_cache_dir

EXECUTORS = ("local", "ray")
MAX_RETRIES = 3

TaskFunction = Callable[[Any, Mapping[str, bytes]], Any]


class ExecutorError(RuntimeError):
    """Tasks could not be run (a dead worker, Ray missing or unreachable); the message says why."""


class TaskError(RuntimeError):
    """A task raised; the message quotes its error."""


_blobs: dict[str, bytes] = {}
_exit_handlers: list[Callable[[], None]] = []
_exit_registered = False


def on_worker_exit(handler: Callable[[], None]) -> None:
    """Run ``handler`` when this worker process ends (before the pythonfmu-safe exit)."""
    global _exit_registered
    _exit_handlers.append(handler)
    if not _exit_registered:
        atexit.register(_worker_exit)
        _exit_registered = True


def _worker_exit() -> None:
    from roadmu.fmi import pythonfmu_exit

    for handler in reversed(_exit_handlers):
        handler()
    pythonfmu_exit.finish(0)


_blob_paths: dict[str, Path] = {}  # this process's blob files, by blob name


def blob_file(name: str, blobs: Mapping[str, bytes], suffix: str = ".fmu") -> Path:
    """This machine's file of blob ``name``, shared by every worker process on it: written once
    (atomically) into ``blobs/`` of the user's roadmu cache folder under the SHA-256 of its bytes, and
    kept there like the FMU builds beside it. (Per-process temporary folders were left behind whenever
    Ray ended its workers: ``ray.shutdown`` kills them without their exit handlers.)"""
    path = _blob_paths.get(name)
    if path is not None and path.exists():
        return path
    if name not in blobs:
        raise KeyError(f"{name} was not sent to the worker")
    data = blobs[name]
    folder = user_cache_dir() / "blobs"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{hashlib.sha256(data).hexdigest()}{suffix}"
    if not (path.exists() and path.stat().st_size == len(data)):
        partial = folder / f".{path.name}.{os.getpid()}.partial"
        partial.write_bytes(data)
        os.replace(partial, path)  # atomic: a concurrent reader sees the old file or the whole new one
    _blob_paths[name] = path
    return path


def _init_local(blobs: dict[str, bytes]) -> None:
    _blobs.clear()
    _blobs.update(blobs)


def _local_task(function: TaskFunction, item: Any) -> Any:
    return function(item, _blobs)


def _ray_task(function: TaskFunction, names: Sequence[str], item: Any, *blobs: bytes) -> Any:
    return function(item, dict(zip(names, blobs, strict=True)))


def map_unordered(
    function: TaskFunction,
    items: Sequence[Any],
    blobs: Mapping[str, bytes],
    executor: str = "local",
    jobs: int = 2,
    address: str | None = None,
    max_retries: int = MAX_RETRIES,
) -> Iterator[tuple[int, Any]]:
    """Run ``function(item, blobs)`` for every item; yield (index into ``items``, result) as each
    finishes (see the module doc). Stopping the iteration cancels what has not started."""
    if executor == "local":
        yield from _map_local(function, items, dict(blobs), jobs)
    elif executor == "ray":
        yield from _map_ray(function, items, dict(blobs), jobs, address, max_retries)
    else:
        raise ValueError(f"unknown executor {executor!r}; choose one of {', '.join(EXECUTORS)}")


def _map_local(
    function: TaskFunction, items: Sequence[Any], blobs: dict[str, bytes], jobs: int
) -> Iterator[tuple[int, Any]]:
    if not items:
        return
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=max(1, min(jobs, len(items))),
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_init_local,
        initargs=(blobs,),
    )
    try:
        futures = {pool.submit(_local_task, function, item): i for i, item in enumerate(items)}
        for future in concurrent.futures.as_completed(futures):
            try:
                result = future.result()
            except concurrent.futures.process.BrokenProcessPool:
                raise ExecutorError(
                    "a worker process died (killed, or crashed in an FMU); finished results are kept"
                ) from None
            except Exception as error:
                raise TaskError(f"{type(error).__name__}: {error}") from None
            yield futures[future], result
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def ray_session(jobs: int, address: str | None) -> Callable[[], None]:
    """Connect to Ray (see the module doc); return what ends the session this call started."""
    try:
        import ray
    except ImportError:
        raise ExecutorError('Ray is not installed; install the extra: pip install -e ".[ray]"') from None
    if ray.is_initialized():
        return lambda: None
    try:
        if address is None:
            ray.init(num_cpus=jobs, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
        else:
            ray.init(address=address, logging_level="ERROR")
    except (ConnectionError, RuntimeError, ValueError) as error:
        raise ExecutorError(
            f"cannot start or reach Ray at {address or 'a new local instance'}: {error}"
        ) from None
    return ray.shutdown


def _map_ray(
    function: TaskFunction,
    items: Sequence[Any],
    blobs: dict[str, bytes],
    jobs: int,
    address: str | None,
    max_retries: int,
) -> Iterator[tuple[int, Any]]:
    end_session = ray_session(jobs, address)
    import ray

    pending: dict = {}
    try:
        names = list(blobs)
        refs = [ray.put(blobs[name]) for name in names]
        task = ray.remote(num_cpus=1, max_retries=max_retries)(_ray_task)
        pending = {task.remote(function, names, item, *refs): i for i, item in enumerate(items)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                index = pending.pop(ref)
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayTaskError as error:
                    cause = error.cause if error.cause is not None else error
                    raise TaskError(f"{type(cause).__name__}: {cause}") from None
                except ray.exceptions.RayError as error:
                    raise ExecutorError(
                        f"Ray could not run a task ({max_retries} retries): {error}"
                    ) from None
                yield index, result
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        end_session()
