"""The estimator's fast paths (the Python FMU's cost per step) give what the general paths give, value for value.

- a communication step between sample-grid points (``between_grid_points``) leaves the estimator as
  the full ``advance`` leaves it, at any step pattern;
- a plausible sample judged in one pass (``InputGuard._accept``) is the sample the per-signal checks
  give, with the same guard state after it, also with wheels at zero speed (standstill, locked
  under the brake, stuck);
- eq. 5 for one sample (``Network.one``) agrees with the batched network within a few ulp, and equal
  inputs of an axle's wheels give equal estimates;
- ``road_class_of`` is ``road_class`` for one value, ``road_classes`` it for four wheels, and the
  domain check of four wheels at once the per-wheel one;
- the friction floor's floors kept as the evidence changes are the block maxima it had computed at
  every sample, and its early return with no floor is the raise to them;
- the road memory skipping its ring while it holds no evidence publishes what the ring written at
  every sample gives, on a whole estimator and on random readings, speeds and floors.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from estimator_traces import braking, cycles

from roadmu.estimator.domain import MASS_INDEX, Domain
from roadmu.estimator.estimator import INPUT_SETS, EstimatorParams, FrictionEstimator
from roadmu.estimator.features import INPUT_SET_FEATURES
from roadmu.estimator.friction_floor import BLOCKS, BRAKE_NORM, MU_USED, SLIP, FrictionFloor
from roadmu.estimator.inputs import STUCK_WHEEL, InputGuard
from roadmu.estimator.network import Network, weights_path
from roadmu.estimator.per_wheel import valid_flags
from roadmu.estimator.road_class import BOUNDARIES, UNKNOWN, road_class, road_class_of, road_classes
from roadmu.estimator.road_memory import RoadMemory


def _full_path_only(estimator: FrictionEstimator) -> FrictionEstimator:
    """``estimator`` with the quiet path switched off: every step takes advance's general path."""
    estimator.between_grid_points = lambda t, h: False
    return estimator


def _state(estimator: FrictionEstimator) -> str:
    return json.dumps(estimator.get_state(), sort_keys=True)


@pytest.mark.parametrize("pattern_ms", [(1.0,), (0.5,), (7.0,), (1.0, 7.0, 3.0, 0.5), (10.0,)])
def test_a_quiet_step_leaves_the_estimator_as_the_full_path_does(pattern_ms):
    trace = cycles(step=5e-4)
    fast, full = FrictionEstimator(), _full_path_only(FrictionEstimator())
    t, k, index, quiet = 0.0, 0, 0, 0
    end = trace.time[-1] - 0.02
    while t < end:
        h = pattern_ms[index % len(pattern_ms)] * 1e-3
        k = int(round(t / 5e-4))
        _, vx, omega, pressure, mass = trace.row(k)
        quiet += fast.between_grid_points(t, h)
        assert fast.advance(t, h, vx, omega, pressure, mass) == full.advance(t, h, vx, omega, pressure, mass)
        assert _state(fast) == _state(full), f"state differs after the step at t = {t}"
        assert fast.messages == full.messages
        t += h
        index += 1
    if pattern_ms != (10.0,):
        assert quiet > 0  # the quiet path was taken


def test_a_quiet_step_clears_the_refresh_flags():
    trace = braking(decel=6.0, pressure_rate=300.0, pressure_max=90.0)
    estimator = FrictionEstimator()
    for k in range(len(trace.time)):
        estimator.step(*trace.row(k))
        if estimator.extractor.any_updated:
            break
    t = trace.time[k]
    assert estimator.between_grid_points(t + 1e-3, 1e-3)
    assert not estimator.extractor.any_updated and not estimator.extractor.updated.any()


def test_a_step_reaching_the_next_grid_point_within_the_tolerance_is_not_quiet():
    estimator = FrictionEstimator()
    estimator.advance(0.0, 1e-3, 20.0, [60.0] * 4, [0.0] * 4, 1500.0)
    assert estimator.between_grid_points(0.009, 1e-3)  # ends on the grid point: samples nothing
    assert not estimator.between_grid_points(0.009, 1.1e-3)  # holds it
    assert not estimator.between_grid_points(0.01 - 1e-9, 1e-9)  # starts within the tolerance
    assert not estimator.between_grid_points(0.0, 0.011)  # longer than a sample period


def _plausible_samples(rng: np.random.Generator, count: int):
    for _ in range(count):
        vx = float(rng.uniform(-0.4, 60.0))
        omega = rng.uniform(-1.0, 1.2 * max(vx, 1.0) / 0.334, 4).tolist()
        pressure = rng.uniform(-1.9, 299.0, 4).tolist()
        yield vx, omega, pressure, float(rng.uniform(800.0, 4000.0))


