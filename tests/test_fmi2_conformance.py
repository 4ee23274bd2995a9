"""Every built FMU against the one FMI 2 call-rule table (roadmu/fmi/fmi2_call_rules.toml): the status of
each call in each state, a wrong GUID, a NULL instance; and ModelStructure dependencies.

Each FMU runs in a fresh interpreter (run_fresh), one process per FMU for the whole table.
"""

from __future__ import annotations

import copy

import fmpy
import pytest
from conftest import run_fresh

from roadmu.estimator.estimator import EstimatorParams
from roadmu.fmi.conformance import PYTHONFMU_NOT_RUN, PYTHONFMU_UNREACHABLE_STATES, check_fmu, load_rules

C_FMUS = ("VehicleDynamics", "EmptyC", "FrictionEstimatorNative", "DriverInputs")
PYTHON_FMUS = ("FrictionEstimator", "EmptyPython")
RULES = load_rules()
CALLS = [rule["call"] for rule in RULES["rule"]]

# Why a pythonfmu 0.7.0 FMU cannot return the status the table expects (checked: pythonfmu 0.7.0 is
# the newest release, and none of its build options changes this). Its binary forwards every call to
# Python in any state; the only way for Python to refuse one is an exception, which the binary turns
# into fmi2Fatal while dropping its references to the Python instance and class (cleanPyObject).
_ANY_STATE = (
    "pythonfmu 0.7.0's binary forwards this call in any state and Python cannot refuse it without an "
    "exception (fmi2Fatal, and the instance is freed): answered fmi2OK"
)
_DISCARD = (
    "pythonfmu 0.7.0 maps do_step's result to fmi2OK/fmi2Discard only: the step is refused with an "
    "fmi2Error message and fmi2Discard, and the model does not advance"
)
_IGNORED = (
    "pythonfmu 0.7.0 gives Python no way to return fmi2Error: the value is ignored with an fmi2Error "
    "message and the call answers fmi2OK"
)
PYTHONFMU_LIMITS = {
    "fmi2SetupExperiment": _ANY_STATE,
    "fmi2EnterInitializationMode": _ANY_STATE,
    "fmi2ExitInitializationMode": _ANY_STATE,
    "fmi2Terminate": _ANY_STATE,
    "fmi2GetReal of an output": _ANY_STATE,
    "fmi2SetReal of an input": _ANY_STATE,
    "fmi2GetRealStatus of fmi2LastSuccessfulTime": "pythonfmu 0.7.0's binary answers this itself in any state",
    "fmi2DoStep": _DISCARD,
    "fmi2DoStep with h = 0": _DISCARD,
    "fmi2DoStep with h < 0": _DISCARD,
    "fmi2SetReal of an output": _IGNORED,
    "fmi2SetReal of an unknown value reference": _IGNORED,
    "setting a fixed parameter": _IGNORED,
    "fmi2DeSerializeFMUstate of a truncated state": _IGNORED + " (fmi2SetFMUstate then refuses the state)",
}
WRONG_GUID = "pythonfmu 0.7.0's fmi2Instantiate neither checks the GUID nor passes it to Python"


def _python_cells():
    for name in PYTHON_FMUS:
        for rule in RULES["rule"]:
            for state, expected in rule["expect"].items():
                call = rule["call"]
                marks = []
                not_run = PYTHONFMU_NOT_RUN.get(call) or PYTHONFMU_UNREACHABLE_STATES.get(state)
                if not_run:
                    marks = [pytest.mark.xfail(run=False, reason=not_run)]
                elif expected == "error" and call in PYTHONFMU_LIMITS:
                    marks = [pytest.mark.xfail(strict=True, reason=PYTHONFMU_LIMITS[call])]
                yield pytest.param(name, call, state, marks=marks, id=f"{name}-{call}-{state}")


@pytest.fixture(scope="module")
def cells(fmu_dir):
    """FMU name -> {(call, state): (expected, got)} for the whole table."""
    results = {}

    def run(name: str) -> dict:
        if name not in results:
            data = run_fresh(f"""
                import json
                from roadmu.fmi.conformance import check_fmu
                cells = check_fmu({str(fmu_dir / f"{name}.fmu")!r}, null_instance={name in C_FMUS})
                print(json.dumps([[c.call, c.state, c.expected, c.got] for c in cells]))
            """)
            results[name] = {(call, state): (expected, got) for call, state, expected, got in data}
        return results[name]

    return run


def _mismatches(table: dict, call: str) -> list[str]:
    return [
        f"{state}: expected {expected}, got {got}"
        for (c, state), (expected, got) in table.items()
        if c.startswith(call) and expected != got
    ]


@pytest.mark.parametrize("call", CALLS)
@pytest.mark.parametrize("name", C_FMUS)
def test_c_fmus_follow_the_call_rules(cells, name, call):
    table = cells(name)
    if not any(c == call for c, _ in table):
        pytest.skip(f"{name} has no variable this call needs")
    assert _mismatches({k: v for k, v in table.items() if k[0] == call}, call) == []


