"""The dataset: rows from the estimator's own feature code, the cache and its integrity checks."""

from __future__ import annotations

import logging
import zipfile

import numpy as np
import pytest
from training_support import SMALL_GRID, write_grid

from roadmu.cosim import Component, CoSimulation
from roadmu.estimator import features as feature_code
from roadmu.estimator.features import compute_features
from roadmu.estimator.inputs import WHEELS
from roadmu.training import dataset as datasets
from roadmu.training.grid import load_grid


@pytest.fixture(scope="module")
def small(tmp_path_factory, vehicle_fmu):
    directory = tmp_path_factory.mktemp("small_grid")
    grid_path = write_grid(directory)
    cache = directory / "cache"
    dataset = datasets.get_dataset(grid_path, vehicle_fmu, jobs=2, cache_dir=cache, progress=False)
    return grid_path, cache, dataset


def test_rows_are_exactly_what_the_estimators_feature_code_computes(small, vehicle_fmu):
    grid_path, _, dataset = small
    grid = load_grid(grid_path)
    name = "asphalt_50kmh_ramp_medium_m1"
    scenario = grid.scenarios[name]
    with CoSimulation([Component(vehicle_fmu, name="VehicleDynamics")], step=grid.step) as cosim:
        result = cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
    trace = compute_features(
        result["time"],
        result["vx"],
        np.column_stack([result[f"omega_{w}"] for w in WHEELS]),
        np.column_stack([result[f"p_{w}"] for w in WHEELS]),
        result["mass"],
    )
    expected = trace.features[trace.updated]
    rows = dataset.run == list(dataset.run_names).index(name)
    order = np.lexsort((dataset.wheel[rows], dataset.time_since_onset[rows]))
    np.testing.assert_allclose(dataset.features[rows][order], expected.astype(np.float32), rtol=1e-6)
    assert np.all(dataset.mu[rows] == np.float32(0.9))


def test_every_run_and_surface_contributes_rows(small):
    _, _, dataset = small
    assert dataset.run_names.size == 24
    assert set(np.unique(dataset.run)) == set(range(24))
    assert {round(float(mu), 2) for mu in np.unique(dataset.mu)} == {0.1, 0.35, 0.9}
    assert 0 < dataset.validation.sum() < 24
    assert dataset.features.shape[1] == 10  # the paper's six plus set 7's four


def test_the_cache_is_used_and_keyed_by_grid_fmu_and_feature_code(small, vehicle_fmu, tmp_path, monkeypatch):
    grid_path, cache, dataset = small
    again = datasets.get_dataset(grid_path, vehicle_fmu, jobs=1, cache_dir=cache, progress=False)
    assert again.key == dataset.key
    np.testing.assert_array_equal(again.features, dataset.features)
    grid = load_grid(grid_path)
    other_grid = load_grid(write_grid(tmp_path, SMALL_GRID.replace("seed = 18", "seed = 19")))
    assert datasets.cache_key(other_grid, vehicle_fmu) != dataset.key
    changed = tmp_path / "features.py"
    changed.write_text(open(feature_code.__file__).read() + "\n# changed\n")
    for name in datasets.FEATURE_MODULES[1:]:
        (tmp_path / name).write_bytes((datasets.ESTIMATOR_SOURCE_DIR / name).read_bytes())
    monkeypatch.setattr(datasets, "ESTIMATOR_SOURCE_DIR", tmp_path)
    assert datasets.cache_key(grid, vehicle_fmu) != dataset.key


def _rewritten(fmu, dest, change):
    """A copy of the FMU ``fmu`` at ``dest`` with its entries passed through ``change`` (name -> bytes)."""
    with zipfile.ZipFile(fmu) as archive:
        files = change({info.filename: archive.read(info) for info in archive.infolist()})
    with zipfile.ZipFile(dest, "w") as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    return dest


def test_the_key_hashes_the_vehicles_sources_not_its_binaries(vehicle_fmu, tmp_path):
    grid = load_grid(write_grid(tmp_path))
    key = datasets.cache_key(grid, vehicle_fmu)

    def other_binaries(files):  # another compiler's linux library, no foreign platforms
        kept = {n: d for n, d in files.items() if not n.startswith("binaries/") or "linux64" in n}
        return {n: d + b"\0" if n.startswith("binaries/") else d for n, d in kept.items()}

    def other_source(files):
        return {**files, "sources/tyre.c": files["sources/tyre.c"] + b"\n/* changed */\n"}

    assert datasets.cache_key(grid, _rewritten(vehicle_fmu, tmp_path / "a.fmu", other_binaries)) == key
    assert datasets.cache_key(grid, _rewritten(vehicle_fmu, tmp_path / "b.fmu", other_source)) != key


