"""Input set 7's friction floor (friction_floor.py): a wheel that has just used more friction than a road
class allows is not on that class. Closed forms on feature rows fed one grid sample at a time: the
floor is the reference value of the lowest class the used friction leaves once it lasted a buffer
length, lasts between 0.75 and 1 s of braking, never lowers an estimate, ignores a short spike,
vanishes when the wheel saturates (a mu jump) and when the braking ends; on a split-mu run of the
catalogue it lifts the high side that the ABS releases."""

from __future__ import annotations

import numpy as np
import pytest
from native_helpers import vehicle_trace

from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from roadmu.estimator.features import FEATURE_NAMES
from roadmu.estimator.friction_floor import (
    BLOCKS,
    BRAKE_NORM,
    LOCK_SLIP,
    MU_USED,
    SLIP,
    WINDOW,
    FrictionFloor,
)
from roadmu.estimator.inputs import WHEELS

SAMPLE_TIME = 0.01  # s
BUFFER_LENGTH = 10


def _row(used: float, demand: float, slip: float = 0.1) -> list[float]:
    row = [0.0] * len(FEATURE_NAMES)
    row[MU_USED], row[BRAKE_NORM], row[SLIP] = used, demand, slip
    return row


def _feed(floor: FrictionFloor, samples, mu=(0.1, 0.1, 0.1, 0.1), braking=True) -> list[list[float]]:
    """Feed (used, demand[, slip]) of the front-left wheel per grid sample (the others idle); published mu."""
    out = []
    for sample in samples:
        rows = [_row(*sample)] + [_row(0.0, 0.0)] * 3
        out.append(floor.apply(list(mu), braking, rows, [True, False, False, False]))
    return out


def test_a_wheel_that_used_asphalt_friction_reads_at_least_asphalt_for_up_to_a_second():
    floor = FrictionFloor(SAMPLE_TIME, BUFFER_LENGTH)
    # 0.3 s at mu_used 0.8 with the brake demand matched (not saturated), then the ABS releases the
    # wheel (it uses 0.05) while the network reads ice (0.1).
    high = _feed(floor, [(0.8, 0.82)] * 30)
    released = _feed(floor, [(0.05, 0.02)] * 150)
    assert all(mu[0] == 0.9 for mu in high[BUFFER_LENGTH - 1 :])
    assert all(mu[1:] == [0.1, 0.1, 0.1] for mu in high)
    lasted = next(k for k, mu in enumerate(released) if mu[0] < 0.9) * SAMPLE_TIME
    assert WINDOW * (BLOCKS - 1) / BLOCKS - SAMPLE_TIME <= lasted <= WINDOW
    assert all(mu[0] == 0.1 for mu in released[round(WINDOW / SAMPLE_TIME) :])


@pytest.mark.parametrize(
    ("used", "floor_value"), [(0.05, 0.1), (0.19, 0.1), (0.2, 0.35), (0.49, 0.35), (0.5, 0.9)]
)
def test_the_floor_is_the_lowest_class_the_used_friction_leaves_once_it_lasted(used, floor_value):
    floor = FrictionFloor(SAMPLE_TIME, BUFFER_LENGTH)
    published = _feed(floor, [(used, used)] * BUFFER_LENGTH)  # over a network reading of 0.1
    assert [mu[0] for mu in published[:-1]] == [0.1] * (BUFFER_LENGTH - 1)
    assert published[-1][0] == floor_value


def test_a_spike_shorter_than_a_buffer_length_is_no_evidence():
    floor = FrictionFloor(SAMPLE_TIME, BUFFER_LENGTH)
    spikes = [(0.8, 0.8)] * (BUFFER_LENGTH - 1) + [(0.1, 0.1)]  # nine noisy samples, then ice again
    assert all(mu[0] == 0.1 for mu in _feed(floor, spikes * 20))


