"""Input set 7's friction ceiling (friction_ceiling.py): an axle whose wheels slip far while using little
friction is on ice. Closed forms on feature rows fed one grid sample at a time: the ceiling is ice's
reference value once both wheels of an axle slipped at least 15 % at less than 0.2 used friction for a
buffer length, one wheel alone (a yawing car) or a wheel that grips (ABS on asphalt) gives none, it
lasts between 0.75 and 1 s of braking, never raises an estimate and ends with the braking; on a mu jump
of the foreign suite's dev part it lowers only wheels on ice."""

from __future__ import annotations

import json

import numpy as np
import pytest

from roadmu.cosim import simulate_scenario
from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator
from roadmu.estimator.features import FEATURE_NAMES
from roadmu.estimator.friction_ceiling import SLIP_ADAPTED, SLIP_SATURATED, FrictionCeiling
from roadmu.estimator.friction_floor import BLOCKS, MU_USED, WINDOW
from roadmu.estimator.inputs import WHEELS
from roadmu.evaluation.scoring import RunTrace, score_run
from roadmu.scenarios.foreign import estimator_calibration
from roadmu.scenarios.suites import suite_scenario

SAMPLE_TIME = 0.01  # s
BUFFER_LENGTH = 10
NETWORK = (0.9, 0.9, 0.9, 0.9)  # the network reads asphalt on every wheel


def _row(slip: float, used: float) -> list[float]:
    row = [0.0] * len(FEATURE_NAMES)
    row[SLIP_ADAPTED], row[MU_USED] = slip, used
    return row


def _feed(ceiling: FrictionCeiling, samples, mu=NETWORK, braking=True) -> list[list[float]]:
    """Feed per grid sample (slip, used) of the front-left and front-right wheels (rears idle, gripping)."""
    out = []
    for left, right in samples:
        rows = [_row(*left), _row(*right), _row(0.01, 0.1), _row(0.01, 0.1)]
        out.append(ceiling.apply(list(mu), braking, rows, [True] * 4))
    return out


ICE = (0.2, 0.1)  # slipping 20 % at a used friction of 0.1


def test_an_axle_slipping_far_at_little_friction_reads_ice_after_a_buffer_length_for_up_to_a_second():
    ceiling = FrictionCeiling(SAMPLE_TIME, BUFFER_LENGTH)
    slipping = _feed(ceiling, [(ICE, ICE)] * 30)
    rolling = _feed(ceiling, [((0.01, 0.1), (0.01, 0.1))] * 150)  # the ABS lets both roll again
    assert [mu[0] for mu in slipping[: BUFFER_LENGTH - 1]] == [0.9] * (BUFFER_LENGTH - 1)
    assert all(mu[:2] == [0.1, 0.1] for mu in slipping[BUFFER_LENGTH - 1 :])
    assert all(mu[2:] == [0.9, 0.9] for mu in slipping + rolling)  # the rear axle never slipped
    lasted = next(k for k, mu in enumerate(rolling) if mu[0] > 0.1) * SAMPLE_TIME
    assert WINDOW * (BLOCKS - 1) / BLOCKS - SAMPLE_TIME <= lasted <= WINDOW
    assert all(mu[0] == 0.9 for mu in rolling[round(WINDOW / SAMPLE_TIME) :])


@pytest.mark.parametrize(
    ("slip", "used", "capped"),
    [
        (SLIP_SATURATED, 0.19, True),
        (SLIP_SATURATED - 0.001, 0.1, False),  # below saturation: a stiff tyre on ice or asphalt
        (0.3, 0.2, False),  # beyond the ice band's friction: ABS on snow or asphalt
    ],
)
def test_the_ceiling_needs_saturation_at_less_than_ice_band_friction(slip, used, capped):
    ceiling = FrictionCeiling(SAMPLE_TIME, BUFFER_LENGTH)
    published = _feed(ceiling, [((slip, used), (slip, used))] * BUFFER_LENGTH)
    assert published[-1][:2] == ([0.1, 0.1] if capped else [0.9, 0.9])


def test_one_wheel_of_an_axle_slipping_is_no_evidence():
    # a car that yaws reads its outer wheels' slip too high and its inner wheels' too low
    ceiling = FrictionCeiling(SAMPLE_TIME, BUFFER_LENGTH)
    assert all(mu == list(NETWORK) for mu in _feed(ceiling, [(ICE, (0.0, 0.1))] * 100))