def test_a_plausible_sample_is_accepted_as_the_per_signal_checks_accept_it():
    rng = np.random.default_rng(13)
    fast, slow = InputGuard(), InputGuard()
    slow._plausible = lambda *args: False  # always the per-signal checks
    taken = 0
    for k, (vx, omega, pressure, mass) in enumerate(_plausible_samples(rng, 3000)):
        if k % 50 == 0:  # now and then a wheel at zero speed, braked or not: may become stuck
            omega[k % 4] = 0.0
            pressure[k % 4] = 0.0 if k % 100 else 10.0
        taken += fast._all_maxima_finite and fast._plausible(vx, omega, pressure, mass)
        t = 0.01 * k
        assert fast.check(t, vx, omega, pressure, mass) == slow.check(t, vx, omega, pressure, mass)
        assert json.dumps(fast.get_state()) == json.dumps(slow.get_state())  # NaN-safe comparison
    assert taken > 2500


def _wheels_at_zero_samples(rng: np.random.Generator, count: int, hold: int = 30):
    """Samples with wheels at zero speed: standstill, creeping, locked under the brake and stuck
    unbraked at speed (held ``hold`` samples at 10 ms, longer than the stuck time), now and then
    with a value out of range."""
    for k in range(count):
        if k % hold == 0:
            vx = float(rng.choice([0.0, 0.3, 2.9, 3.0, 3.1, 12.0, 30.0]))
            at_zero = rng.random(4) < 0.5
            pressure = rng.choice([0.0, 1.9, 2.0, 40.0], 4).tolist()
        omega = [0.0 if zero else vx / 0.334 + float(rng.normal(0.0, 0.2)) for zero in at_zero]
        if k % 97 == 0:
            omega[k % 4] = -5.0  # out of range: the per-signal checks
        yield vx, omega, list(pressure), 1500.0


def test_wheels_at_zero_speed_are_judged_as_the_per_signal_checks_judge_them():
    rng = np.random.default_rng(29)
    fast, slow = InputGuard(), InputGuard()
    slow._plausible = lambda *args: False
    at_rest, stuck = 0, 0
    for k, (vx, omega, pressure, mass) in enumerate(_wheels_at_zero_samples(rng, 6000)):
        at_rest += fast._plausible(vx, omega, pressure, mass) and min(map(abs, omega)) <= 1e-3
        t = 0.01 * k
        sample = fast.check(t, vx, omega, pressure, mass)
        assert sample == slow.check(t, vx, omega, pressure, mass), f"sample {k}"
        assert json.dumps(fast.get_state()) == json.dumps(slow.get_state()), f"state after sample {k}"
        stuck += bool(sample.fault_code & STUCK_WHEEL)
    assert at_rest > 1000 and stuck > 100  # both paths were taken, and stuck wheels were flagged


@pytest.mark.parametrize(
    "vx, omega, pressure, mass",
    [
        (math.nan, [60.0] * 4, [0.0] * 4, 1500.0),
        (20.0, [60.0, math.inf, 60.0, 60.0], [0.0] * 4, 1500.0),
        (20.0, [60.0] * 4, [0.0, 0.0, -math.inf, 0.0], 1500.0),
        (20.0, [60.0] * 4, [0.0] * 4, math.inf),
        (-0.6, [60.0] * 4, [0.0] * 4, 1500.0),
        (20.0, [60.0] * 4, [0.0, 300.5, 0.0, 0.0], 1500.0),
    ],
)
def test_an_implausible_sample_takes_the_per_signal_checks(vx, omega, pressure, mass):
    guard = InputGuard()
    assert not guard._plausible(vx, omega, pressure, mass)
    assert guard.check(0.0, vx, omega, pressure, mass).fault_code != 0


@pytest.mark.parametrize("input_set", INPUT_SETS)
def test_one_sample_network_agrees_with_the_batched_one(input_set):
    network = Network.load(weights_path(input_set))
    n = INPUT_SET_FEATURES[input_set]
    rng = np.random.default_rng(input_set)
    for _ in range(200):
        features = rng.uniform(-0.2, 1.2, (4, 10)) * np.concatenate([network.feature_max, np.ones(10 - n)])
        expected = network(features[:, :n])
        np.testing.assert_allclose(network.one(features.tolist()), expected, rtol=0, atol=1e-14)
        np.testing.assert_allclose(network.one(features), expected, rtol=0, atol=1e-14)
        same = np.repeat(features[:1], 4, axis=0)
        mu = network.one(same)
        if network.per_wheel:  # the shipped weights: one network per axle
            assert mu[0] == mu[1] and mu[2] == mu[3]
        else:
            assert mu[0] == mu[1] == mu[2] == mu[3]


