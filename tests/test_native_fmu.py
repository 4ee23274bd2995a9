"""FrictionEstimatorNative.fmu as an FMI artefact: valid, the Python FMU's exact interface, reproducible,
weights regenerated from the shipped files, FMU state, bad input (fmi2Warning + log + flagged output +
recovery, the Python estimator's messages word for word), parameters, and libcosimpy parity."""

from __future__ import annotations

import math
import subprocess
import zipfile

import fmpy
import numpy as np
import pytest
from estimator_traces import braking
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference
from fmpy.validation import validate_fmu
from native_helpers import INPUT_NAMES, TOLERANCE, WHEELS

from roadmu.estimator import inputs
from roadmu.estimator.estimator import FrictionEstimator
from roadmu.fmi import fmi_logging
from roadmu.fmi.c_weights import weights_header
from roadmu.fmi.fmpy_raw import raw_functions
from roadmu.fmi.native_estimator import build_native_estimator
from roadmu.paths import REPO_ROOT

SOURCE = REPO_ROOT / "fmu_src" / "FrictionEstimatorNative"
NAME = "FrictionEstimatorNative"


@pytest.fixture(scope="module")
def native(fmu_dir):
    return fmu_dir / f"{NAME}.fmu"


def test_fmpy_validate_finds_no_problems(native):
    assert validate_fmu(str(native)) == []


def test_the_interface_is_exactly_the_python_fmus(native, fmu_dir):
    ours = fmpy.read_model_description(str(native))
    theirs = fmpy.read_model_description(str(fmu_dir / "FrictionEstimator.fmu"))

    def variables(md):
        return [
            (
                v.name,
                v.valueReference,
                v.type,
                v.causality,
                v.variability,
                v.initial,
                v.unit,
                v.start,
                v.min,
                v.max,
                v.description,
            )
            for v in md.modelVariables
        ]

    assert variables(ours) == variables(theirs)
    assert [u.name for u in ours.unitDefinitions] == [u.name for u in theirs.unitDefinitions]
    assert ours.modelName == NAME and ours.coSimulation.modelIdentifier == NAME
    assert ours.description != theirs.description and "C" in ours.description
    assert ours.coSimulation.needsExecutionTool is False and ours.coSimulation.canGetAndSetFMUstate
    experiment = (
        ours.defaultExperiment.startTime,
        ours.defaultExperiment.stopTime,
        ours.defaultExperiment.stepSize,
    )
    assert experiment == (
        theirs.defaultExperiment.startTime,
        theirs.defaultExperiment.stopTime,
        theirs.defaultExperiment.stepSize,
    )


def test_the_build_is_reproducible_and_ships_compilable_sources(tmp_path):
    first = build_native_estimator(SOURCE, tmp_path / "a")
    second = build_native_estimator(SOURCE, tmp_path / "b")
    assert first.read_bytes() == second.read_bytes()
    with zipfile.ZipFile(first) as archive:
        names = archive.namelist()
        # The weights in the FMU are generated from the shipped .npz files, not a stale copy.
        assert archive.read("sources/estimator_weights.h").decode() == weights_header()
        archive.extractall(tmp_path / "unzipped")
    assert f"binaries/linux64/{NAME}.so" in names and "sources/estimator_constants.h" in names
    sources = tmp_path / "unzipped" / "sources"
    build_line = (sources / "BUILD.txt").read_text().split("Compile with: ", 1)[1].strip()
    result = subprocess.run(build_line, shell=True, cwd=sources, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    undefined = subprocess.run(
        ["nm", "-D", "--undefined-only", str(sources / f"{NAME}.so")], capture_output=True, text=True
    ).stdout
    assert "Py" not in undefined and "tanh" not in undefined  # no Python; network.c has its own tanh


class Native:
    """One instance of the native FMU on raw FMI calls, so that every status is seen."""

    def __init__(self, fmu, directory, parameters=None, logging_on=True):
        md = fmpy.read_model_description(str(fmu))
        self.refs = {v.name: v.valueReference for v in md.modelVariables}
        self.outputs = {
            kind: [v.name for v in md.modelVariables if v.causality == "output" and v.type == kind]
            for kind in ("Real", "Integer", "Boolean")
        }
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=fmpy.extract(str(fmu), str(directory)),
            modelIdentifier=NAME,
            instanceName="native",
        )
        self.slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=logging_on)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for name, value in (parameters or {}).items():
            setter = self.slave.setInteger if isinstance(value, int) else self.slave.setReal
            setter([self.refs[name]], [value])
        self.slave.exitInitializationMode()
        self._in = (fmi2ValueReference * 10)(*[self.refs[n] for n in INPUT_NAMES])

    def step(self, t, h, values):
        """Set the 10 inputs, step; return (worst status, outputs by name)."""
        functions, component = raw_functions(self.slave), self.slave.component
        status = functions["fmi2SetReal"](component, self._in, 10, (fmi2Real * 10)(*values))
        status = max(status, functions["fmi2DoStep"](component, t, h, 1))
        out = {}
        for kind, getter in (
            ("Real", self.slave.getReal),
            ("Integer", self.slave.getInteger),
            ("Boolean", self.slave.getBoolean),
        ):
            out.update(
                zip(self.outputs[kind], getter([self.refs[n] for n in self.outputs[kind]]), strict=True)
            )
        return status, out

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def _row(trace, k):
    t, vx, omega, pressure, mass = trace.row(k)
    return t, [vx, *omega, *pressure, mass]


