"""Replay a recorded trace through the FrictionEstimator FMU (fmpy) and summarise the estimates.

A trace is a measurement file (CSV, MDF4, or a CAN log with a DBC: roadmu.data.recordings) whose channels
carry the FMU's inputs (``vx``, ``omega_fl`` .. ``omega_rr``, ``p_fl`` .. ``p_rr``, ``mass``) and a
time [s], under roadmu's names and units or under the names and units a signal map gives
(roadmu.data.signal_map); optional ground truth ``mu_fl`` .. ``mu_rr`` enables the accuracy figures.
roadmu.data.trace_inputs turns the channels into one trace (converted, resampled where the rates differ,
checked). The FMU is stepped at the trace's sample times: before each step the inputs are set to the
row's values (no interpolation), and the outputs after the step are recorded at the next sample time.
The estimates go to a CSV, or to an MDF4 file when the output ends in ``.mf4``; written to a
temporary file and renamed, so a failed replay leaves nothing half-written.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import fmpy
import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Fatal
from fmpy.util import write_csv

from roadmu.data.recordings import RecordingError
from roadmu.estimator.inputs import WHEELS
from roadmu.evaluation import scoring
from roadmu.evaluation.metrics import in_band
from roadmu.fmi import fmi_logging, pythonfmu_exit

if TYPE_CHECKING:
    from roadmu.data.signal_map import SignalMap

TRUTH_COLUMNS = tuple(f"mu_{w}" for w in WHEELS)


TraceError = RecordingError  # the trace cannot be replayed (missing column, bad time axis, bad cell)


@dataclass
class ReplaySummary:
    """Figures of one replay; shares in [0, 1], MAE in friction units, per wheel."""

    samples: int
    braking_samples: int
    valid_share: dict[str, float]  # share of braking samples with a valid estimate
    mean_estimate: dict[str, float]  # mean valid estimate while braking
    in_band_share: dict[str, float] = field(default_factory=dict)  # valid estimates in the truth's band
    mae: dict[str, float] = field(default_factory=dict)  # mean |mu_hat - mu| over valid braking samples
    warnings: list[str] = field(default_factory=list)
    score: scoring.RunScore | None = None  # the paper's metrics, as roadmu evaluate scores them


def fmu_inputs(fmu: str | Path) -> tuple[str, ...]:
    """The input names of ``fmu``: the signals a trace must have."""
    description = fmpy.read_model_description(str(fmu))
    return tuple(v.name for v in description.modelVariables if v.causality == "input")


def _parameter(fmu: str | Path, name: str, parameters: Mapping[str, float | int]) -> float:
    """A parameter's value for this replay: the override, else the FMU's start value."""
    if name in parameters:
        return float(parameters[name])
    description = fmpy.read_model_description(str(fmu))
    return float(next(v.start for v in description.modelVariables if v.name == name))


def read_trace(
    path: str | Path,
    fmu: str | Path,
    signal_map: SignalMap | None = None,
    dbc: str | Path | None = None,
    parameters: Mapping[str, float | int] | None = None,
) -> np.ndarray:
    """The estimator input trace of a measurement file (see roadmu.data.trace_inputs), in roadmu units."""
    # Imported here: pint and the readers are needed to read files, not to step an FMU (run_fmu).
    from roadmu.data.recordings import read_recording
    from roadmu.data.signal_map import TIME, identity_map
    from roadmu.data.trace_inputs import build_trace

    parameters = dict(parameters or {})
    required = fmu_inputs(fmu)
    signal_map = (signal_map or identity_map()).completed((TIME, *required, *TRUTH_COLUMNS))
    recording = read_recording(path, dbc, time_column=signal_map.source_name(TIME))
    sample_time = _parameter(fmu, "sample_time", parameters)
    wheel_radius = _parameter(fmu, "wheel_radius", parameters)
    return build_trace(
        recording, signal_map, required, TRUTH_COLUMNS, sample_time=sample_time, wheel_radius=wheel_radius
    )


_KINDS = ("Real", "Integer", "Boolean")  # output types recorded, in column order


def run_fmu(
    fmu: str | Path, trace: np.ndarray, parameters: Mapping[str, float | int] | None = None
) -> tuple[np.ndarray, list[fmi_logging.FmuMessage]]:
    """Step ``fmu`` over ``trace``'s rows; return the outputs (structured array) and the FMU's messages."""
    fmu = str(fmu)
    description = fmpy.read_model_description(fmu)
    outputs = [
        v for kind in _KINDS for v in description.modelVariables if v.causality == "output" and v.type == kind
    ]
    unzipped = fmpy.extract(fmu)
    pythonfmu_exit.note_loaded(unzipped)
    try:
        slave = FMU2Slave(
            guid=description.guid,
            unzipDirectory=unzipped,
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="replay",
        )
        with fmi_logging.capture() as messages:
            records = _step_over(slave, description, trace, dict(parameters or {}), outputs)
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
    dtypes = {"Real": float, "Integer": np.int64, "Boolean": bool}
    dtype = [("time", float)] + [(v.name, dtypes[v.type]) for v in outputs]
    return np.array(records, dtype=dtype), list(messages)


def _step_over(
    slave: FMU2Slave, description, trace: np.ndarray, parameters: Mapping[str, float | int], outputs: list
) -> list[tuple]:
    """Instantiate ``slave``, initialise it with ``parameters``, step it over the trace's rows and
    free it; return one record (time [s], then ``outputs``) per step."""
    variables = {v.name: v for v in description.modelVariables}
    input_refs = [v.valueReference for v in description.modelVariables if v.causality == "input"]
    inputs = [v.name for v in description.modelVariables if v.causality == "input"]
    time = np.asarray(trace["time"], dtype=float)
    rows = np.column_stack([np.asarray(trace[name], dtype=float) for name in inputs]).tolist()
    refs = {kind: [v.valueReference for v in outputs if v.type == kind] for kind in _KINDS}
    getters = {"Real": slave.getReal, "Integer": slave.getInteger, "Boolean": slave.getBoolean}
    try:
        slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=True)
    except Exception:
        slave.freeLibrary()  # no instance to free: unload what the constructor loaded
        raise
    fatal = False
    try:
        slave.setupExperiment(startTime=float(time[0]), stopTime=float(time[-1]))
        slave.enterInitializationMode()
        for name, value in parameters.items():
            variable = variables[name]
            if variable.type == "Integer":
                slave.setInteger([variable.valueReference], [int(value)])
            else:
                slave.setReal([variable.valueReference], [float(value)])
        slave.exitInitializationMode()
        records = []
        for k in range(len(time) - 1):
            slave.setReal(input_refs, rows[k])
            slave.doStep(float(time[k]), float(time[k + 1] - time[k]))
            record = [time[k + 1]]
            for kind in _KINDS:
                if refs[kind]:
                    record += getters[kind](refs[kind])
            records.append(tuple(record))
        slave.terminate()
        return records
    except FMICallException as error:
        # After fmi2Fatal the standard allows no further call, not even fmi2FreeInstance
        # (pythonfmu 0.7.0 has already freed its Python instance then: freeing it again can crash).
        fatal = error.status == fmi2Fatal
        raise
    finally:
        if not fatal:
            slave.freeInstance()  # fmpy's freeInstance also unloads the library: no freeLibrary after it


def summarise(trace: np.ndarray, result: np.ndarray, messages=()) -> ReplaySummary:
    """Summary figures of a replay; ``result`` row k holds the outputs after trace row k."""
    names = trace.dtype.names
    braking = result["braking"]
    summary = ReplaySummary(
        samples=len(result),
        braking_samples=int(braking.sum()),
        valid_share={},
        mean_estimate={},
        warnings=[m.message for m in messages if m.status == 1],
    )
    for w in WHEELS:
        valid = braking & result[f"mu_valid_{w}"]
        estimate = result[f"mu_hat_{w}"]
        summary.valid_share[w] = float(valid.sum() / braking.sum()) if braking.any() else 0.0
        summary.mean_estimate[w] = float(estimate[valid].mean()) if valid.any() else float("nan")
        if f"mu_{w}" in names and valid.any():
            truth = np.asarray(trace[f"mu_{w}"], dtype=float)[1:][valid]
            summary.in_band_share[w] = float(np.mean(in_band(estimate[valid], truth)))
            summary.mae[w] = float(np.mean(np.abs(estimate[valid] - truth)))
    if all(c in names for c in TRUTH_COLUMNS):
        # Row k of the result holds the outputs after trace row k: score them against row k + 1.
        summary.score = scoring.score_run(
            scoring.RunTrace(
                time=np.asarray(trace["time"], dtype=float)[1:],
                vx=np.asarray(trace["vx"], dtype=float)[1:],
                pressure={w: np.asarray(trace[f"p_{w}"], dtype=float)[1:] for w in WHEELS},
                truth={w: np.asarray(trace[f"mu_{w}"], dtype=float)[1:] for w in WHEELS},
                estimate={w: result[f"mu_hat_{w}"] for w in WHEELS},
                valid={w: result[f"mu_valid_{w}"] for w in WHEELS},
            )
        )
    return summary


def format_summary(summary: ReplaySummary) -> str:
    """The summary as aligned text lines."""

    def row(label: str, values: dict[str, float], fmt: str) -> str:
        return f"{label:26s}" + "  ".join(
            f"{w.upper()} {format(values[w], fmt)}" for w in WHEELS if w in values
        )

    lines = [
        f"samples                   {summary.samples} ({summary.braking_samples} while braking)",
        row("valid while braking", {w: 100 * v for w, v in summary.valid_share.items()}, "5.1f") + "  [%]",
        row("mean valid estimate", summary.mean_estimate, "5.3f"),
    ]
    if summary.in_band_share:
        lines.append(
            row("in truth band (valid)", {w: 100 * v for w, v in summary.in_band_share.items()}, "5.1f")
        )
        lines[-1] += "  [%]"
        lines.append(row("MAE while braking", summary.mae, "5.3f"))
    elif summary.braking_samples:
        lines.append("no ground truth (columns mu_fl..mu_rr): accuracy not computed")
    if summary.score is not None:
        lines.append("paper metrics (roadmu evaluate's scoring: every braking-window sample)")
        lines.append(scoring.format_run_score(summary.score))
    if summary.warnings:
        lines.append(f"FMU warnings              {len(summary.warnings)}, first: {summary.warnings[0]}")
    return "\n".join(lines)


def write_estimates(result: np.ndarray, out: str | Path) -> Path:
    """Write the replay's outputs to ``out``: MDF4 if it ends in .mf4, else CSV; atomically."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{out.name}.", suffix=out.suffix, dir=out.parent)
    os.close(handle)
    try:
        if out.suffix.lower() == ".mf4":
            _write_mdf(result, Path(temporary))
        else:
            # Booleans as 0/1: fmpy's write_csv would write True/False, which its read_csv cannot read back.
            as_csv = result.astype(
                [
                    (n, np.int64 if result.dtype[n].kind == "b" else result.dtype[n])
                    for n in result.dtype.names
                ]
            )
            write_csv(temporary, as_csv)
        os.replace(temporary, out)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return out


def _write_mdf(result: np.ndarray, path: Path) -> None:
    """One MDF4 group: every output over the result's time (booleans as uint8)."""
    from asammdf import MDF, Signal

    time = np.asarray(result["time"], dtype=float)
    signals = [
        Signal(
            np.asarray(result[n], dtype=np.uint8 if result.dtype[n].kind == "b" else result.dtype[n]),
            time,
            name=n,
        )
        for n in result.dtype.names
        if n != "time"
    ]
    with MDF(version="4.10") as mdf:
        mdf.append(signals, comment="roadmu replay: friction-estimator outputs")
        mdf.save(str(path), overwrite=True)


def replay(
    trace_path: str | Path,
    fmu: str | Path,
    out: str | Path,
    parameters: Mapping[str, float | int] | None = None,
    signal_map: SignalMap | None = None,
    dbc: str | Path | None = None,
) -> ReplaySummary:
    """Replay ``trace_path`` through ``fmu``, write the estimates to ``out``, return the summary."""
    trace = read_trace(trace_path, fmu, signal_map, dbc, parameters)
    result, messages = run_fmu(fmu, trace, parameters)
    write_estimates(result, out)
    return summarise(trace, result, messages)
