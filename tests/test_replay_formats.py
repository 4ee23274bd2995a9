"""``roadmu replay`` of one drive stored as CSV, MDF4 and CAN logs (BLF, ASC with a DBC), under a data
logger's names and units through a signal map: the same estimates from every format.

The drive is the synthetic braking of estimator_traces, sent as a logger would: speeds in km/h and
rpm, pressures in MPa, CAN-quantised by the DBC's scale factors, vehicle speed, wheel speeds and
ground truth every 10 ms, pressures every 5 ms, mass every 100 ms. The CSV holds the 10 ms grid; the
MDF4 file keeps the three rates in three groups; the logs hold the frames. So every format carries
the very same numbers at the estimator's grid points, and the replays must agree to 1e-9.
"""

from __future__ import annotations

import subprocess

import can
import cantools
import numpy as np
import pytest
from asammdf import MDF, Signal
from conftest import run_roadmu
from estimator_traces import braking

from roadmu.estimator.inputs import WHEELS

W = tuple(w.upper() for w in WHEELS)
DBC = f"""VERSION ""

NS_ :

BS_:

BU_: ESC

BO_ 256 VehSpd: 2 ESC
 SG_ VehSpd : 0|16@1+ (0.01,0) [0|655.35] "km/h" Vector__XXX

BO_ 257 WhlSpd: 8 ESC
{"".join(f' SG_ WhlSpd_{w} : {16 * i}|16@1+ (0.1,0) [0|6553.5] "rpm" Vector__XXX{chr(10)}' for i, w in enumerate(W))}
BO_ 258 BrkPrs: 8 ESC
{"".join(f' SG_ BrkPrs_{w} : {16 * i}|16@1+ (0.001,0) [0|65.535] "MPa" Vector__XXX{chr(10)}' for i, w in enumerate(W))}
BO_ 259 VehMass: 2 ESC
 SG_ VehMass : 0|16@1+ (1,0) [0|65535] "kg" Vector__XXX

BO_ 260 RoadMu: 8 ESC
{"".join(f' SG_ Mu_{w} : {16 * i}|16@1+ (0.001,0) [0|65.535] "" Vector__XXX{chr(10)}' for i, w in enumerate(W))}
"""
# channel -> (CAN message, roadmu signal, unit, period [ms])
CHANNELS = {
    "VehSpd": ("VehSpd", "vx", "km/h", 10),
    **{f"WhlSpd_{w}": ("WhlSpd", f"omega_{w.lower()}", "rpm", 10) for w in W},
    **{f"BrkPrs_{w}": ("BrkPrs", f"p_{w.lower()}", "MPa", 5) for w in W},
    "VehMass": ("VehMass", "mass", "kg", 100),
    **{f"Mu_{w}": ("RoadMu", f"mu_{w.lower()}", "1", 10) for w in W},
}
TO_SOURCE = {"km/h": 3.6, "rpm": 60 / (2 * np.pi), "MPa": 0.1, "kg": 1.0, "1": 1.0}
START = 1_765_000_000.0  # the logs' absolute start [s since the epoch]


def signal_map(can_names: bool) -> str:
    lines = ["[signals]", 'time = { name = "Time", unit = "s" }'] if not can_names else ["[signals]"]
    for channel, (message, signal, unit, _) in CHANNELS.items():
        name = f"{message}.{channel}" if can_names else channel
        lines.append(f'{signal} = {{ name = "{name}"' + (f', unit = "{unit}" }}' if unit != "1" else " }"))
    return "\n".join(lines) + "\n"


def _fine_drive() -> dict[str, np.ndarray]:
    """The drive at 5 ms in the logger's units, quantised as its CAN frames carry it."""
    trace = braking(step=5e-3, duration=4.0, v_start=16.0, decel=7.0).structured(truth=0.85)
    database = cantools.database.load_string(DBC, "dbc")
    values = {"time": trace["time"]}
    for channel, (message, signal, unit, _) in CHANNELS.items():
        scale = database.get_message_by_name(message).get_signal_by_name(channel).scale
        values[channel] = np.round(trace[signal] * TO_SOURCE[unit] / scale) * scale
    return values


