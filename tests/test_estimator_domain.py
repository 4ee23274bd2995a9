"""Domain awareness: weights that record their training domain make the estimator flag a car outside
it (``in_domain_<wheel>`` false, estimate not valid) and warn about a calibration outside it; the
native FMU does the same, flag for flag and word for word. Weights without a domain bound nothing."""

from __future__ import annotations

import numpy as np
import pytest
from estimator_traces import braking

from roadmu.estimator.calibration import CALIBRATION_NAMES, PAPER_CAR
from roadmu.estimator.domain import Domain
from roadmu.estimator.estimator import INPUT_SETS, EstimatorParams, FrictionEstimator
from roadmu.estimator.inputs import WHEELS
from roadmu.estimator.network import WEIGHTS_DIR, save_weights, weights_path
from roadmu.evaluation.replay import run_fmu
from roadmu.fmi import fmi_logging
from roadmu.fmi.native_estimator import build_native_estimator
from roadmu.paths import REPO_ROOT

# A fleet of 1700-2600 kg cars with wheel radii 0.30-0.36 m (the rest of the calibration unbounded).
FEATURE_RANGE = {
    "V0": (0.0, 40.0),
    "dVx": (-12.0, 3.0),
    "slip": (-1.0, 1.0),
    "mass": (1700.0, 2600.0),
    "P": (-5.0, 250.0),
    "dP": (-3000.0, 3000.0),
    "mu_used": (-3.0, 3.0),
    "brake_norm": (-3.0, 3.0),
    "slip_slope": (-50.0, 50.0),
    "slip_adapted": (-1.0, 1.0),
}
CALIBRATION_RANGE = {"wheel_radius": (0.30, 0.36)}


@pytest.fixture(scope="module")
def weights(tmp_path_factory):
    directory = tmp_path_factory.mktemp("weights")
    for input_set in INPUT_SETS:
        with np.load(weights_path(input_set, WEIGHTS_DIR)) as shipped:
            arrays = {name: shipped[name] for name in shipped.files}
        names = [str(n) for n in arrays["feature_names"]]
        arrays["domain_min"] = np.array([FEATURE_RANGE[n][0] for n in names])
        arrays["domain_max"] = np.array([FEATURE_RANGE[n][1] for n in names])
        ranges = [CALIBRATION_RANGE.get(n, (-np.inf, np.inf)) for n in CALIBRATION_NAMES]
        arrays["calibration_min"] = np.array([r[0] for r in ranges])
        arrays["calibration_max"] = np.array([r[1] for r in ranges])
        save_weights(weights_path(input_set, directory), arrays)
    return directory


def _run(weights, mass, **params):
    estimator = FrictionEstimator(EstimatorParams(**params), weights_dir=weights)
    trace = braking(decel=6.0, slip=0.05, mass=mass, duration=4.0)
    in_domain, valid = [], []
    for k in range(len(trace.time) - 1):
        estimator.step(*trace.row(k))
        in_domain.append(estimator.in_domain.copy())
        valid.append(estimator.valid.copy())
    return estimator, np.array(in_domain), np.array(valid)


def test_a_car_outside_the_fleets_mass_range_raises_the_flag(weights):
    _, in_domain, valid = _run(weights, mass=1000.0)
    assert not in_domain.any() and not valid.any()
    estimator, in_domain, valid = _run(weights, mass=2150.0)
    assert in_domain.all() and valid.any()
    assert estimator.pop_messages() == []  # the paper's car is inside the calibration domain


def test_a_feature_outside_the_domain_clears_the_wheel_once_estimated(weights):
    # A stop from 45 m/s: V0 beyond the fleet's 40 m/s, the mass inside.
    estimator = FrictionEstimator(EstimatorParams(), weights_dir=weights)
    trace = braking(v_start=45.0, decel=6.0, duration=4.0)
    flags = []
    for k in range(len(trace.time) - 1):
        estimator.step(*trace.row(k))
        flags.append((estimator.estimated.copy(), estimator.in_domain.copy(), estimator.valid.copy()))
    estimated = np.array([f[0] for f in flags])
    in_domain = np.array([f[1] for f in flags])
    assert in_domain[~estimated].all()  # before the first estimate only the mass counts
    assert estimated.any() and not in_domain[estimated].any()
    assert not np.array([f[2] for f in flags]).any()


def test_a_calibration_outside_the_domain_warns_naming_it(weights):
    estimator = FrictionEstimator(EstimatorParams(wheel_radius=0.40), weights_dir=weights)
    messages = estimator.pop_messages()
    assert messages == [
        (
            "warning",
            "calibration wheel_radius = 0.4 m is outside the training domain [0.3, 0.36] m of "
            f"input_set_{EstimatorParams().input_set}.npz; the estimates extrapolate",
        )
    ]


def test_weights_without_a_domain_bound_nothing():
    with np.load(weights_path(6, WEIGHTS_DIR)) as shipped:
        arrays = {n: shipped[n] for n in shipped.files if not n.startswith(("domain_", "calibration_"))}
    domain = Domain.of(arrays, 6)
    assert domain.in_domain(np.full((4, 6), 1e9), 1e9, np.ones(4, dtype=bool)).all()
    assert domain.calibration_warnings(dict.fromkeys(CALIBRATION_NAMES, -1.0), "x") == []


def test_the_native_fmu_flags_and_warns_like_the_python_estimator(weights, tmp_path):
    native = build_native_estimator(REPO_ROOT / "fmu_src" / "FrictionEstimatorNative", tmp_path, weights)
    paper_radius = PAPER_CAR["wheel_radius"]
    for mass, radius in ((1000.0, paper_radius), (2150.0, 0.40)):
        trace = braking(decel=6.0, slip=0.05, mass=mass, duration=3.0)
        with fmi_logging.capture() as captured:
            result, _ = run_fmu(native, trace.structured(), {"wheel_radius": radius})
        python = FrictionEstimator(EstimatorParams(wheel_radius=radius), weights_dir=weights)
        expected = [text for level, text in python.pop_messages() if level == "warning"]
        flags = {"in_domain": [], "valid": []}
        for k in range(len(trace.time) - 1):
            python.step(*trace.row(k))
            flags["in_domain"].append(python.in_domain.copy())
            flags["valid"].append(python.valid.copy())
        for name in ("in_domain", "valid"):
            column = "in_domain" if name == "in_domain" else "mu_valid"
            native_flags = np.column_stack([result[f"{column}_{w}"] for w in WHEELS])
            np.testing.assert_array_equal(native_flags, np.array(flags[name]), err_msg=f"{mass} kg: {name}")
        assert [m.message for m in captured if m.status == 1] == expected
        assert len(expected) == (radius != paper_radius)
