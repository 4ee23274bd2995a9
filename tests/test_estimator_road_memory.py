"""Input set 7's road memory (road_memory.py): a rear wheel reports the lower of its own estimate and
its same-side front wheel's ice reading of the road under it, one wheelbase after the front wheel read
it, and at least the front's friction floor there. Closed forms at constant speed: the rear wheel takes
the front's ice reading (and floor) after L / v, within one bin of road; the sides stay apart; higher
front readings never move a rear wheel, only floors lift it."""

from __future__ import annotations

import pytest

from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from roadmu.estimator.road_memory import BIN_LENGTH, WHEELBASE_MAX, RoadMemory

SAMPLE_TIME = 0.01  # s
WHEELBASE = 2.8  # m


def _drive(memory: RoadMemory, speed: float, seconds: float, mu, floors=None) -> list[list[float]]:
    """Feed ``mu(t)`` [fl, fr, rl, rr] (and the wheels' ``floors(t)``, none by default) at constant
    ``speed`` [m/s]; the published estimates per sample."""
    floors = floors or (lambda t: [0.0] * 4)
    return [
        memory.follow(mu(k * SAMPLE_TIME), speed, floors(k * SAMPLE_TIME))
        for k in range(round(seconds / SAMPLE_TIME))
    ]


@pytest.mark.parametrize("speed", [5.0, 13.9, 30.0])
def test_the_rear_wheel_takes_the_front_wheels_ice_reading_one_wheelbase_later(speed):
    memory = RoadMemory(WHEELBASE, SAMPLE_TIME, 0.9)
    onset = 1.0  # s: from here the front-left wheel reads ice (0.1); the rear-left's own estimate stays 0.9
    published = _drive(memory, speed, 4.0, lambda t: [0.1 if t >= onset else 0.9, 0.9, 0.9, 0.9])
    first = next(k for k, mu in enumerate(published) if mu[2] < 0.9)
    # The rear wheel reaches the front's first ice sample after WHEELBASE of travel, give or take a bin
    # of road and one sample.
    delay = first * SAMPLE_TIME - onset
    tolerance = BIN_LENGTH / speed + 2 * SAMPLE_TIME
    assert delay == pytest.approx(WHEELBASE / speed, abs=tolerance)
    assert all(mu[2] == 0.1 for mu in published[first:])
    assert all(mu[3] == 0.9 and mu[1] == 0.9 for mu in published)  # the right side never sees it


def test_the_front_wheels_and_higher_readings_never_change():
    memory = RoadMemory(WHEELBASE, SAMPLE_TIME, 0.9)
    # Front-left reads snow (0.3: not ice evidence), front-right asphalt over a rear-right on snow.
    published = _drive(memory, 10.0, 3.0, lambda t: [0.3, 0.9, 0.9, 0.35])
    assert all(mu == [0.3, 0.9, 0.9, 0.35] for mu in published)


@pytest.mark.parametrize("speed", [5.0, 13.9, 30.0])
def test_the_rear_wheel_takes_the_front_wheels_floor_one_wheelbase_later(speed):
    memory = RoadMemory(WHEELBASE, SAMPLE_TIME, 0.9)
    onset = 1.0  # s: from here the front-left wheel has a floor of 0.9 (its estimate 0.9 too); the
    # rear-left's own estimate reads snow. The front's *estimate* alone never lifts a rear wheel.
    published = _drive(
        memory,
        speed,
        4.0,
        lambda t: [0.9, 0.9, 0.35, 0.35],
        lambda t: [0.9 if t >= onset else 0.0, 0.0, 0.0, 0.0],
    )
    first = next(k for k, mu in enumerate(published) if mu[2] > 0.35)
    delay = first * SAMPLE_TIME - onset
    assert delay == pytest.approx(WHEELBASE / speed, abs=BIN_LENGTH / speed + 2 * SAMPLE_TIME)
    assert all(mu[2] == 0.9 for mu in published[first:])
    assert all(mu[3] == 0.35 for mu in published)  # the right front has no floor: its rear keeps snow


def test_a_rear_wheel_reading_lower_than_the_fronts_ice_keeps_its_own():
    memory = RoadMemory(WHEELBASE, SAMPLE_TIME, 0.9)
    published = _drive(memory, 10.0, 3.0, lambda t: [0.15, 0.15, 0.05, 0.9])
    assert published[-1] == [0.15, 0.15, 0.05, 0.15]


def test_a_standing_car_carries_nothing_and_an_overlong_wheelbase_switches_it_off():
    memory = RoadMemory(WHEELBASE, SAMPLE_TIME, 0.9)
    assert _drive(memory, 0.0, 2.0, lambda t: [0.1, 0.1, 0.9, 0.9])[-1] == [0.1, 0.1, 0.9, 0.9]
    memory = RoadMemory(WHEELBASE_MAX + 1.0, SAMPLE_TIME, 0.9)
    assert _drive(memory, 20.0, 3.0, lambda t: [0.1, 0.1, 0.9, 0.9])[-1] == [0.1, 0.1, 0.9, 0.9]


@pytest.mark.parametrize(("input_set", "has_memory"), [(4, False), (5, False), (6, False), (7, True)])
def test_only_input_set_7_has_the_road_memory(input_set, has_memory):
    estimator = FrictionEstimator(EstimatorParams(input_set=input_set))
    assert (estimator.road_memory is not None) == has_memory
    if has_memory:
        assert estimator.road_memory.wheelbase == EstimatorParams().wheelbase
