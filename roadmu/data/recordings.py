"""Measurement files as channels: CSV, MDF4 (asammdf) and CAN logs (.blf/.asc via python-can, decoded
with a DBC through cantools).

A :class:`Recording` holds named channels, each with its own time stamps [s], values and the unit the
file declares (None where it declares none). A CSV has one time column shared by every channel; an
MDF4 file one time base per channel group; a CAN log one per message (a channel of a CAN log is named
``Message.Signal``, its time is the frame's time stamp minus the first frame's, so 0 is the log's
first frame). Which channel is which roadmu signal is the signal map's business (roadmu.data.signal_map).

Every reading error is a :class:`RecordingError` whose message names the file and, for a CSV, the
line and column: an empty or header-only file, a cell that is not a number, a row of the wrong
length, a separator other than the comma.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

CSV_SUFFIXES = (".csv",)
MDF_SUFFIXES = (".mf4", ".mdf")
CAN_SUFFIXES = (".blf", ".asc")
_OTHER_SEPARATORS = {";": "';'", "\t": "a tab", "|": "'|'"}


class RecordingError(ValueError):
    """A measurement file cannot be read; the message names the file (and row and column)."""


@dataclass(frozen=True)
class Channel:
    """One recorded signal: time stamps [s] (increasing), values, and the unit the file declares."""

    time: np.ndarray
    values: np.ndarray
    unit: str | None = None


@dataclass
class Recording:
    """The channels of one measurement file; ``time_column`` names a CSV's shared time column."""

    path: Path
    channels: dict[str, Channel] = field(default_factory=dict)
    time_column: str | None = None

    def channel(self, name: str) -> Channel:
        try:
            return self.channels[name]
        except KeyError:
            raise RecordingError(f"{self.path}: no channel {name!r}") from None


def read_recording(path: str | Path, dbc: str | Path | None = None, time_column: str = "time") -> Recording:
    """Read ``path`` by its suffix: .csv, .mf4/.mdf, or .blf/.asc (needs ``dbc``)."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix in CSV_SUFFIXES:
        return read_csv_recording(path, time_column)
    if suffix in MDF_SUFFIXES:
        return read_mdf_recording(path)
    if suffix in CAN_SUFFIXES:
        if dbc is None:
            raise RecordingError(f"{path}: a CAN log needs a DBC to decode its frames: add --dbc FILE.dbc")
        return read_can_recording(path, Path(dbc))
    known = ", ".join((*CSV_SUFFIXES, *MDF_SUFFIXES, *CAN_SUFFIXES))
    raise RecordingError(f"{path}: unknown file type {path.suffix!r} (roadmu reads {known})")


def _csv_header(path: Path, lines: list[str]) -> list[str]:
    if not lines:
        raise RecordingError(f"{path}: empty file")
    header = lines[0]
    if "," not in header:
        for separator, label in _OTHER_SEPARATORS.items():
            if separator in header:
                raise RecordingError(
                    f"{path}: the columns are separated by {label}, but roadmu reads comma-separated CSV"
                )
    names = [n.strip() for n in next(csv.reader([header]))]
    if len(set(names)) != len(names) or not all(names):
        raise RecordingError(f"{path}, line 1: column names must be unique and non-empty, got {header!r}")
    if len(lines) < 2:
        raise RecordingError(f"{path}: header only, no data rows")
    return names


def read_csv_recording(path: Path, time_column: str = "time") -> Recording:
    """A comma-separated file with a header row and one number per cell; ``time_column`` is its time."""
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise RecordingError(f"{path}: not a text file") from None
    lines = [line for line in text.splitlines() if line.strip()]
    names = _csv_header(path, lines)
    table = np.empty((len(lines) - 1, len(names)))
    for row, cells in enumerate(csv.reader(lines[1:])):
        line = row + 2
        if len(cells) != len(names):
            raise RecordingError(f"{path}, line {line}: {len(cells)} cells, but the header has {len(names)}")
        for col, cell in enumerate(cells):
            try:
                table[row, col] = float(cell)
            except ValueError:
                raise RecordingError(
                    f"{path}, line {line}, column {names[col]!r}: {cell.strip()!r} is not a number"
                ) from None
    if time_column not in names:
        raise RecordingError(f"{path}: no time column {time_column!r} (has {', '.join(names)})")
    time = table[:, names.index(time_column)]
    channels = {n: Channel(time, table[:, i]) for i, n in enumerate(names) if n != time_column}
    return Recording(path, channels, time_column)


def read_mdf_recording(path: Path) -> Recording:
    """Every non-master channel of an MDF4 file with its group's time base and declared unit."""
    from asammdf import MDF

    try:
        mdf = MDF(str(path))
    except Exception as error:  # asammdf raises assorted errors on a file it cannot parse
        raise RecordingError(f"{path}: not a readable MDF file ({error})") from None
    channels: dict[str, Channel] = {}
    try:
        for name, places in mdf.channels_db.items():
            group, index = places[0]
            if index == mdf.masters_db.get(group) or name in channels:
                continue
            signal = mdf.get(name, group, index)
            unit = signal.unit.strip() if signal.unit else None
            channels[name] = Channel(
                np.asarray(signal.timestamps, float), np.asarray(signal.samples, float), unit
            )
    finally:
        mdf.close()
    return Recording(path, channels)


def read_can_recording(path: Path, dbc: Path) -> Recording:
    """Decode every frame of a .blf/.asc log whose id the DBC knows; channels ``Message.Signal``."""
    import can
    import cantools

    try:
        database = cantools.database.load_file(str(dbc))
    except FileNotFoundError:
        raise RecordingError(f"{dbc}: no such DBC file") from None
    except Exception as error:  # cantools raises parser errors of several kinds
        raise RecordingError(f"{dbc}: not a readable DBC file ({error})") from None
    samples: dict[str, list[tuple[float, float]]] = {}
    units: dict[str, str | None] = {}
    try:
        for frame in can.LogReader(str(path)):
            if frame.is_error_frame or frame.is_remote_frame:
                continue
            try:
                message = database.get_message_by_frame_id(frame.arbitration_id)
            except KeyError:
                continue  # a frame the DBC does not describe
            decoded = message.decode(bytes(frame.data), decode_choices=False)
            for signal in message.signals:
                key = f"{message.name}.{signal.name}"
                samples.setdefault(key, []).append((frame.timestamp, float(decoded[signal.name])))
                units[key] = signal.unit or None
    except Exception as error:  # python-can raises assorted errors on a corrupt log
        raise RecordingError(f"{path}: not a readable CAN log ({error})") from None
    if not samples:
        raise RecordingError(f"{path}: no frame the DBC {dbc.name} describes")
    start = min(values[0][0] for values in samples.values())
    channels = {}
    for key, values in samples.items():
        array = np.array(values)
        channels[key] = Channel(array[:, 0] - start, array[:, 1], units[key])
    return Recording(path, channels)