def test_an_interrupted_run_is_no_evidence():
    ceiling = FrictionCeiling(SAMPLE_TIME, BUFFER_LENGTH)
    spikes = [(ICE, ICE)] * (BUFFER_LENGTH - 1) + [(ICE, (0.05, 0.1))]  # the mate regains grip once
    assert all(mu == list(NETWORK) for mu in _feed(ceiling, spikes * 10))


def test_the_ceiling_never_raises_an_estimate():
    ceiling = FrictionCeiling(SAMPLE_TIME, BUFFER_LENGTH)
    low = (0.05, 0.05, 0.9, 0.35)
    assert _feed(ceiling, [(ICE, ICE)] * 20, mu=low)[-1] == [0.05, 0.05, 0.9, 0.35]
    assert ceiling.capped == [True, True, False, False]


def test_a_braking_end_clears_the_evidence():
    ceiling = FrictionCeiling(SAMPLE_TIME, BUFFER_LENGTH)
    assert _feed(ceiling, [(ICE, ICE)] * BUFFER_LENGTH)[-1][0] == 0.1
    assert _feed(ceiling, [(ICE, ICE)], braking=False)[0][0] == 0.9
    assert ceiling.capped == [False] * 4
    assert _feed(ceiling, [((0.01, 0.1), (0.01, 0.1))])[0][0] == 0.9  # the next braking starts clean


@pytest.mark.parametrize(("input_set", "has_ceiling"), [(4, False), (5, False), (6, False), (7, True)])
def test_only_input_set_7_has_the_ceiling(input_set, has_ceiling):
    estimator = FrictionEstimator(EstimatorParams(input_set=input_set))
    assert (estimator.ceiling is not None) == has_ceiling


def _published(result: np.ndarray, calibration: dict, keep: bool) -> np.ndarray:
    estimator = FrictionEstimator(EstimatorParams(input_set=7, **calibration))
    if not keep:
        estimator.ceiling.apply = lambda mu, braking, rows, updated: mu
    rows = []
    for k in range(len(result)):
        omega = [result[f"omega_{w}"][k] for w in WHEELS]
        pressure = [result[f"p_{w}"][k] for w in WHEELS]
        estimator.advance(result["time"][k], 1e-3, result["vx"][k], omega, pressure, result["mass"][k])
        rows.append(estimator.wheel_values("mu_hat"))
    return np.array(rows)


@pytest.fixture(scope="module")
def suv_jump(vehicle_fmu) -> tuple[np.ndarray, dict]:
    """The dev part's suv_3400 (3400 kg, heavy front-biased brakes) braking with full ABS from asphalt
    onto ice: the vehicle FMU's record and the estimator calibration of that car."""
    scenario = suite_scenario("foreign", "suv_3400_jump_asphalt_ice_70")
    calibration = estimator_calibration(scenario, set(EstimatorParams.__dataclass_fields__))
    return simulate_scenario(scenario, vehicle_fmu), calibration


def test_on_a_mu_jump_the_ceiling_lowers_only_wheels_on_ice(suv_jump):
    # its wheels read asphalt for a while on ice without the ceiling
    result, calibration = suv_jump
    with_ceiling, without = _published(result, calibration, True), _published(result, calibration, False)
    truth = np.stack([result[f"mu_{w}"] for w in WHEELS], axis=1)
    lowered = with_ceiling < without
    assert lowered[:, :2].any() and lowered[:, 2:].any()  # fronts by their own evidence, rears too
    assert (truth[lowered] < 0.2).all()  # never a wheel on asphalt
    assert (with_ceiling <= without).all()
    # scored as `roadmu evaluate` scores it: 18.0 % outliers without the ceiling, 7.2 % with it
    shares = [_outlier_share(result, mu) for mu in (with_ceiling, without)]
    assert shares[0] < 0.5 * shares[1]


def _outlier_share(result: np.ndarray, mu: np.ndarray) -> float:
    trace = RunTrace(
        time=result["time"],
        vx=result["vx"],
        pressure={w: result[f"p_{w}"] for w in WHEELS},
        truth={w: result[f"mu_{w}"] for w in WHEELS},
        estimate={w: mu[:, j] for j, w in enumerate(WHEELS)},
    )
    return score_run(trace).overall.outlier_share


