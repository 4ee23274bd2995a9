"""Sanity checks of a recorded trace in roadmu units: errors that say which unit looks wrong and how
to declare it in a signal map, instead of estimates computed from numbers in the wrong unit.

- Time axis: strictly increasing; a median sample interval of 0.5 or more (the estimator samples
  every 10 ms) over at least :data:`MIN_ROWS` samples looks like milliseconds read as seconds.
- Speeds: while the car rolls (vx > 2 m/s and wheel speeds > 1 rad/s), the median of
  vx / (mean wheel speed x wheel_radius) is 1 within the slip of braking. Near 3.6 (within 15 %)
  vx looks like km/h; near 1/9.55 the wheel speeds look like rpm (60 / 2 pi = 9.55); near
  3.6/9.55 both. Tolerances are wide because braking slip and a wrong rolling radius move the ratio
  by up to about 10 %, and the three candidates stay far apart.
"""

from __future__ import annotations

import math

import numpy as np

from roadmu.data.recordings import Recording, RecordingError
from roadmu.data.signal_map import SignalMap
from roadmu.estimator.inputs import WHEELS

MIN_ROWS = 10
MS_INTERVAL = 0.5  # s: a median sample interval at or above this looks like milliseconds
KMH = 3.6  # km/h per m/s
RPM = 60 / (2 * math.pi)  # rpm per rad/s, 9.55
RATIO_TOLERANCE = 0.15


def check_time_axis(recording: Recording, name: str, time: np.ndarray, scale: float) -> None:
    """``time`` [s] (already scaled by the map's unit ``scale``) increases and does not look like ms."""
    steps = np.diff(time)
    if len(time) < 2 or not np.all(steps > 0):
        bad = int(np.argmax(steps <= 0)) + 1 if len(time) >= 2 else 0
        where = f" (sample {bad + 1}: {time[bad]:g} after {time[bad - 1]:g})" if len(time) >= 2 else ""
        raise RecordingError(
            f"{recording.path}: {name!r} must increase strictly over at least two samples{where}"
        )
    if scale == 1.0 and len(time) >= MIN_ROWS and float(np.median(steps)) >= MS_INTERVAL:
        raise RecordingError(
            f"{recording.path}: time {name!r} advances by a median {float(np.median(steps)):g} per sample: "
            f"that looks like milliseconds, not seconds; declare it in a signal map: "
            f'time = {{ name = "{name}", unit = "ms" }}'
        )


def _hint(signal_map: SignalMap, signal: str, unit: str) -> str:
    return f'{signal} = {{ name = "{signal_map.source_name(signal)}", unit = "{unit}" }}'


def check_speeds(recording: Recording, signal_map: SignalMap, trace: np.ndarray, wheel_radius: float) -> None:
    """vx against the wheel speeds x ``wheel_radius`` [m]: catch km/h and rpm read as m/s and rad/s."""
    names = trace.dtype.names
    if "vx" not in names or not all(f"omega_{w}" in names for w in WHEELS):
        return
    wheel = np.mean([trace[f"omega_{w}"] for w in WHEELS], axis=0) * wheel_radius
    rolling = (
        (trace["vx"] > 2.0) & (wheel > 1.0 * wheel_radius) & np.isfinite(wheel) & np.isfinite(trace["vx"])
    )
    if rolling.sum() < MIN_ROWS:
        return
    ratio = float(np.median(trace["vx"][rolling] / wheel[rolling]))
    where = f"{recording.path}: vx is {ratio:.3g} times the wheel speeds x wheel_radius ({wheel_radius:g} m)"
    wheels = ", ".join(f"omega_{w}" for w in WHEELS)
    if abs(ratio / KMH - 1) < RATIO_TOLERANCE:
        raise RecordingError(
            f"{where}: vx looks like km/h; declare it in a signal map: {_hint(signal_map, 'vx', 'km/h')}"
        )
    if abs(ratio * RPM - 1) < RATIO_TOLERANCE:
        raise RecordingError(
            f"{where}: the wheel speeds ({wheels}) look like rpm; declare each in a signal map: "
            f"{_hint(signal_map, 'omega_fl', 'rpm')} (and so on)"
        )
    if abs(ratio * RPM / KMH - 1) < RATIO_TOLERANCE:
        raise RecordingError(
            f"{where}: vx looks like km/h and the wheel speeds like rpm; declare them in a signal map: "
            f"{_hint(signal_map, 'vx', 'km/h')}, {_hint(signal_map, 'omega_fl', 'rpm')} (and so on)"
        )
