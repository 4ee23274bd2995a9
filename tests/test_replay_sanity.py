"""Bad recorded data: one-line errors that name the file, line and column or say which unit looks
wrong and how to declare it in a signal map; exit code 2 and nothing written; signal-map errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO_ROOT
from estimator_traces import braking
from fmpy.util import write_csv

from roadmu.data.recordings import RecordingError
from roadmu.data.signal_map import SignalMapError, load_signal_map
from roadmu.estimator.inputs import WHEELS
from roadmu.evaluation.replay import read_trace


@pytest.fixture
def fmu(fmu_dir):
    return fmu_dir / "FrictionEstimator.fmu"


def _trace(tmp_path, edit=None, name="trace.csv"):
    trace = braking(step=5e-3, duration=3.0).structured(truth=0.5)
    if edit:
        edit(trace)
    write_csv(str(tmp_path / name), trace)
    return tmp_path / name


def _error(path, fmu, signal_map=None) -> str:
    with pytest.raises((RecordingError, SignalMapError)) as caught:
        read_trace(path, fmu, signal_map)
    message = str(caught.value)
    assert "\n" not in message
    return message


def test_empty_header_only_and_other_separators(tmp_path, fmu):
    (tmp_path / "empty.csv").write_text("")
    assert "empty file" in _error(tmp_path / "empty.csv", fmu)
    header = ",".join(["time", "vx", *(f"omega_{w}" for w in WHEELS), *(f"p_{w}" for w in WHEELS), "mass"])
    (tmp_path / "header.csv").write_text(header + "\n")
    assert "header only" in _error(tmp_path / "header.csv", fmu)
    lines = _trace(tmp_path).read_text().splitlines()
    (tmp_path / "semi.csv").write_text("\n".join(line.replace(",", ";") for line in lines))
    assert "separated by ';'" in _error(tmp_path / "semi.csv", fmu)


def test_a_text_cell_names_line_and_column(tmp_path, fmu):
    lines = _trace(tmp_path).read_text().splitlines()
    cells = lines[5].split(",")
    cells[3] = "n/a"
    lines[5] = ",".join(cells)
    (tmp_path / "text.csv").write_text("\n".join(lines))
    column = lines[0].split(",")[3].strip('"')
    message = _error(tmp_path / "text.csv", fmu)
    assert f"text.csv, line 6, column '{column}': 'n/a' is not a number" in message


def test_time_in_milliseconds(tmp_path, fmu):
    def to_ms(trace):
        trace["time"] *= 1000

    message = _error(_trace(tmp_path, to_ms), fmu)
    assert "looks like milliseconds" in message and 'time = { name = "time", unit = "ms" }' in message


def test_vx_in_kmh_and_wheel_speeds_in_rpm(tmp_path, fmu):
    def kmh(trace):
        trace["vx"] *= 3.6

    def rpm(trace):
        for w in WHEELS:
            trace[f"omega_{w}"] *= 60 / (2 * np.pi)

    message = _error(_trace(tmp_path, kmh), fmu)
    assert "vx looks like km/h" in message and 'vx = { name = "vx", unit = "km/h" }' in message
    message = _error(_trace(tmp_path, rpm), fmu)
    assert "wheel speeds" in message and "look like rpm" in message
    assert 'omega_fl = { name = "omega_fl", unit = "rpm" }' in message
    # Declared in a map, the same file reads and converts.
    mapping = tmp_path / "map.toml"
    mapping.write_text(
        "[signals]\n" + "".join(f'omega_{w} = {{ name = "omega_{w}", unit = "rpm" }}\n' for w in WHEELS)
    )
    trace = read_trace(_trace(tmp_path, rpm), fmu, load_signal_map(mapping))
    np.testing.assert_allclose(trace["omega_fl"], braking(step=5e-3, duration=3.0).omega[:, 0], rtol=1e-12)


def test_signal_map_unit_errors_name_the_signal(tmp_path):
    for entry, words in (
        ('vx = { name = "V", unit = "rpm" }', "signal vx: unit 'rpm' is 1 / [time], not [length] / [time]"),
        ('p_fl = { name = "P", unit = "psig" }', "signal p_fl: unknown unit 'psig'"),
        ('mass = { name = "M", value = 3 }', "signal mass: write"),
        ('speed = { name = "V" }', "unknown roadmu signal 'speed'"),
    ):
        (tmp_path / "map.toml").write_text(f"[signals]\n{entry}\n")
        with pytest.raises(SignalMapError, match="map.toml") as caught:
            load_signal_map(tmp_path / "map.toml")
        assert words in str(caught.value)


def test_declared_unit_of_an_mdf_channel_is_checked(tmp_path, fmu):
    from asammdf import MDF, Signal

    trace = braking(step=5e-3, duration=3.0).structured()
    with MDF(version="4.10") as mdf:
        units = {"vx": "km/h"}  # the file says km/h, the values are m/s: the map (none) reads m/s
        mdf.append(
            [Signal(trace[n], trace["time"], name=n, unit=units.get(n, "")) for n in trace.dtype.names[1:]]
        )
        mdf.save(str(tmp_path / "drive.mf4"), overwrite=True)
    message = _error(tmp_path / "drive.mf4", fmu)
    assert "channel 'vx' (signal vx) is declared in 'km/h'" in message
    assert 'vx = { name = "vx", unit = "km/h" }' in message


def test_cli_exits_2_and_writes_nothing(tmp_path, fmu):
    def kmh(trace):
        trace["vx"] *= 3.6

    path = _trace(tmp_path, kmh)
    out = tmp_path / "estimates.csv"
    result = subprocess.run(
        [sys.executable, "-m", "roadmu.cli", "replay", str(path), "--out", str(out), "--fmu", str(fmu)],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stderr.startswith("roadmu replay: error:") and len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr
    assert not out.exists() and list(tmp_path.glob(".estimates*")) == []