def test_fmu_state_restores_the_run_bit_identically(native, tmp_path):
    trace = braking(decel=6.0, pressure_rate=300.0, pressure_max=90.0)
    fmu = Native(native, tmp_path / "fmu", logging_on=False)
    split, stop = 1255, 3000  # mid-ramp and between two grid points: the buffers hold changing values

    def run(start):
        return np.array(
            [
                list(fmu.step(*_row(trace, k)[:1], 1e-3, _row(trace, k)[1])[1].values())
                for k in range(start, stop)
            ],
            dtype=float,
        )

    for k in range(split):
        fmu.step(_row(trace, k)[0], 1e-3, _row(trace, k)[1])
    state = fmu.slave.getFMUstate()
    serialized = fmu.slave.serializeFMUstate(state)
    first = run(split)
    fmu.slave.setFMUstate(state)
    second = run(split)
    restored = fmu.slave.deSerializeFMUstate(serialized)
    fmu.slave.setFMUstate(restored)
    third = run(split)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, third)
    assert first[:, 0].std() > 0  # the estimate evolved after the split
    fmu.slave.reset()  # without the saved buffers the continuation differs
    fmu.slave.setupExperiment(startTime=0.0)
    fmu.slave.enterInitializationMode()
    fmu.slave.exitInitializationMode()
    assert not np.array_equal(run(split), first)
    fmu.slave.freeFMUstate(state)
    fmu.slave.freeFMUstate(restored)
    fmu.close()


FAULT_START, FAULT_END = 2.0, 2.3  # s, inside the braking window of the trace


def _replace(values, index, value):
    values = list(values)
    values[index] = value
    return values