def test_the_floor_never_lowers_an_estimate():
    floor = FrictionFloor(SAMPLE_TIME, BUFFER_LENGTH)
    assert _feed(floor, [(0.3, 0.3)] * 20, mu=(0.9, 0.6, 0.35, 0.1))[-1] == [0.9, 0.6, 0.35, 0.1]


def test_a_saturating_wheel_drops_its_evidence_and_takes_none_for_a_buffer_length():
    floor = FrictionFloor(SAMPLE_TIME, BUFFER_LENGTH)
    _feed(floor, [(0.8, 0.8)] * 30)
    # A jump to ice: the brake demands 0.6, the road returns 0.1 (saturation); then the buffer means
    # still mix in asphalt (0.6 used, demand matched) for a buffer length: no evidence, the floor is
    # gone at once.
    jump = _feed(floor, [(0.1, 0.6)] + [(0.6, 0.6)] * (BUFFER_LENGTH - 1))
    assert all(mu[0] == 0.1 for mu in jump)
    after = _feed(floor, [(0.6, 0.6)] * BUFFER_LENGTH)  # settled: a buffer length of 0.6 is evidence again
    assert [mu[0] for mu in after] == [0.1] * (BUFFER_LENGTH - 1) + [0.9]


def test_a_locking_wheel_drops_its_evidence():
    # A heavy wheel locks on a new road within two samples: brake demand and used friction stay within
    # the saturation margin (0.08 apart), but its mean slip passes LOCK_SLIP.
    floor = FrictionFloor(SAMPLE_TIME, BUFFER_LENGTH)
    assert _feed(floor, [(0.8, 0.8)] * 30)[-1][0] == 0.9
    locking = _feed(floor, [(0.7, 0.78, LOCK_SLIP - 0.01), (0.7, 0.78, LOCK_SLIP + 0.01)])
    assert [mu[0] for mu in locking] == [0.9, 0.1]


def test_a_braking_end_clears_every_wheels_evidence():
    floor = FrictionFloor(SAMPLE_TIME, BUFFER_LENGTH)
    assert _feed(floor, [(0.8, 0.8)] * BUFFER_LENGTH)[-1][0] == 0.9
    assert _feed(floor, [(0.0, 0.0)], braking=False)[0][0] == 0.1
    assert _feed(floor, [(0.05, 0.05)])[0][0] == 0.1  # the next braking starts without evidence


@pytest.mark.parametrize(("input_set", "has_floor"), [(4, False), (5, False), (6, False), (7, True)])
def test_only_input_set_7_has_the_floor(input_set, has_floor):
    estimator = FrictionEstimator(EstimatorParams(input_set=input_set))
    assert (estimator.floor is not None) == has_floor


def test_on_the_split_road_the_floor_lifts_the_high_side_that_the_abs_releases(vehicle_fmu):
    # split_25 (asphalt left, ice right): the estimator with and without the floor on the same trace.
    # The native FMU matches the Python one to 1e-6 on this run too (tests/test_native_parity.py), so
    # this shows that the parity covers the floor.
    trace = vehicle_trace(vehicle_fmu, "split_25")
    published = {}
    for name, keep in (("floor", True), ("none", False)):
        estimator = FrictionEstimator(EstimatorParams(input_set=7))
        if not keep:
            estimator.floor.apply = lambda mu, braking, rows, updated: mu
        rows = []
        for k in range(len(trace)):
            t = trace["time"][k]
            omega = [trace[f"omega_{w}"][k] for w in WHEELS]
            pressure = [trace[f"p_{w}"][k] for w in WHEELS]
            estimator.advance(t, 1e-3, trace["vx"][k], omega, pressure, trace["mass"][k])
            rows.append(estimator.wheel_values("mu_hat"))
        published[name] = np.array(rows)
    lifted = published["floor"] > published["none"]
    assert lifted[:, :2].any()  # the left (asphalt) wheels
    assert not lifted[:, 3].any()  # the rear right, on ice, is never lifted
    assert (published["floor"] >= published["none"]).all()
