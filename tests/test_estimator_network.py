"""Eq. 5 network: weight files, normalisation from the file, shared vs per-wheel weights, shipped weights."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from roadmu.estimator.domain import Domain
from roadmu.estimator.estimator import INPUT_SETS, EstimatorParams
from roadmu.estimator.features import FEATURE_NAMES, INPUT_SET_FEATURES
from roadmu.estimator.network import HIDDEN, WEIGHTS_DIR, Network, layer_shapes, save_weights


def random_arrays(input_set: int, wheels: int | None, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    lead = () if wheels is None else (wheels,)
    shapes = layer_shapes(input_set)
    arrays = {name: rng.normal(size=lead + shape) for name, shape in shapes.items()}
    arrays["feature_names"] = np.array(FEATURE_NAMES[:input_set])
    arrays["feature_max"] = np.array([50.0, 15.0, 1.0, 3000.0, 200.0, 2000.0][:input_set])
    arrays["output_range"] = np.array([-100.0, 100.0])
    return arrays


def reference_mlp(arrays, x, wheel=None):
    """Eq. 5 written out for one wheel, as a check of the batched implementation."""
    pick = (lambda a: a) if wheel is None else (lambda a: a[wheel])
    h = x / arrays["feature_max"]
    for layer in (1, 2, 3):
        h = np.tanh(pick(arrays[f"W{layer}"]) @ h + pick(arrays[f"b{layer}"]))
    return float((pick(arrays["W4"]) @ h + pick(arrays["b4"]))[0])


# A braking wheel's features, by name (units of roadmu.estimator.features).
TYPICAL_FEATURES = {
    "V0": 20.0,
    "dVx": -6.0,
    "slip": 0.05,
    "mass": 2150.0,
    "P": 60.0,
    "dP": 300.0,
    "mu_used": 0.6,
    "brake_norm": 0.6,
    "slip_slope": 12.0,
    "slip_adapted": 0.04,
}


def features_for(input_set: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = INPUT_SET_FEATURES[input_set]
    base = np.array([TYPICAL_FEATURES[name] for name in FEATURE_NAMES[:n]])
    return base * (1 + 0.2 * rng.normal(size=(4, n)))


def test_forty_neurons_in_four_layers():
    network = Network(random_arrays(6, None))
    sizes = [w.shape[-1] for w in network._weights]  # shared: stored transposed, outputs last
    assert sizes == [HIDDEN, HIDDEN, HIDDEN, 1] and sum(sizes) == 40


@pytest.mark.parametrize("input_set", [4, 5, 6])
def test_shared_weights_match_eq5_per_wheel(input_set):
    arrays = random_arrays(input_set, None)
    x = features_for(input_set)
    mu = Network(arrays)(x)
    assert mu.shape == (4,)
    for wheel in range(4):
        assert mu[wheel] == pytest.approx(reference_mlp(arrays, x[wheel]), rel=1e-12)


def test_per_wheel_weights_use_each_wheels_own_network():
    arrays = random_arrays(6, 4)
    x = features_for(6)
    mu = Network(arrays)(x)
    for wheel in range(4):
        assert mu[wheel] == pytest.approx(reference_mlp(arrays, x[wheel], wheel), rel=1e-12)
    assert len(set(np.round(mu, 9))) == 4


def test_normalisation_comes_from_the_file():
    arrays = random_arrays(6, None)
    x = features_for(6)
    mu = Network(arrays)(x)
    scaled = dict(arrays, feature_max=arrays["feature_max"] * 2.0, W1=arrays["W1"] * 2.0)
    np.testing.assert_allclose(Network(scaled)(x), mu, rtol=1e-12)
    changed = dict(arrays, feature_max=arrays["feature_max"] * 2.0)
    assert not np.allclose(Network(changed)(x), mu)


def test_output_is_clipped_to_the_files_range():
    arrays = dict(random_arrays(6, None), output_range=np.array([0.0, 1.2]))
    arrays["b4"] = np.array([50.0])
    np.testing.assert_array_equal(Network(arrays)(features_for(6)), 1.2)


def test_malformed_weights_are_rejected():
    arrays = random_arrays(6, None)
    with pytest.raises(ValueError, match="W2"):
        Network(dict(arrays, W2=np.zeros((HIDDEN, HIDDEN + 1))))
    with pytest.raises(ValueError, match="feature_max"):
        Network({k: v for k, v in arrays.items() if k != "feature_max"})


def test_save_weights_is_byte_reproducible_and_loads_back(tmp_path):
    arrays = random_arrays(5, 4)
    first = save_weights(tmp_path / "a.npz", arrays)
    second = save_weights(tmp_path / "b.npz", arrays)
    assert first == second
    x = features_for(5)
    np.testing.assert_array_equal(Network.load(tmp_path / "a.npz")(x), Network(arrays)(x))


def test_the_shipped_weights_are_the_trained_ones_of_the_model_card():
    from roadmu.training.config import TrainConfig

    card = json.loads((WEIGHTS_DIR / "model_card.json").read_text())
    config = TrainConfig.load()
    assert card["status"] == "trained"
    assert set(card["files"]) == {f"input_set_{n}.npz" for n in INPUT_SETS}
    assert card["default_input_set"] == EstimatorParams().input_set == 7
    for name, entry in card["files"].items():
        n = INPUT_SET_FEATURES[entry["input_set"]]
        assert hashlib.sha256((WEIGHTS_DIR / name).read_bytes()).hexdigest() == entry["sha256"]
        assert entry["features"] == list(FEATURE_NAMES[:n])
        network = Network.load(WEIGHTS_DIR / name)
        assert network.feature_names == FEATURE_NAMES[:n]
        # The normalisation maxima live in the weight file and are those of the training config.
        np.testing.assert_array_equal(network.feature_max, config.feature_max[:n])
        # The training domain is in the file and in the card, and the card states the network's cost.
        domain = Domain.load(WEIGHTS_DIR / name, n)
        assert [entry["training_domain"][f]["min"] for f in FEATURE_NAMES[:n]] == list(domain.feature_min)
        assert entry["multiply_accumulates_per_wheel"] == {4: 403, 5: 416, 6: 429, 7: 481}[entry["input_set"]]
        assert entry["trained_on"].startswith(
            "every run" if entry["input_set"] == 7 else "the grid's reference"
        )
        assert network.per_wheel == entry["per_axle"]
        x = features_for(entry["input_set"])
        same_inputs = np.repeat(x[:1], 4, axis=0)
        mu = network(same_inputs)
        if entry["per_axle"]:  # one network per axle: left and right wheels agree, front and rear may not
            assert mu[0] == mu[1] and mu[2] == mu[3]