@pytest.mark.parametrize("shift", [100.0, -100.0])
def test_one_sample_network_clips_to_the_files_range(shift):
    with np.load(weights_path(7)) as data:
        arrays = {name: data[name] for name in data.files}
    arrays["b4"] = arrays["b4"] + shift
    network = Network(arrays)
    features = np.ones((4, 10))
    assert (
        network.one(features)
        == network(features).tolist()
        == [network.output_range[0 if shift < 0 else 1]] * 4
    )


def test_road_class_of_one_value_is_road_class():
    values = [-1.0, 0.0, math.nan, 2.0, *BOUNDARIES.tolist()]
    values += [np.nextafter(b, -1.0) for b in BOUNDARIES] + [np.nextafter(b, 2.0) for b in BOUNDARIES]
    for mu in values:
        assert road_class_of(float(mu)) == int(road_class(np.array([mu]))[0])


def test_one_sample_network_returns_estimates_inside_the_range_as_the_clip_does():
    network = Network.load(weights_path(7))
    low, high = network.output_range
    nan = math.nan
    cases = ([0.1, 0.5, 0.9, 1.0], [low, high, low, high], [nan, 0.5, 2.0, 0.1], [0.5, nan, -1.0, 0.3])
    cases += ([0.5, nan, 0.3, 0.2], [-1.0, 2.0, nan, 0.5], [nan] * 4, [0.5, 0.5, 0.5, high + 1e-12])
    for mus in cases:
        network._one = lambda features, mus=mus: list(mus)
        clipped = [low if mu < low else high if mu > high else mu for mu in mus]
        assert repr(network.one(None)) == repr(clipped)  # NaN-safe


def test_road_classes_of_four_wheels_are_road_class_of_each():
    values = [-1.0, 0.0, math.nan, 0.2, 0.35, 0.5, 0.8, 0.9, 2.0]
    for k in range(len(values) - 3):
        mu = values[k : k + 4]
        for estimated in ([True] * 4, [False] * 4, [True, False, True, False]):
            expected = [road_class_of(m) if e else UNKNOWN for m, e in zip(mu, estimated, strict=True)]
            assert road_classes(mu, estimated) == expected


def _floor_rows(rng: np.random.Generator) -> list[list[float]]:
    """Feature rows whose used friction, brake demand and slip wander over every rule of the floor."""
    rows = []
    for _ in range(4):
        row = [0.0] * 10
        row[MU_USED] = float(rng.choice([0.1, 0.3, 0.6, 0.8]))
        row[BRAKE_NORM] = row[MU_USED] + float(rng.choice([0.0, 0.05, 0.3], p=[0.6, 0.35, 0.05]))
        row[SLIP] = float(rng.choice([0.05, 0.7], p=[0.98, 0.02]))
        rows.append(row)
    return rows


def test_the_floors_kept_as_the_evidence_changes_are_the_block_maxima():
    rng = np.random.default_rng(13)
    floor = FrictionFloor(0.01, 10)
    mu = [0.1, 0.1, 0.1, 0.1]
    rows = _floor_rows(rng)
    raised = 0
    for k in range(6000):
        if k % 20 == 0:  # a road holds for a while, so that evidence builds up
            rows = _floor_rows(rng)
        braking = k % 1500 < 1200
        if k % 100 == 0:
            mu = rng.choice([-0.1, 0.0, 0.1, 0.3, 0.95, math.nan], 4).tolist()
        updated = (rng.random(4) < 0.7).tolist()
        published = floor.apply(list(mu), braking, rows, updated)
        maxima = [max(floor.evidence[w * BLOCKS : (w + 1) * BLOCKS]) for w in range(4)]
        assert floor.floors == (maxima if braking else [0.0] * 4)
        expected = [f if f > m else m for m, f in zip(mu, maxima, strict=True)] if braking else mu
        assert repr(published) == repr(expected)  # NaN-safe
        raised += published != mu
    assert raised > 500


def test_a_restored_friction_floor_has_the_floors_of_its_evidence():
    floor = FrictionFloor(0.01, 10)
    rows = [[0.0] * 10 for _ in range(4)]
    for row in rows:
        row[MU_USED] = row[BRAKE_NORM] = 0.6
    for _ in range(12):
        floor.apply([0.1] * 4, True, rows, [True] * 4)
    assert floor.floors == [0.9] * 4
    other = FrictionFloor(0.01, 10)
    other.set_state(json.loads(json.dumps(floor.get_state())))
    assert other.floors == floor.floors and other.get_state() == floor.get_state()


def _always_recording(memory: RoadMemory) -> RoadMemory:
    """``memory`` that writes and reads its ring at every sample (its general path)."""
    follow = memory.follow

    def recording(mu, vx, floors):
        memory.evidence_bin = 1 << 60  # "evidence ahead": never clean
        return follow(mu, vx, floors)

    memory.follow = recording
    return memory


