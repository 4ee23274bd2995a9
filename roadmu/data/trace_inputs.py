"""From a measurement file's channels to the estimator's input trace: map, convert, resample, check.

1. Each roadmu signal the estimator needs is looked up through the signal map (its source name, or a
   constant) and converted to roadmu's unit by pint; a unit the file declares must agree with the map.
2. Resampling. A file whose channels share one time base (a CSV; an MDF4 file whose channels sit in
   one group) is stepped at its own rows, as recorded. Channels at different rates (CAN messages,
   several MDF4 groups) are resampled onto the estimator's grid (its ``sample_time``, 10 ms) by a
   zero-order hold of the latest sample, as an ECU task sees its inputs: at grid time t each signal
   holds its last sample at or before t. The grid runs from the latest first sample of the needed
   channels to the earliest last one. A sample within 1 us of a grid point counts as at it (BLF stores
   time stamps as integer nanoseconds after a start time in milliseconds, so a frame sent on the grid
   can read back a few 1e-7 s late). Written here rather than with asammdf's interpolation because one
   rule must serve CSV, MDF4 and CAN alike.
3. Sanity of the result (roadmu.data.trace_checks): a time axis in ms, vx in km/h or wheel speeds in rpm
   declared as SI units are errors that say how to declare them in a signal map.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from roadmu.data import trace_checks
from roadmu.data.recordings import Channel, Recording, RecordingError
from roadmu.data.signal_map import TIME, SignalMap, SignalMapError, same_unit

GRID_TOLERANCE = 1e-6  # s


def _declared_unit_check(recording: Recording, signal_map: SignalMap, signal: str, channel: Channel) -> None:
    entry = signal_map[signal]
    if channel.unit and not same_unit(channel.unit, entry.unit):
        hint = f'{signal} = {{ name = "{entry.name}", unit = "{channel.unit}" }}'
        raise SignalMapError(
            f"{recording.path}: channel {entry.name!r} (signal {signal}) is declared in {channel.unit!r} in the "
            f"file but read as {entry.unit!r} ({signal_map.where()}); if the file is right, map it: {hint}"
        )


def _channels(recording: Recording, signal_map: SignalMap, signals: Sequence[str]) -> dict[str, Channel]:
    """roadmu signal -> its channel in roadmu units (constants become None until the time base is known)."""
    missing = [
        s
        for s in signals
        if s not in signal_map
        or (signal_map[s].name is not None and signal_map[s].name not in recording.channels)
    ]
    if missing:
        names = [signal_map.source_name(s) for s in missing]
        raise RecordingError(
            f"{recording.path}: missing column(s) {', '.join(names)} (signals {', '.join(missing)}, "
            f"from {signal_map.where()}; the file has {', '.join(sorted(recording.channels)) or 'none'})"
        )
    converted = {}
    for signal in signals:
        entry = signal_map[signal]
        if entry.name is None:
            continue
        channel = recording.channels[entry.name]
        _declared_unit_check(recording, signal_map, signal, channel)
        converted[signal] = Channel(channel.time, entry.to_roadmu(channel.values), entry.roadmu_unit)
    return converted


def _time_scale(signal_map: SignalMap) -> float:
    """Seconds per unit of the file's time (the map's ``time`` entry; files without one use s)."""
    return signal_map[TIME].scale if TIME in signal_map else 1.0


def shares_time_base(channels: Sequence[Channel]) -> bool:
    """True if every channel has the very same time stamps (one group, or one CSV time column)."""
    first = channels[0].time
    return all(c.time is first or np.array_equal(c.time, first) for c in channels[1:])


def zero_order_hold(time: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """``values`` at each ``grid`` time: the latest sample at or before it (see the module doc)."""
    index = np.searchsorted(time, grid + GRID_TOLERANCE, side="right") - 1
    return values[np.clip(index, 0, None)]


def estimator_grid(channels: Sequence[Channel], sample_time: float) -> np.ndarray:
    """The estimator's grid over the span every channel covers [s]."""
    start = max(float(c.time[0]) for c in channels)
    stop = min(float(c.time[-1]) for c in channels)
    count = int(np.floor((stop - start) / sample_time + GRID_TOLERANCE / sample_time)) + 1
    return start + np.arange(count) * sample_time


def build_trace(
    recording: Recording,
    signal_map: SignalMap,
    required: Sequence[str],
    optional: Sequence[str],
    sample_time: float,
    wheel_radius: float,
) -> np.ndarray:
    """The estimator's input trace (structured: ``time`` then ``required`` and present ``optional``
    signals, in roadmu units); raises RecordingError/SignalMapError for what does not fit."""
    present = [
        s
        for s in optional
        if s in signal_map and (signal_map[s].name is None or signal_map[s].name in recording.channels)
    ]
    signals = [*required, *present]
    channels = _channels(recording, signal_map, signals)
    if not channels:
        raise RecordingError(f"{recording.path}: every needed signal is a constant; nothing to replay")
    time_scale = _time_scale(signal_map)
    timed = {s: Channel(c.time * time_scale, c.values, c.unit) for s, c in channels.items()}
    checked: set[int] = set()
    for signal, channel in timed.items():
        if id(channels[signal].time) not in checked:  # a CSV's columns share one time array
            checked.add(id(channels[signal].time))
            name = recording.time_column or f"time of {signal_map.source_name(signal)}"
            trace_checks.check_time_axis(recording, name, channel.time, time_scale)
    if shares_time_base(list(timed.values())):
        grid = next(iter(timed.values())).time
        columns = {s: c.values for s, c in timed.items()}
    else:
        grid = estimator_grid(list(timed.values()), sample_time)
        if len(grid) < 2:
            raise RecordingError(
                f"{recording.path}: the channels overlap for less than one {sample_time:g} s sample"
            )
        columns = {s: zero_order_hold(c.time, c.values, grid) for s, c in timed.items()}
    trace = np.empty(len(grid), dtype=[(TIME, float)] + [(s, float) for s in signals])
    trace[TIME] = grid
    for signal in signals:
        entry = signal_map[signal]
        trace[signal] = columns[signal] if signal in columns else entry.to_roadmu(entry.value)
    trace_checks.check_speeds(recording, signal_map, trace, wheel_radius)
    return trace
