"""Rolling-radius adaptation for input set 7: each wheel's slip while it rolls free, to subtract.

A rolling radius that differs from the calibrated ``wheel_radius`` by e (a worn or under-inflated
tyre, a load change; the foreign suite and the fleet hide up to 2 %) shifts the wheel's slip ratio
``(vx - omega R) / vx`` by about -e at every speed. Below the friction peak that offset is as large
as the difference between a snow and an asphalt tyre at the same utilised friction (about 0.01), so
the slip of set 7 is taken relative to the slip the wheel shows while it rolls free, as an ECU's
indirect tyre-pressure monitor does.

While the car is not braking, at least ``MIN_SPEED`` fast, and its mean acceleration over the buffer
(eq. 1's dVx) is within ``MAX_ACCEL`` (no drive slip of an accelerating car), each sample updates
the free-rolling slip of every wheel whose buffer is clean (its last N samples usable, so dVx is a
mean of real samples): the running mean of the first ``samples(sample_time)`` such
samples (``AVERAGE_TIME`` of cruising), then an exponential average with that many samples of
memory. During braking it is held, so the buffer mean of the slip minus it is the slip the tyre's
force makes. A wheel that never rolled free has 0 (no adaptation). Constants are the project's
choice (the paper calibrates nothing): 5 m/s keeps the wheel-speed resolution below 0.1 % of
slip; 2 s of cruise averages a 0.3 % per-sample noise to 0.02 %.
"""

from __future__ import annotations

import math

# Per-wheel zips run over four-wheel lists without strict= (pyproject.toml's per-file-ignores says why).
AVERAGE_TIME = 2.0  # s, memory of the free-rolling slip (samples: AVERAGE_TIME / sample_time)
MIN_SPEED = 5.0  # m/s, slower samples do not adapt (wheel-speed resolution)
MAX_ACCEL = 1.0  # m/s2, |dVx| above this does not adapt (drive or drag slip)


def samples(sample_time: float) -> int:
    """The number of samples the running mean grows to before it becomes exponential."""
    return max(1, math.floor(AVERAGE_TIME / sample_time + 0.5))  # as C's floor(x + 0.5)


def adapt(
    offset: list[float], count: list[int], slip: list[float], usable: list[bool], memory: int
) -> tuple[list[float], list[int]]:
    """One free-rolling sample: the wheels' new free-rolling slips [1] and sample counts.

    ``slip`` [1] this sample's slip ratio per wheel, ``usable`` the wheels that may adapt,
    ``memory`` from :func:`samples`. Plain Python on four numbers (cheaper than numpy here).
    """
    new_offset, new_count = [], []
    for mean, n, s, ok in zip(offset, count, slip, usable):
        if ok:
            n = n + 1 if n < memory else memory
            mean = mean + (s - mean) / n
        new_offset.append(mean)
        new_count.append(n)
    return new_offset, new_count


def may_roll_free(braking: bool, vx: float) -> bool:
    """True if a sample at speed ``vx`` [m/s] may be rolling free (checked before its acceleration,
    whose buffer mean costs a sum over the buffer)."""
    return not braking and vx >= MIN_SPEED


def steady(dvx: float) -> bool:
    """True if the buffer-mean acceleration ``dvx`` [m/s2] leaves the wheels without drive or drag slip."""
    return -MAX_ACCEL <= dvx <= MAX_ACCEL
