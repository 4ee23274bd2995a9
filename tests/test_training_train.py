"""Training: a small model trained from scratch reaches a stated accuracy on runs it never saw,
the same seed gives the same weights, and the export is what the estimator loads."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from training_support import write_grid  # noqa: E402

from roadmu.estimator.network import Network  # noqa: E402
from roadmu.training import dataset as datasets  # noqa: E402
from roadmu.training.config import CONFIG_PATH, TrainConfig  # noqa: E402
from roadmu.training.export import export  # noqa: E402
from roadmu.training.grid import load_grid  # noqa: E402
from roadmu.training.train import class_targets, selected_rows, train_network, validation_table  # noqa: E402

EPOCHS = 20


@pytest.fixture(scope="module")
def small(tmp_path_factory, vehicle_fmu):
    directory = tmp_path_factory.mktemp("train_grid")
    grid_path = write_grid(directory)
    dataset = datasets.get_dataset(
        grid_path, vehicle_fmu, jobs=2, cache_dir=directory / "cache", progress=False
    )
    config = TrainConfig.load(epochs=EPOCHS, batch_size=256, input_sets=[6])
    return grid_path, dataset, config


@pytest.fixture(scope="module")
def trained(small):
    _, dataset, config = small
    return train_network(dataset, 6, config, progress=False)


def test_a_small_model_reaches_the_stated_accuracy_on_held_out_runs(small, trained):
    _, dataset, config = small
    held_out = dataset.run_names[dataset.validation]
    assert {name.split("_")[0] for name in held_out} == {"ice", "snow", "asphalt"}  # the fixture covers all
    table = {
        row["mu"]: row
        for row in validation_table(
            dataset, trained.arrays, selected_rows(dataset, config, 6, validation=True)
        )
    }
    # Seeded, single-threaded and deterministic: this 24-run, 20-epoch model scores exactly this on the
    # 6 runs it did not train on (measured: MAE 0.0658, 18.6 % outliers). The margins absorb only
    # float differences between CPUs; a change of features, training or grid moves the figures
    # and must restate them here. Restated when the vehicle's sensor noise moved onto a 1 ms time
    # grid: the grid's 10 ms runs see other noise samples than one draw per step gave (was 10556
    # rows, MAE 0.0634, 17.1 %).
    assert table["all"]["rows"] == 10612
    assert table["all"]["mae"] == pytest.approx(0.0658, abs=0.002)
    assert table["all"]["outlier_share"] == pytest.approx(0.186, abs=0.005)
    for mu, mae in ((0.1, 0.0633), (0.35, 0.0788), (0.9, 0.0542)):
        assert table[mu]["mae"] == pytest.approx(mae, abs=0.003), table[mu]


def test_the_same_seed_gives_the_same_weights(small, trained):
    _, dataset, config = small
    again = train_network(dataset, 6, config, progress=False)
    for name in ("W1", "b1", "W2", "b2", "W3", "b3", "W4", "b4"):
        np.testing.assert_array_equal(again.arrays[name], trained.arrays[name])  # bit for bit


def test_the_export_is_a_weight_file_the_estimator_loads(small, trained, tmp_path):
    grid_path, dataset, config = small
    validation = {
        6: validation_table(dataset, trained.arrays, selected_rows(dataset, config, 6, validation=True))
    }
    card_path = export([trained], dataset, load_grid(grid_path), config, validation, tmp_path)
    network = Network.load(tmp_path / "input_set_6.npz")
    assert network.per_wheel == config.per_axle
    np.testing.assert_array_equal(network.feature_max, config.feature_max[:6])
    card = json.loads(card_path.read_text())
    assert card["status"] == "trained" and card["dataset_key"] == dataset.key
    assert card["seed"] == config.seed and card["torch_version"] == torch.__version__
    assert card["files"]["input_set_6.npz"]["validation"] == validation[6]


def test_class_targets_are_the_papers_reference_values():
    mu = np.array([0.05, 0.1, 0.2, 0.35, 0.5, 0.65, 0.9, 1.0])
    np.testing.assert_allclose(class_targets(mu), [0.1, 0.1, 0.35, 0.35, 0.35, 0.65, 0.9, 0.9])


def test_parallel_training_gives_the_one_process_weights(small):
    from roadmu.training.train import train_networks

    _, dataset, _ = small
    quick = TrainConfig.load(epochs=2, batch_size=1024, input_sets=[4, 7])
    parallel = list(train_networks(dataset, quick, jobs=2, progress=False))
    assert [network.input_set for network in parallel] == [4, 7]
    assert parallel[1].arrays["W1"].shape[-1] == 10  # set 7: the paper's six plus four physics features
    for network in parallel:
        alone = train_network(dataset, network.input_set, quick, progress=False)
        for name in ("W1", "b1", "W4", "b4", "domain_min", "domain_max"):
            np.testing.assert_array_equal(network.arrays[name], alone.arrays[name])


def test_a_reference_set_trains_and_validates_on_the_reference_car_alone(tmp_path, vehicle_fmu):
    from training_support import write_fleet_grid

    from roadmu.training.fleet import REFERENCE_NAME

    grid = write_fleet_grid(tmp_path)
    grid.write_text(grid.read_text().replace("speed_kmh = [50]", "speed_kmh = [35, 50, 65, 80]"))
    dataset = datasets.build_dataset(grid, vehicle_fmu, jobs=2, progress=False)
    config = TrainConfig.load(epochs=1, batch_size=1024, input_sets=[6, 7])
    assert config.vehicles[6] == "reference" and config.vehicles[7] == "fleet"  # training/config.toml
    reference = dataset.run_vehicles[dataset.run] == REFERENCE_NAME
    assert (dataset.rows(False) & reference).any() and (dataset.rows(False) & ~reference).any()
    for validation in (False, True):
        assert np.array_equal(
            selected_rows(dataset, config, 6, validation), dataset.rows(validation) & reference
        )
        assert np.array_equal(selected_rows(dataset, config, 7, validation), dataset.rows(validation))
    network = train_network(dataset, 6, config, progress=False)
    masses = dataset.features[dataset.rows(False) & reference, 3]
    np.testing.assert_allclose(network.arrays["domain_max"][3], masses.max())  # its domain: that car's


def test_an_input_set_of_epochs_by_set_trains_its_own_epochs(small):
    _, dataset, config = small
    mixed = replace(config, epochs=2, epochs_by_set={4: 1})
    for input_set, epochs in ((4, 1), (5, 2)):
        alone = train_network(dataset, input_set, replace(config, epochs=epochs), progress=False)
        other = train_network(dataset, input_set, replace(config, epochs=3 - epochs), progress=False)
        got = train_network(dataset, input_set, mixed, progress=False)
        np.testing.assert_array_equal(got.arrays["W1"], alone.arrays["W1"])
        assert not np.array_equal(got.arrays["W1"], other.arrays["W1"])
    shipped = TrainConfig.load()
    assert shipped.epochs_for(4) == 40 and shipped.epochs_for(7) == shipped.epochs == 70
    assert TrainConfig.load(epochs=2).epochs_for(4) == 2  # --epochs overrides every set


def test_the_absolute_loss_learns_the_median_where_the_squared_loss_learns_the_mean(small):
    """Labels the inputs cannot tell apart (60 % asphalt 0.9, 40 % snow 0.35 at random on every row): the
    squared loss settles on their mean 0.68, outside both bands; the absolute loss on their median 0.9."""
    _, dataset, config = small
    labels = np.where(np.random.default_rng(1).random(dataset.mu.size) < 0.6, 0.9, 0.35)
    blind = replace(dataset, mu=labels.astype(np.float32))
    config = replace(config, epochs=10, per_axle=False, weight_runs_equally=False, kind_weights={})
    rows = dataset.features[dataset.rows(validation=False)][:2000, None, :6].repeat(4, axis=1)
    for loss, expected in (("squared", 0.68), ("absolute", 0.9)):
        trained = train_network(blind, 6, replace(config, loss=loss), progress=False)
        estimate = np.median(Network(trained.arrays)(rows))
        assert estimate == pytest.approx(expected, abs=0.04), loss


def test_the_shipped_config_trains_set_7_on_classes_with_the_absolute_loss_and_the_paper_sets_as_before():
    shipped = TrainConfig.load()
    assert (shipped.loss_for(7), shipped.target_for(7)) == ("absolute", "class")
    for input_set in (4, 5, 6):
        assert (shipped.loss_for(input_set), shipped.target_for(input_set)) == ("squared", "mu")
    overridden = TrainConfig.load(loss="squared", target="mu")  # --loss and --target override every set
    assert (overridden.loss_for(7), overridden.target_for(7)) == ("squared", "mu")


@pytest.mark.parametrize(
    ("shipped", "bad", "named"),
    [
        ('"7" = "fleet"', '"7" = "everyone"', r"\[vehicles\]"),
        ('"4" = 40', '"4" = 0', r"\[epochs_by_set\]"),
        ('[loss_by_set]\n"7" = ', '[loss_by_set]\n"7" = "cubic" #', r"\[loss_by_set\]"),
        ('[target_by_set]\n"7" = ', '[target_by_set]\n"7" = "grip" #', r"\[target_by_set\]"),
        ('loss = "squared"', 'loss = "cubic"', r"loss must be one of"),
    ],
)
def test_a_bad_config_entry_is_named(tmp_path, shipped, bad, named):
    config = tmp_path / "config.toml"
    text = CONFIG_PATH.read_text()
    assert text.count(shipped) == 1
    config.write_text(text.replace(shipped, bad))
    with pytest.raises(ValueError, match=named):
        TrainConfig.load(config)
