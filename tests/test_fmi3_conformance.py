"""The FMI 3 variants of the C FMUs against the FMI 2 call-rule table (roadmu/fmi/fmi2_call_rules.toml),
each call made as its FMI 3 counterpart (roadmu/fmi/conformance.py with its FMI 3 driver, conformance_fmi3.py): both versions run on one
runtime core, so they answer every cell alike; plus a wrong instantiationToken and a NULL instance.

Each FMU runs in a fresh interpreter (run_fresh), one process per FMU for the whole table.
"""

from __future__ import annotations

import copy

import pytest
from conftest import run_fresh

from roadmu.fmi.conformance import check_fmu, load_rules
from roadmu.fmi.conformance_fmi3 import NO_FMI3_COUNTERPART

NAMES = ("VehicleDynamics", "FrictionEstimatorNative")
RULES = load_rules()


@pytest.fixture(scope="module")
def cells(fmu_dir):
    """FMU name -> [(call, state, expected, got)] for the whole table."""
    results = {}

    def run(name: str) -> list:
        if name not in results:
            results[name] = run_fresh(f"""
                import json
                from roadmu.fmi.conformance import check_fmu
                cells = check_fmu({str(fmu_dir / "fmi3" / f"{name}.fmu")!r})
                print(json.dumps([[c.call, c.state, c.expected, c.got] for c in cells]))
            """)
        return results[name]

    return run


@pytest.mark.parametrize("name", NAMES)
def test_the_fmi3_variants_answer_the_call_rule_table_as_the_fmi2_ones(cells, name):
    table = cells(name)
    assert [row for row in table if row[2] != row[3]] == []
    covered = {row[0] for row in table}
    expected = {rule["call"] for rule in RULES["rule"]} - set(NO_FMI3_COUNTERPART)
    assert (
        expected <= covered
    )  # every rule with an FMI 3 counterpart ran (both FMUs have every variable kind)
    assert sum(row[0].endswith("with a NULL instance") for row in table) == 19
    assert ["fmi3InstantiateCoSimulation with a wrong instantiationToken", "-", "null", "null"] in table


def test_the_driver_reports_a_cell_the_fmu_does_not_meet(fmu_dir):
    rules = copy.deepcopy(RULES)
    rules["rule"] = [{"call": "fmi2DoStep", "expect": {"terminated": "ok", "stepComplete": "ok"}}]
    result = {(c.call, c.state): c.passed for c in check_fmu(fmu_dir / "fmi3" / "VehicleDynamics.fmu", rules)}
    assert result[("fmi2DoStep", "stepComplete")] and not result[("fmi2DoStep", "terminated")]