def test_a_vehicle_fmu_without_sources_is_keyed_by_its_linux_binary(vehicle_fmu, tmp_path):
    grid = load_grid(write_grid(tmp_path))

    def binary_only(files, extra=b""):
        kept = {n: d for n, d in files.items() if not n.startswith("sources/")}
        return {n: d + extra if n.startswith("binaries/linux64/") else d for n, d in kept.items()}

    plain = datasets.cache_key(grid, _rewritten(vehicle_fmu, tmp_path / "a.fmu", binary_only))
    changed = datasets.cache_key(
        grid, _rewritten(vehicle_fmu, tmp_path / "b.fmu", lambda f: binary_only(f, b"\0"))
    )
    assert plain != changed


def test_the_key_covers_every_module_the_feature_code_imports():
    import ast

    covered = set(datasets.FEATURE_MODULES)
    for name in datasets.FEATURE_MODULES:
        tree = ast.parse((datasets.ESTIMATOR_SOURCE_DIR / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                # `from .x import y` names module x; `from . import x` names the modules in names
                modules = [node.module] if node.module else [alias.name for alias in node.names]
                for module in modules:
                    assert f"{module}.py" in covered, (
                        f"{name} imports .{module}, missing from FEATURE_MODULES"
                    )


def test_a_corrupted_cache_file_is_detected_and_rebuilt(small, vehicle_fmu, tmp_path, caplog):
    grid_path, cache, dataset = small
    broken = tmp_path / "cache"
    broken.mkdir()
    datasets.store(dataset, broken)
    data_path = broken / f"dataset-{dataset.key}.npz"
    data_path.write_bytes(data_path.read_bytes()[: data_path.stat().st_size // 2])  # a partial write
    with caplog.at_level(logging.WARNING):
        assert datasets.load_cached(dataset.key, broken) is None
    assert "unusable" in caplog.text and "SHA-256" in caplog.text
    assert not data_path.exists()
    rebuilt = datasets.get_dataset(grid_path, vehicle_fmu, jobs=1, cache_dir=broken, progress=False)
    np.testing.assert_array_equal(rebuilt.features, dataset.features)


def test_a_missing_vehicle_fmu_is_a_clear_error(tmp_path):
    with pytest.raises(datasets.DatasetError, match="build.py"):
        datasets.get_dataset(write_grid(tmp_path), tmp_path / "missing.fmu", jobs=1, cache_dir=tmp_path)


def test_a_cached_dataset_takes_its_split_from_the_grid(small, vehicle_fmu, monkeypatch):
    grid_path, cache, dataset = small
    from roadmu.training import grid as grids

    monkeypatch.setattr(grids.Grid, "validation_names", lambda self: {str(dataset.run_names[0])})
    again = datasets.get_dataset(grid_path, vehicle_fmu, jobs=1, cache_dir=cache, progress=False)
    assert again.key == dataset.key
    assert again.validation.tolist() == [True] + [False] * (dataset.run_names.size - 1)


def test_a_fleet_runs_features_use_that_cars_data_sheet_calibration(tmp_path, vehicle_fmu):
    from training_support import write_fleet_grid

    from roadmu.training.fleet import REFERENCE_NAME

    grid_path = write_fleet_grid(tmp_path)
    grid = load_grid(grid_path)
    name = next(n for n in sorted(grid.scenarios) if grid.vehicles[n].name != REFERENCE_NAME)
    scenario, calibration = grid.scenarios[name], grid.vehicles[name].calibration
    with CoSimulation([Component(vehicle_fmu, name="VehicleDynamics")], step=grid.step) as cosim:
        result = cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
    own = datasets.run_rows(result, datasets.run_feature_params(scenario.parameters))
    paper = datasets.run_rows(result)
    dataset = datasets.build_dataset(grid_path, vehicle_fmu, jobs=1, progress=False)
    rows = dataset.run == list(dataset.run_names).index(name)
    assert datasets.run_feature_params(scenario.parameters).wheel_radius == calibration["wheel_radius"]
    np.testing.assert_array_equal(np.sort(dataset.features[rows], axis=0), np.sort(own["features"], axis=0))
    # The paper car's radius and brake gains give other slips and brake forces: the bug this guards.
    assert not np.allclose(own["features"], paper["features"])