@pytest.fixture(scope="module")
def drive(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("drive")
    fine = _fine_drive()
    (folder / "drive.dbc").write_text(DBC)
    (folder / "logger.toml").write_text(signal_map(can_names=False))
    (folder / "can.toml").write_text(signal_map(can_names=True))
    grid = slice(None, None, 2)  # the 10 ms grid of the 5 ms drive
    names = ["Time", *CHANNELS]
    table = np.column_stack([fine["time"][grid], *(fine[c][grid] for c in CHANNELS)])
    np.savetxt(folder / "drive.csv", table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    _write_mdf(fine, folder / "drive.mf4")
    for suffix in ("blf", "asc"):
        _write_log(fine, folder / f"drive.{suffix}")
    return {"folder": folder, "rows": len(fine["time"][grid])}


def _write_mdf(fine: dict, path) -> None:
    with MDF(version="4.10") as mdf:
        for period in (10, 5, 100):
            every = period // 5
            time = fine["time"][::every]
            signals = [
                Signal(fine[c][::every], time, name=c, unit=u if u != "1" else "")
                for c, (_, _, u, p) in CHANNELS.items()
                if p == period
            ]
            mdf.append(signals, comment=f"{period} ms")
        mdf.save(str(path), overwrite=True)


def _write_log(fine: dict, path) -> None:
    database = cantools.database.load_string(DBC, "dbc")
    writer = can.Logger(str(path))
    try:
        for k, t in enumerate(fine["time"]):
            for message in database.messages:
                period = next(p for c, (m, _, _, p) in CHANNELS.items() if m == message.name)
                if k % (period // 5):
                    continue
                data = message.encode({s.name: fine[s.name][k] for s in message.signals})
                writer.on_message_received(
                    can.Message(
                        timestamp=START + t, arbitration_id=message.frame_id, data=data, is_extended_id=False
                    )
                )
    finally:
        writer.stop()


def replay(*args) -> subprocess.CompletedProcess:
    return run_roadmu("replay", *args, timeout=300)


def _estimates(path) -> np.ndarray:
    if path.suffix == ".mf4":
        with MDF(str(path)) as mdf:
            names = ["time", *(f"mu_hat_{w}" for w in WHEELS), *(f"mu_valid_{w}" for w in WHEELS)]
            columns = {"time": mdf.get("mu_hat_fl").timestamps} | {n: mdf.get(n).samples for n in names[1:]}
        return np.rec.fromarrays([np.asarray(columns[n], float) for n in names], names=names)
    return np.genfromtxt(path, delimiter=",", names=True, deletechars="")


def test_csv_mdf4_blf_and_asc_give_the_same_estimates(drive, fmu_dir):
    folder, fmu = drive["folder"], fmu_dir / "FrictionEstimator.fmu"
    runs = {
        "csv": ("drive.csv", "logger.toml", "csv.csv", ()),
        "mf4": ("drive.mf4", "logger.toml", "mf4.mf4", ()),
        "blf": ("drive.blf", "can.toml", "blf.csv", ("--dbc", folder / "drive.dbc")),
        "asc": ("drive.asc", "can.toml", "asc.mf4", ("--dbc", folder / "drive.dbc")),
    }
    estimates = {}
    for kind, (source, mapping, out, extra) in runs.items():
        result = replay(
            folder / source, "--signals", folder / mapping, "--out", folder / out, "--fmu", fmu, *extra
        )
        assert result.returncode == 0, f"{kind}: {result.stderr}"
        assert "in truth band (valid)" in result.stdout, kind
        estimates[kind] = _estimates(folder / out)
    reference = estimates["csv"]
    assert len(reference) == drive["rows"] - 1
    valid = reference["mu_valid_fl"].astype(bool)
    assert valid.sum() > 50  # the drive brakes long enough for many estimates
    assert abs(np.mean(reference["mu_hat_fl"][valid]) - 0.85) < 0.25  # asphalt-like, in roadmu units
    for kind in ("mf4", "blf", "asc"):
        other = estimates[kind]
        np.testing.assert_allclose(other["time"], reference["time"], atol=1e-9, err_msg=kind)
        for w in WHEELS:
            np.testing.assert_allclose(
                other[f"mu_hat_{w}"], reference[f"mu_hat_{w}"], atol=1e-9, err_msg=kind
            )
            np.testing.assert_array_equal(other[f"mu_valid_{w}"], reference[f"mu_valid_{w}"], err_msg=kind)