@pytest.mark.parametrize("name", C_FMUS)
def test_c_fmus_refuse_a_wrong_guid_and_a_null_instance(cells, name):
    table = cells(name)
    assert table[("fmi2Instantiate with a wrong GUID", "-")] == ("null", "null")
    null_cells = {call: got for (call, _), (_, got) in table.items() if call.endswith("with a NULL instance")}
    assert len(null_cells) == 30 and set(null_cells.values()) == {"error"}, null_cells


@pytest.mark.parametrize("name, call, state", list(_python_cells()))
def test_python_fmus_follow_the_call_rules_pythonfmu_allows(cells, name, call, state):
    table = cells(name)
    if (call, state) not in table:
        pytest.skip(f"{name} has no variable this call needs")
    expected, got = table[(call, state)]
    assert got == expected


@pytest.mark.parametrize("name", PYTHON_FMUS)
@pytest.mark.xfail(strict=True, reason=WRONG_GUID)
def test_python_fmus_refuse_a_wrong_guid(cells, name):
    assert cells(name)[("fmi2Instantiate with a wrong GUID", "-")] == ("null", "null")


def test_the_driver_reports_a_cell_the_fmu_does_not_meet(fmu_dir):
    rules = copy.deepcopy(RULES)
    rules["rule"] = [{"call": "fmi2DoStep", "expect": {"terminated": "ok", "stepComplete": "ok"}}]
    result = {
        (c.call, c.state): c.passed for c in check_fmu(fmu_dir / "EmptyC.fmu", rules, null_instance=False)
    }
    assert result[("fmi2DoStep", "stepComplete")] and not result[("fmi2DoStep", "terminated")]


@pytest.mark.parametrize("name", [*C_FMUS, "FrictionEstimator", "EmptyPython"])
def test_no_output_feeds_through_from_an_input(fmu_dir, name):
    description = fmpy.read_model_description(str(fmu_dir / f"{name}.fmu"))
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    assert [u.variable for u in description.outputs] == outputs
    assert all(u.dependencies == [] for u in description.outputs)
    assert [u.variable for u in description.initialUnknowns] == outputs


def test_the_python_estimator_refuses_what_pythonfmu_lets_through_without_advancing(fmu_dir):
    data = run_fresh(f"""
        import ctypes, json, sys
        sys.path.insert(0, "tests")
        import fmpy
        from fmpy.fmi2 import FMU2Slave
        from estimator_traces import braking
        from roadmu.fmi import fmi_logging
        path = {str(fmu_dir / "FrictionEstimator.fmu")!r}
        md = fmpy.read_model_description(path)
        vr = {{v.name: v.valueReference for v in md.modelVariables}}
        slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="rules")
        raw = slave.dll
        trace = braking(duration=3.0)
        inputs = [vr[n] for n in ("vx", "omega_fl", "omega_fr", "omega_rl", "omega_rr", "p_fl", "p_fr", "p_rl", "p_rr", "mass")]
        def mu():
            return slave.getReal([vr["mu_hat_fl"]])[0]
        with fmi_logging.capture() as messages:
            slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=True)
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.exitInitializationMode()
            for k in range(2000):
                t, vx, omega, p, m = trace.row(k)
                slave.setReal(inputs, [vx, *omega, *p, m])
                slave.doStep(t, 1e-3)
            t = 2.0
            before = mu()
            result = {{"h0": raw.fmi2DoStep(slave.component, t, 0.0, 1), "h-": raw.fmi2DoStep(slave.component, t, -1e-3, 1)}}
            result["mu_after_refused_steps"] = mu() == before
            set_status = raw.fmi2SetInteger(slave.component, (ctypes.c_uint * 1)(vr["input_set"]), 1, (ctypes.c_int * 1)(4))
            result["input_set"] = [set_status, slave.getInteger([vr["input_set"]])[0]]
            state = slave.getFMUstate()
            blob = slave.serializeFMUstate(state)
            bad = ctypes.c_void_p()
            result["deserialize"] = raw.fmi2DeSerializeFMUstate(slave.component, (ctypes.c_char * len(blob)).from_buffer_copy(bytes(blob)), len(blob) // 2, ctypes.byref(bad))
            result["set_bad_state"] = raw.fmi2SetFMUstate(slave.component, bad)
            result["mu_after_bad_state"] = mu() == before
            slave.terminate()
            result["after_terminate"] = raw.fmi2DoStep(slave.component, t, 1e-3, 1)
            result["mu_after_terminate"] = mu() == before
            slave.freeInstance()
        result["errors"] = [m.message for m in messages if m.status == 3]
        print(json.dumps(result))
    """)
    assert data["h0"] == data["h-"] == data["after_terminate"] == 2  # fmi2Discard: refused
    assert data["mu_after_refused_steps"] and data["mu_after_bad_state"] and data["mu_after_terminate"]
    assert data["input_set"] == [
        0,
        EstimatorParams().input_set,
    ]  # ignored; getInteger reports the value in use
    assert data["deserialize"] == data["set_bad_state"] == 0
    errors = data["errors"]
    assert errors[0].startswith(
        "fmi2DoStep: the communication step size must be positive and finite (got h = 0"
    )
    assert "parameter input_set is fixed" in errors[2] and "state not restored" in errors[3]
    assert errors[4] == "fmi2DoStep: not allowed in state terminated; step refused"
