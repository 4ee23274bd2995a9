"""Every built FMU against the one FMI 2 call-rule table (roadmu/fmi/fmi2_call_rules.toml): the status of
each call in each state, a wrong GUID, a NULL instance; and ModelStructure dependencies.

Each FMU runs in a fresh interpreter (run_fresh), one process per FMU for the whole table.
"""

from __future__ import annotations

import copy

import fmpy
import pytest
from conftest import run_fresh

from roadmu.fmi.conformance import NOT_RUN, check_fmu, load_rules

C_FMUS = ("VehicleDynamics", "EmptyC", "FrictionEstimatorNative", "DriverInputs")
# The pythonfmu FMUs, each with the C guard in front of pythonfmu's binary (roadmu/fmi/pythonfmu_guard.py):
# the guard judges every call with the C runtime's FMI 2 layer, so they answer the whole table as the
# C FMUs do, the NULL-instance and wrong-GUID cells too. Nothing of the table is left that they cannot
# meet, so there are no xfails; what the guard cannot change (do_step cannot return fmi2Warning, an
# unguarded win64 DLL without mingw-w64) is outside the table and in the FrictionEstimator readme.
PYTHON_FMUS = ("FrictionEstimator", "EmptyPython", "FrictionEstimatorModelBased")
FMUS = (*C_FMUS, *PYTHON_FMUS)
RULES = load_rules()
CALLS = [rule["call"] for rule in RULES["rule"]]


@pytest.fixture(scope="module")
def cells(fmu_dir):
    """FMU name -> {(call, state): (expected, got)} for the whole table."""
    results = {}

    def run(name: str) -> dict:
        if name not in results:
            data = run_fresh(f"""
                import json
                from roadmu.fmi.conformance import check_fmu
                cells = check_fmu({str(fmu_dir / f"{name}.fmu")!r})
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
@pytest.mark.parametrize("name", FMUS)
def test_every_fmu_follows_the_call_rules(cells, name, call):
    table = cells(name)
    if not any(c == call for c, _ in table):
        pytest.skip(f"{name} has no variable this call needs")
    assert _mismatches({k: v for k, v in table.items() if k[0] == call}, call) == []


@pytest.mark.parametrize("name", FMUS)
def test_every_fmu_refuses_a_wrong_guid_and_a_null_instance(cells, name):
    table = cells(name)
    assert table[("fmi2Instantiate with a wrong GUID", "-")] == ("null", "null")
    null_cells = {call: got for (call, _), (_, got) in table.items() if call.endswith("with a NULL instance")}
    assert len(null_cells) == 30 and set(null_cells.values()) == {"error"}, null_cells


@pytest.mark.parametrize("name", FMUS)
def test_every_cell_of_the_table_is_run(cells, name):
    assert [cell for cell, (_, got) in cells(name).items() if got == NOT_RUN] == []


def test_the_driver_reports_a_cell_the_fmu_does_not_meet(fmu_dir):
    rules = copy.deepcopy(RULES)
    rules["rule"] = [{"call": "fmi2DoStep", "expect": {"terminated": "ok", "stepComplete": "ok"}}]
    result = {
        (c.call, c.state): c.passed for c in check_fmu(fmu_dir / "EmptyC.fmu", rules, null_instance=False)
    }
    assert result[("fmi2DoStep", "stepComplete")] and not result[("fmi2DoStep", "terminated")]


@pytest.mark.parametrize("name", FMUS)
def test_no_output_feeds_through_from_an_input(fmu_dir, name):
    description = fmpy.read_model_description(str(fmu_dir / f"{name}.fmu"))
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    assert [u.variable for u in description.outputs] == outputs
    assert all(u.dependencies == [] for u in description.outputs)
    assert [u.variable for u in description.initialUnknowns] == outputs