@pytest.mark.parametrize("mu_default", [0.9, 0.1])
def test_the_road_memory_skipping_its_ring_publishes_what_the_full_ring_gives(mu_default):
    rng = np.random.default_rng(7)
    fast = RoadMemory(2.8, 0.01, mu_default)
    full = _always_recording(RoadMemory(2.8, 0.01, mu_default))
    front, floors, vx = [0.9, 0.9], [0.0] * 4, 20.0
    skipped = 0
    for k in range(20000):
        if k % 37 == 0:  # readings hold for a while: ice, no ice, NaN
            front = rng.choice([0.05, 0.15, 0.3, 0.9, math.nan], 2, p=[0.1, 0.1, 0.2, 0.55, 0.05]).tolist()
        if k % 53 == 0:
            floors = rng.choice([0.0, 0.35, 0.9], 4, p=[0.85, 0.1, 0.05]).tolist()
        if k % 300 == 0:
            vx = float(rng.choice([0.0, 0.4, 5.0, 20.0, 45.0, math.nan]))
        mu = [*front, *rng.choice([-0.05, 0.1, 0.5, 0.9], 2, p=[0.05, 0.3, 0.3, 0.35]).tolist()]
        before = fast.filled
        assert repr(fast.follow(list(mu), vx, floors)) == repr(full.follow(list(mu), vx, floors))
        skipped += fast.filled > before and fast.evidence_bin < fast.filled - fast.size
    assert skipped > 1000


def test_an_estimator_skipping_the_road_memorys_ring_publishes_as_one_writing_it_always():
    trace = cycles()
    fast = FrictionEstimator()
    full = FrictionEstimator()
    _always_recording(full.road_memory)
    for k in range(len(trace.time)):
        fast.step(*trace.row(k))
        full.step(*trace.row(k))
        assert fast.wheel_values("mu_hat") == full.wheel_values("mu_hat")
        assert fast.wheel_values("road_class") == full.wheel_values("road_class")


def test_the_valid_flags_of_four_backed_usable_full_wheels_are_the_per_wheel_ones():
    rng = np.random.default_rng(3)
    common = 0
    for _ in range(3000):
        backed, usable, inside = ((rng.random(4) < 0.9).tolist() for _ in range(3))
        clean = rng.choice([0, 5, 9, 10], 4, p=[0.05, 0.05, 0.05, 0.85]).tolist()
        expected = [
            b and ok and count >= 10 and i
            for b, ok, count, i in zip(backed, usable, clean, inside, strict=True)
        ]
        flags = valid_flags(backed, usable, clean, inside, 10)
        assert flags == expected and all(type(flag) is bool for flag in flags)
        common += all(backed) and all(usable) and min(clean) >= 10
    assert common > 500


def test_outputs_read_as_arrays_and_restore_from_a_state():
    estimator = FrictionEstimator(EstimatorParams(input_set=6))
    assert estimator.mu_hat.dtype == float and estimator.road_class.dtype == np.int64
    assert estimator.valid.dtype == bool and estimator.mu_hat.shape == (4,)
    estimator.mu_hat = [0.1, 0.2, 0.3, 0.4]
    assert estimator.wheel_values("mu_hat") == [0.1, 0.2, 0.3, 0.4]
    state = estimator.get_state()
    other = FrictionEstimator(EstimatorParams(input_set=6))
    other.set_state(json.loads(json.dumps(state)))
    assert _state(other) == _state(estimator)


@pytest.mark.parametrize("input_set", [6, 7])
def test_the_domain_check_of_four_wheels_at_once_is_the_per_wheel_one(input_set):
    domain = Domain.load(weights_path(input_set), INPUT_SET_FEATURES[input_set])
    per_wheel = Domain.load(weights_path(input_set), INPUT_SET_FEATURES[input_set])
    object.__setattr__(per_wheel, "_all_inside", lambda rows, estimated: False)
    low, high = np.array(domain.feature_min), np.array(domain.feature_max)
    n = len(low)
    rng = np.random.default_rng(input_set)
    inside = 0
    for k in range(2000):
        rows = low + (high - low) * rng.uniform(-0.02, 1.02 if k % 3 else 1.0, (4, n))
        if k % 7 == 0:
            rows[:, : min(2, n)] = high[: min(2, n)]  # on the bounds: inside
        rows = np.concatenate([rows, np.zeros((4, 10 - n))], axis=1).tolist()
        estimated = [bool(v) for v in rng.random(4) < (0.95 if k % 2 else 1.0)]
        mass = float(rng.uniform(low[MASS_INDEX] - 50.0, high[MASS_INDEX] + 50.0))
        flags = domain.in_domain_flags(rows, mass, estimated)
        assert flags == per_wheel.in_domain_flags(rows, mass, estimated)
        inside += all(flags)
    assert 100 < inside < 2000
