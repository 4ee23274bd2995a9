"""FMU state: a run saved at t and restored continues bit-identically, circular buffers included."""

from __future__ import annotations

import json

import numpy as np
from conftest import run_fresh
from estimator_traces import braking

from roadmu.estimator.estimator import FrictionEstimator


def outputs(estimator):
    return np.concatenate([estimator.mu_hat, estimator.valid, estimator.road_class, [estimator.fault_code]])


def test_in_process_state_round_trip_through_json_is_bit_identical():
    trace = braking(decel=6.0, pressure_rate=300.0, pressure_max=90.0)
    estimator = FrictionEstimator()
    split = 1250  # mid-ramp: the buffers hold changing pressures
    for k in range(split):
        estimator.step(*trace.row(k))
    saved = json.loads(json.dumps(estimator.get_state()))
    first = []
    for k in range(split, len(trace.time)):
        estimator.step(*trace.row(k))
        first.append(outputs(estimator))
    for _ in range(2):  # restoring twice gives the same run twice: the snapshot is not aliased
        estimator.set_state(saved)
        second = []
        for k in range(split, len(trace.time)):
            estimator.step(*trace.row(k))
            second.append(outputs(estimator))
        np.testing.assert_array_equal(np.array(second), np.array(first))
    assert np.array(first)[:, :4].std() > 0  # the estimates did evolve after the split


# Runs in a fresh process (pythonfmu): get, set and serialise the FMU state mid-run and rerun from it.
STATE_ROUND_TRIP = """
import json
import numpy as np
import fmpy
from fmpy.fmi2 import FMU2Slave
from roadmu.fmi import fmi_logging

fmu = {fmu!r}
trace = np.load({trace!r})
md = fmpy.read_model_description(fmu)
refs = {{v.name: v.valueReference for v in md.modelVariables}}
inputs = [v.name for v in md.modelVariables if v.causality == "input"]
reals = [refs[v.name] for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
flags = [refs[v.name] for v in md.modelVariables if v.causality == "output" and v.type == "Boolean"]
slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(fmu), modelIdentifier="FrictionEstimator",
                  instanceName="state")
slave.instantiate(callbacks=fmi_logging.callbacks())
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
step = 1e-3
rows = np.column_stack([trace[n] for n in inputs]).tolist()

def run(start, stop):
    out = []
    for k in range(start, stop):
        slave.setReal([refs[n] for n in inputs], rows[k])
        slave.doStep(k * step, step)
        out.append(slave.getReal(reals) + [float(b) for b in slave.getBoolean(flags)])
    return np.array(out)

split, stop = 1250, 3000
run(0, split)
state = slave.getFMUstate()
serialised = slave.serializeFMUstate(state)
first = run(split, stop)
slave.setFMUstate(state)
second = run(split, stop)
slave.setFMUstate(slave.deSerializeFMUstate(serialised))
third = run(split, stop)
# Without the buffers (a fresh instance fed only from the split on) the run differs.
slave.reset()
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
fresh = run(split, stop)
print(json.dumps({{
    "same": bool(np.array_equal(first, second)),
    "same_serialised": bool(np.array_equal(first, third)),
    "fresh_differs": bool(not np.array_equal(first, fresh)),
    "evolves": float(first[:, 0].std()),
}}))
"""


def test_fmu_state_get_set_and_serialise_restore_everything(fmu_dir, tmp_path):
    trace = braking(decel=6.0, pressure_rate=300.0, pressure_max=90.0)
    np.save(tmp_path / "trace.npy", trace.structured())
    result = run_fresh(
        STATE_ROUND_TRIP.format(fmu=str(fmu_dir / "FrictionEstimator.fmu"), trace=str(tmp_path / "trace.npy"))
    )
    assert result["same"]
    assert result["same_serialised"]
    assert result["fresh_differs"]
    assert result["evolves"] > 0