BAD_INPUTS = {
    "nan speed": (lambda v: _replace(v, 0, math.nan), inputs.NONFINITE),
    "infinite wheel speed": (lambda v: _replace(v, 2, math.inf), inputs.NONFINITE),
    "nan pressure": (lambda v: _replace(v, 7, math.nan), inputs.NONFINITE),
    "negative speed": (lambda v: _replace(v, 0, -5.0), inputs.NEGATIVE_SPEED),
    "absurd speed": (lambda v: _replace(v, 0, 150.0), inputs.ABSURD_SPEED),
    "negative wheel speed": (lambda v: _replace(v, 2, -20.0), inputs.NEGATIVE_SPEED),
    "negative pressure": (lambda v: _replace(v, 8, -40.0), inputs.NEGATIVE_PRESSURE),
    "absurd pressure": (lambda v: _replace(v, 5, 5000.0), inputs.ABSURD_PRESSURE),
    "zero mass": (lambda v: _replace(v, 9, 0.0), inputs.BAD_MASS),
    "negative mass": (lambda v: _replace(v, 9, -2150.0), inputs.BAD_MASS),
    "wheel stuck at zero": (None, inputs.STUCK_WHEEL),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_warns_flags_holds_and_recovers_like_the_python_estimator(native, tmp_path, case):
    corrupt, bit = BAD_INPUTS[case]
    trace = braking(decel=5.0, duration=4.0)
    if corrupt is None:
        trace.omega[trace.time < 2.6, 1] = 0.0  # the FR sensor reads zero until 2.6 s
    fmu = Native(native, tmp_path / "fmu")
    python = FrictionEstimator()
    statuses, expected_statuses, codes = [], [], set()
    native_messages, python_messages = [], []
    with fmi_logging.capture() as captured:
        for k in range(len(trace.time) - 1):
            t, values = _row(trace, k)
            if corrupt is not None and FAULT_START <= t < FAULT_END:
                values = corrupt(values)
            status, out = fmu.step(t, 1e-3, values)
            python.step(t, values[0], values[1:5], values[5:9], values[9])
            popped = python.pop_messages()
            python_messages += [(1 if level == "warning" else 0, text) for level, text in popped]
            statuses.append(status)
            expected_statuses.append(1 if any(level == "warning" for level, _ in popped) else 0)
            codes.add(out["input_fault_code"])
            assert all(math.isfinite(out[f"mu_hat_{w}"]) for w in WHEELS)
            np.testing.assert_allclose(
                [out[f"mu_hat_{w}"] for w in WHEELS], python.mu_hat, rtol=0, atol=TOLERANCE
            )
            assert [out[f"mu_valid_{w}"] for w in WHEELS] == python.valid.tolist()
            assert out["input_fault_code"] == python.fault_code and out["input_fault"] == (
                python.fault_code != 0
            )
        native_messages = [(m.status, m.message) for m in captured if m.instance == "native"]
    fmu.close()
    assert statuses == expected_statuses  # fmi2Warning exactly where a warning is logged
    assert sum(statuses) >= 1 and any(c & bit for c in codes)
    assert native_messages == python_messages  # the same words, in the same order
    assert native_messages[0][0] == 1 and inputs.describe_faults(bit) in native_messages[0][1]
    assert "plausible again" in native_messages[-1][1]
    assert out["input_fault_code"] == 0 and all(out[f"mu_valid_{w}"] for w in WHEELS)  # recovered


@pytest.mark.parametrize(
    "name, value, words",
    [
        ("input_set", 8, "input_set must be one of (4, 5, 6, 7), got 8"),
        ("buffer_length", 1, "buffer_length must be"),
        ("sample_time", 0.0, "sample_time must be finite and > 0"),
        ("brake_release_time", -1.0, "brake_release_time"),
    ],
)
def test_an_invalid_parameter_fails_initialisation_naming_it(native, tmp_path, name, value, words):
    with fmi_logging.capture() as captured, pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        Native(native, tmp_path / "fmu", {name: value})
    assert any(words in m.message for m in captured), [m.message for m in captured]


def test_libcosimpy_gives_fmpys_outputs_exactly(native):
    from roadmu.evaluation.replay import run_fmu
    from roadmu.fmi.libcosim_runner import run_libcosim

    trace = braking(decel=7.0, slip=0.06, pressure_rate=500.0, pressure_max=90.0, duration=4.0).structured()
    md = fmpy.read_model_description(str(native))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    parameters = {"input_set": 5, "buffer_length": 8}
    step = 1e-3
    signals = {
        name: (lambda column: lambda t: column[int(round(t / step))])(trace[name]) for name in INPUT_NAMES
    }
    cosim = run_libcosim(native, 4.0, step, outputs, parameters, signals)
    reference, _ = run_fmu(native, trace, parameters)
    assert len(cosim["time"]) == len(reference) == 4000
    for name in outputs:
        np.testing.assert_array_equal(
            np.asarray(cosim[name], dtype=float), reference[name].astype(float), name
        )
    assert reference["mu_valid_fl"].mean() > 0.5 and reference["road_class_fl"][-1] > 0  # it estimated