def _reference(samples, hold: int, block: int) -> list[list[float]]:
    """The rule as the module docstring states it, without fast paths: per wheel the refreshed samples
    in a row with the wheel and its axle mate slipping far at little friction; evidence in the block
    of the sample it arises in; capped while any of the last BLOCKS blocks has evidence."""
    runs, slipping, blocks, age, out = [0] * 4, [False] * 4, [[False] * BLOCKS for _ in range(4)], 0, []
    for mu, braking, rows, updated in samples:
        if not braking:
            runs, slipping, blocks, age = [0] * 4, [False] * 4, [[False] * BLOCKS for _ in range(4)], 0
            out.append(list(mu))
            continue
        age += 1
        if age == block:
            age, blocks = 0, [[False, *b[:-1]] for b in blocks]
        for w in range(4):
            if updated[w]:
                slipping[w] = rows[w][SLIP_ADAPTED] >= SLIP_SATURATED and rows[w][MU_USED] < 0.2
        for w in range(4):
            if updated[w]:
                runs[w] = runs[w] + 1 if slipping[w] and slipping[(1, 0, 3, 2)[w]] else 0
                blocks[w][0] = blocks[w][0] or runs[w] >= hold
        out.append([min(m, 0.1) if any(blocks[w]) else m for w, m in enumerate(mu)])
    return out


def test_the_ceiling_gives_what_its_rule_states_on_random_brakings():
    # random slips around the threshold, used friction around the ice band, wheels refreshed at random
    # and brakings that end: the fast paths (no wheel slipping, no evidence) change nothing
    rng = np.random.default_rng(7)
    samples = []
    for k in range(6000):
        braking = (k // 700) % 4 != 3
        if k % 30 == 0:  # per 0.3 s and wheel: how often it slips far at little friction
            share = rng.choice([0.0, 0.8, 0.9, 1.0], 4)
        draw = rng.random()  # one draw for all wheels: a whole axle stops slipping at once, too
        rows = [
            _row(0.2, 0.1) if draw < share[w] else _row(float(rng.uniform(0.1, 0.2)), 0.25) for w in range(4)
        ]
        updated = [bool(u) for u in rng.random(4) < 0.95]
        samples.append(([float(m) for m in rng.uniform(0.0, 1.0, 4)], braking, rows, updated))
    ceiling = FrictionCeiling(SAMPLE_TIME, BUFFER_LENGTH)
    published = [ceiling.apply(list(mu), braking, rows, updated) for mu, braking, rows, updated in samples]
    expected = _reference(samples, BUFFER_LENGTH, round(WINDOW / BLOCKS / SAMPLE_TIME))
    assert published == expected
    assert sum(p != list(s[0]) for p, s in zip(published, samples, strict=True)) > 100  # it did act


def test_a_state_saved_while_the_ceiling_holds_restores_it(suv_jump):
    # get_state while front wheels are capped on the ice; a fresh estimator given that state goes on
    # exactly as the original (the ceiling's evidence, runs and slipping flags are state)
    result, calibration = suv_jump
    inputs = [
        (
            result["time"][k],
            1e-3,
            result["vx"][k],
            [result[f"omega_{w}"][k] for w in WHEELS],
            [result[f"p_{w}"][k] for w in WHEELS],
            result["mass"][k],
        )
        for k in range(len(result))
    ]
    original = FrictionEstimator(EstimatorParams(input_set=7, **calibration))
    split = None
    for k, row in enumerate(inputs):
        original.advance(*row)
        if original.ceiling.capped[:2] == [True, True] and original.ceiling.runs[0] < BUFFER_LENGTH:
            split = k + 1  # held by evidence of earlier blocks, a new run under way or not
            break
    assert split is not None
    restored = FrictionEstimator(EstimatorParams(input_set=7, **calibration))
    restored.set_state(json.loads(json.dumps(original.get_state())))
    for row in inputs[split:]:
        original.advance(*row)
        restored.advance(*row)
        assert restored.wheel_values("mu_hat") == original.wheel_values("mu_hat")
