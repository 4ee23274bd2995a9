"""benchmarks/grid_sample_bytecodes.py charges every bytecode to the part of the estimator it runs in.

The profile is only worth reading while its parts name the estimator's functions as they are: a
renamed or moved function would silently be charged to its caller's part (or to none).
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from tests.estimator_traces import cycles

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "grid_sample_bytecodes.py"


@pytest.fixture(scope="module")
def profile():
    spec = importlib.util.spec_from_file_location("grid_sample_bytecodes", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def counts_over_two_brakings(profile, input_set: int):
    trace = cycles()
    rows = np.column_stack([trace.vx, trace.omega, trace.pressure, trace.mass]).tolist()
    estimator = FrictionEstimator(EstimatorParams(input_set=input_set))
    return profile.count_bytecodes(estimator, rows, start=0)


@pytest.fixture(scope="module")
def set_7_counts(profile):
    return counts_over_two_brakings(profile, 7)


def test_at_set_7_every_part_of_the_estimator_gets_bytecodes(profile, set_7_counts):
    counts = set_7_counts
    named = {part for _, _, part in profile.PARTS if part is not None}
    assert named - set(counts) == set()
    assert all(counts[part] > 0 for part in named)
    # every function the estimator runs belongs to one of them (the driver loop is not traced)
    assert counts["outside the estimator"] == 0


def test_the_paper_sets_run_none_of_set_7s_parts(profile):
    counts = counts_over_two_brakings(profile, 6)
    assert {part for part in counts if "(set 7)" in part} == set()
    assert counts["eq. 5 (numpy)"] > 0


def test_a_helper_two_parts_share_is_charged_to_its_caller(profile, set_7_counts, monkeypatch):
    # age_blocks (friction_floor.py) also ages the friction ceiling's evidence
    assert ("friction_floor", "age_blocks", None) in profile.PARTS
    counts = set_7_counts
    monkeypatch.setattr(profile, "PARTS", tuple(entry for entry in profile.PARTS if entry[2] is not None))
    charged_to_floor = counts_over_two_brakings(profile, 7)
    moved = charged_to_floor["friction floor (set 7)"] - counts["friction floor (set 7)"]
    assert moved > 0
    assert counts["friction ceiling (set 7)"] - charged_to_floor["friction ceiling (set 7)"] == moved
