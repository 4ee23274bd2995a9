"""roadmu.cosim.batch's worker following: progress lines on stdout, error output read as it comes (a worker
whose warnings fill the pipe still finishes), a failing worker's error output returned."""

from __future__ import annotations

import subprocess
import sys
import threading

from roadmu.cosim.batch import _follow

# A worker that writes 300 kB of warnings to stderr, more than a pipe holds, before its progress line.
NOISY = "import sys\nfor i in range(3000): print('warning: ' + 'x' * 90, file=sys.stderr)\nprint('run_a')"


def follow_within(codes: list[str], seconds: float = 60.0) -> list[str]:
    """_follow on workers running ``codes``; fails (instead of hanging) if they do not finish in time."""
    workers = [
        subprocess.Popen(
            [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for code in codes
    ]
    outcome: list[list[str]] = []
    follower = threading.Thread(
        target=lambda: outcome.append(_follow(workers, {"run_a": 1.0}, progress=False))
    )
    follower.start()
    follower.join(timeout=seconds)
    for worker in workers:
        worker.kill()  # a blocked worker: its pipes close and the follower ends
    follower.join()
    assert outcome and not any(w.returncode == -9 for w in workers), (
        "the workers blocked on their error output"
    )
    return outcome[0]


def test_a_worker_whose_warnings_fill_the_pipe_still_finishes():
    assert follow_within([NOISY, NOISY]) == []


def test_a_failing_worker_returns_the_end_of_its_error_output():
    errors = follow_within([NOISY + "\nsys.exit('the vehicle FMU failed at t = 1 s')"])
    assert len(errors) == 1 and errors[0].endswith("the vehicle FMU failed at t = 1 s")
    assert len(errors[0]) <= 6000
