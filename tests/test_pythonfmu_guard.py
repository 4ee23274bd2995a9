"""The C guard in front of pythonfmu's binary (roadmu/fmi/pythonfmu_guard.py): what the FMU ships, that
valid calls reach Python unchanged, that a call in the wrong state is refused with fmi2Error and a
message, and that a Python exception is fmi2Error after which fmi2Reset makes a new slave.

The whole call-rule table runs in tests/test_fmi2_conformance.py. Every FMU is loaded in a fresh
interpreter (run_fresh): pythonfmu FMUs share the host's sys.modules (docs/toolchain.md).
"""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
import pythonfmu
from conftest import run_fresh
from estimator_traces import braking

from roadmu.fmi import cross_compile
from roadmu.fmi.pythonfmu_guard import FMI2_FUNCTIONS, PYTHON_SUFFIX

NAMES = ("FrictionEstimator", "EmptyPython", "FrictionEstimatorModelBased")
PYTHONFMU_BINARIES = Path(pythonfmu.__file__).parent / "resources" / "binaries"


def _archive(fmu: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as archive:
        return {name: archive.read(name) for name in archive.namelist() if name.startswith("binaries/")}


@pytest.mark.parametrize("name", NAMES)
def test_the_fmu_ships_the_guard_in_front_of_pythonfmus_library(fmu_dir, tmp_path, name):
    binaries = _archive(fmu_dir / f"{name}.fmu")
    pythonfmu_so = (PYTHONFMU_BINARIES / "linux64" / "libpythonfmu-export.so").read_bytes()
    assert binaries[f"binaries/linux64/{name}{PYTHON_SUFFIX}.so"] == pythonfmu_so
    guard = tmp_path / f"{name}.so"
    guard.write_bytes(binaries[f"binaries/linux64/{name}.so"])
    symbols = subprocess.run(
        ["nm", "-D", "--defined-only", str(guard)], capture_output=True, text=True, check=True
    )
    assert sorted(line.split()[-1] for line in symbols.stdout.splitlines()) == sorted(FMI2_FUNCTIONS)
    pythonfmu_dll = (PYTHONFMU_BINARIES / "win64" / "pythonfmu-export.dll").read_bytes()
    if cross_compile.compiler_for(cross_compile.WIN64):
        assert binaries[f"binaries/win64/{name}{PYTHON_SUFFIX}.dll"] == pythonfmu_dll
        assert binaries[f"binaries/win64/{name}.dll"] != pythonfmu_dll
    else:  # no cross compiler: pythonfmu's DLL, unguarded, under its usual name
        assert binaries[f"binaries/win64/{name}.dll"] == pythonfmu_dll


def _without_guard(fmu: Path, dest: Path) -> Path:
    """A copy of ``fmu`` whose linux binary is pythonfmu's own again (the FMU as it was before the guard)."""
    name = fmu.stem
    with zipfile.ZipFile(fmu) as archive:
        files = {info.filename: archive.read(info) for info in archive.infolist()}
    files[f"binaries/linux64/{name}.so"] = files.pop(f"binaries/linux64/{name}{PYTHON_SUFFIX}.so")
    with zipfile.ZipFile(dest, "w") as archive:
        for entry, data in files.items():
            archive.writestr(entry, data)
    return dest


def _replay(fmu: Path, trace: Path) -> dict:
    return run_fresh(f"""
        import json
        import numpy as np
        from roadmu.evaluation.replay import run_fmu
        result, messages = run_fmu({str(fmu)!r}, np.load({str(trace)!r}))
        print(json.dumps({{
            "outputs": {{n: result[n].tolist() for n in result.dtype.names}},
            "messages": [[m.status, m.category, m.message] for m in messages],
        }}))
    """)


def test_the_guard_forwards_valid_calls_unchanged(fmu_dir, tmp_path):
    """Every output at every step and every message as pythonfmu's bare binary gives them, on a braking
    run with a stretch of implausible inputs (warnings)."""
    trace = braking(decel=5.0, duration=3.0).structured()
    corrupt = (trace["time"] >= 2.0) & (trace["time"] < 2.1)
    trace["vx"][corrupt] = np.nan
    np.save(tmp_path / "trace.npy", trace)
    guarded = _replay(fmu_dir / "FrictionEstimator.fmu", tmp_path / "trace.npy")
    bare_fmu = _without_guard(fmu_dir / "FrictionEstimator.fmu", tmp_path / "FrictionEstimator.fmu")
    bare = _replay(bare_fmu, tmp_path / "trace.npy")
    assert guarded["outputs"] == bare["outputs"]
    assert guarded["messages"] == bare["messages"]
    assert guarded["messages"] and guarded["messages"][0][0] == 1  # the warning reached the importer
    assert min(guarded["outputs"]["mu_hat_fl"]) < 0.9  # the run estimated something


_SESSION = """
    import ctypes, json
    import fmpy
    from fmpy.fmi2 import FMU2Slave
    from roadmu.fmi import fmi_logging
    path = {path!r}
    md = fmpy.read_model_description(path)
    vr = {{v.name: v.valueReference for v in md.modelVariables}}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="guard")
    raw, calls = slave.dll, []
    def real(name):
        value = (ctypes.c_double * 1)()
        status = raw.fmi2GetReal(slave.component, (ctypes.c_uint * 1)(vr[name]), 1, value)
        return status, value[0]
    def set_integer(name, value):
        return raw.fmi2SetInteger(slave.component, (ctypes.c_uint * 1)(vr[name]), 1, (ctypes.c_int * 1)(value))
    def call(label, function, *args):
        status = getattr(raw, function)(slave.component, *args)
        calls.append([label, status])
        return status
"""


def test_a_call_in_the_wrong_state_is_refused_with_fmi2Error_and_a_message(fmu_dir):
    data = run_fresh(
        _SESSION.format(path=str(fmu_dir / "FrictionEstimator.fmu"))
        + """
    with fmi_logging.capture() as messages:
        slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=False)
        call("step before initialisation", "fmi2DoStep", 0.0, 1e-3, 1)
        call("get in the error state", "fmi2GetReal", (ctypes.c_uint * 1)(vr["mu_hat_fl"]), 1, (ctypes.c_double * 1)())
        call("enter in the error state", "fmi2EnterInitializationMode")
        call("reset", "fmi2Reset")
        call("setup", "fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0)
        call("enter", "fmi2EnterInitializationMode")
        call("exit", "fmi2ExitInitializationMode")
        for k in range(20):
            call("step", "fmi2DoStep", k * 1e-3, 1e-3, 1)
        before = real("mu_hat_fl")
        calls.append(["fixed parameter", set_integer("input_set", 4)])
        value = (ctypes.c_int * 1)()
        raw.fmi2GetInteger(slave.component, (ctypes.c_uint * 1)(vr["input_set"]), 1, value)
        calls.append(["input_set in use", value[0]])
        call("reset", "fmi2Reset")
        for function in ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode"):
            call("again", function, *((0, 0.0, 0.0, 0, 0.0) if function == "fmi2SetupExperiment" else ()))
        call("set an output", "fmi2SetReal", (ctypes.c_uint * 1)(vr["mu_hat_fl"]), 1, (ctypes.c_double * 1)(0.1))
        call("reset", "fmi2Reset")
        for function in ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode"):
            call("again", function, *((0, 0.0, 0.0, 0, 0.0) if function == "fmi2SetupExperiment" else ()))
        call("terminate", "fmi2Terminate")
        call("step after terminate", "fmi2DoStep", 0.0, 1e-3, 1)
        after = real("mu_hat_fl")
        slave.freeInstance()
    print(json.dumps({"calls": calls, "before": before, "after": after,
                      "errors": [[m.status, m.message] for m in messages if m.status >= 3]}))
    """
    )
    statuses = dict(
        (label, status) for label, status in data["calls"] if label not in ("step", "again", "reset")
    )
    assert statuses == {
        "step before initialisation": 3,  # fmi2Error, not pythonfmu's fmi2Discard
        "get in the error state": 0,  # getters stay allowed in the error state
        "enter in the error state": 3,
        "setup": 0,
        "enter": 0,
        "exit": 0,
        "fixed parameter": 3,
        "input_set in use": 7,  # the refused value never reached Python
        "set an output": 3,
        "terminate": 0,
        "step after terminate": 3,
    }
    assert {status for label, status in data["calls"] if label in ("step", "again", "reset")} == {0}
    assert data["before"][0] == data["after"][0] == 0 and data["before"][1] == data["after"][1]
    assert data["errors"] == [
        [3, "fmi2DoStep: not allowed in state instantiated"],
        [3, "fmi2EnterInitializationMode: not allowed in state error (see the earlier message)"],
        [3, "fmi2SetInteger: parameter input_set is fixed: it can only be set before initialization ends"],
        [3, "fmi2SetReal: mu_hat_fl is an output and cannot be set"],
        [3, "fmi2DoStep: not allowed in state terminated"],
    ]


def test_a_python_exception_is_fmi2Error_and_reset_makes_a_new_slave(fmu_dir):
    """pythonfmu answers an exception (here: an impossible calibration at initialisation) with fmi2Fatal
    and cannot be called again; the guard answers fmi2Error, refuses every call but fmi2Reset and
    fmi2FreeInstance, and fmi2Reset brings a new Python slave that runs."""
    data = run_fresh(
        _SESSION.format(path=str(fmu_dir / "FrictionEstimator.fmu"))
        + """
    setup = (0, 0.0, 0.0, 0, 0.0)
    with fmi_logging.capture() as messages:
        slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=False)
        call("setup", "fmi2SetupExperiment", *setup)
        call("radius", "fmi2SetReal", (ctypes.c_uint * 1)(vr["wheel_radius"]), 1, (ctypes.c_double * 1)(-0.3))
        call("enter", "fmi2EnterInitializationMode")
        call("exit with an impossible calibration", "fmi2ExitInitializationMode")
        calls.append(["get after the exception", real("mu_hat_fl")[0]])
        call("reset", "fmi2Reset")
        call("setup", "fmi2SetupExperiment", *setup)
        call("enter", "fmi2EnterInitializationMode")
        call("exit", "fmi2ExitInitializationMode")
        call("step", "fmi2DoStep", 0.0, 1e-3, 1)
        calls.append(["get after the reset", real("mu_hat_fl")[0]])
        slave.freeInstance()
        second = FMU2Slave(guid=md.guid, unzipDirectory=slave.unzipDirectory,
                           modelIdentifier=md.coSimulation.modelIdentifier, instanceName="second")
        second.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=False)
        second.setupExperiment(startTime=0.0)
        second.enterInitializationMode()
        second.exitInitializationMode()
        second.doStep(0.0, 1e-3)
        calls.append(["a second instance runs", second.getReal([vr["mu_hat_fl"]])[0]])
        second.freeInstance()
    print(json.dumps({"calls": calls, "messages": [[m.status, m.message] for m in messages]}))
    """
    )
    calls = data["calls"]
    assert [status for _, status in calls[:3]] == [0, 0, 0]
    assert calls[3] == ["exit with an impossible calibration", 3]  # fmi2Error, not pythonfmu's fmi2Fatal
    assert calls[4] == ["get after the exception", 3]
    assert [status for _, status in calls[5:10]] == [0] * 5
    assert calls[10] == ["get after the reset", 0] and calls[11][1] == 0.9  # mu_default
    assert all(status != 4 for status, _ in data["messages"])  # nothing reported as fatal
    errors = [message for status, message in data["messages"] if status == 3]
    assert "wheel_radius" in errors[0]
    assert errors[1].startswith("fmi2GetReal: the Python slave was lost with the exception reported earlier")


def test_warnings_reach_an_importer_that_left_logging_off(fmu_dir, tmp_path):
    """With logging off, pythonfmu's binary passes on nothing; the guard passes on warnings and errors
    (as the C runtime does) and still holds back fmi2OK messages."""
    code = """
    with fmi_logging.capture() as messages:
        slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=False)
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([vr["vx"]], [float("nan")])
        slave.doStep(0.0, 1e-2)
        slave.freeInstance()
    print(json.dumps([[m.status, m.message] for m in messages]))
    """
    guarded = run_fresh(_SESSION.format(path=str(fmu_dir / "FrictionEstimator.fmu")) + code)
    bare_fmu = _without_guard(fmu_dir / "FrictionEstimator.fmu", tmp_path / "FrictionEstimator.fmu")
    assert run_fresh(_SESSION.format(path=str(bare_fmu)) + code) == []
    assert [status for status, _ in guarded] == [1]
    assert "non-finite input" in guarded[0][1]


def test_pythonfmus_bare_binary_still_needs_the_guard(fmu_dir, tmp_path):
    """The same FMU with pythonfmu's own binary: the conformance driver runs it without crashing (the
    cells that would are "not run") and it misses what the guard meets. Fails, and says so, when a
    pythonfmu release keeps a rule itself."""
    bare_fmu = _without_guard(fmu_dir / "FrictionEstimator.fmu", tmp_path / "FrictionEstimator.fmu")
    cells = run_fresh(f"""
        import json
        from roadmu.fmi.conformance import check_fmu
        print(json.dumps({{f"{{c.call}} | {{c.state}}": c.got for c in check_fmu({str(bare_fmu)!r})}}))
    """)
    assert cells["fmi2DoStep | terminated"] == "discard"  # refused by roadmu_fmi2_rules, as it can
    assert cells["fmi2SetupExperiment | stepComplete"] == "ok"
    assert cells["setting a fixed parameter | stepComplete"] == "ok"  # ignored with a message
    assert cells["fmi2Instantiate with a wrong GUID | -"] == "an instance"
    assert cells["fmi2GetReal of an unknown value reference | stepComplete"] == "not run"  # would raise
    assert cells["fmi2DoStep with a NULL instance | -"] == "not run"  # would crash
