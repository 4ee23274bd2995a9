"""The training fleet (training/fleet.toml): vehicles in their ranges and physically consistent,
seeded, the paper's car kept, fleets around a given car, and each run's data-sheet calibration."""

from __future__ import annotations

import numpy as np
import pytest
from training_support import write_fleet_grid

from roadmu.estimator.inputs import WHEELS
from roadmu.scenarios.calibration import CALIBRATION_NAMES
from roadmu.scenarios.catalogue import vehicle_default
from roadmu.training.fleet import FLEET_PATH, GRAVITY, FleetError, load_fleet
from roadmu.training.grid import GridError, load_grid


@pytest.fixture(scope="module")
def fleet():
    return load_fleet()


@pytest.fixture(scope="module")
def shipped_grid():
    return load_grid()


def test_fleet_vehicles_span_the_ranges_and_their_brakes_are_consistent(fleet):
    masses = [v.parameters["vehicle_mass"] for v in fleet.members]
    assert 900 <= min(masses) < 1200 and 3000 < max(masses) <= 3500
    radii = [v.parameters["wheel_radius"] for v in fleet.members]
    assert 0.28 <= min(radii) and max(radii) <= 0.40
    for vehicle in fleet.members:
        p = vehicle.parameters
        front = p["brake_gain_front"] / (p["brake_gain_front"] + p["brake_gain_rear"])
        assert 0.55 <= front <= 0.80
        # 2 (gain_front + gain_rear) p_1g = m g R, with p_1g in 60-150 bar
        p_1g = (
            p["vehicle_mass"]
            * GRAVITY
            * p["wheel_radius"]
            / (2 * (p["brake_gain_front"] + p["brake_gain_rear"]))
        )
        assert 60 <= p_1g <= 150
        assert vehicle.deceleration_per_bar() * p_1g == pytest.approx(GRAVITY)
        assert 0 < p["cg_to_front"] < p["wheelbase"]
        assert p["tyre_model"] in (0, 1, 3)  # tyre_model 2 is the foreign suite's
    assert {v.parameters["tyre_model"] for v in fleet.members} == {0, 1, 3}


def test_the_fleet_is_seeded_and_the_paper_car_stays_the_reference(fleet):
    again = load_fleet()
    assert [v.parameters for v in again.members] == [v.parameters for v in fleet.members]
    assert dict(fleet.reference.parameters) == {}  # the VehicleDynamics defaults: the paper's car
    assert fleet.reference.calibration["wheel_radius"] == vehicle_default("wheel_radius")


def test_each_run_keeps_its_vehicles_nominal_calibration_not_the_hidden_errors(shipped_grid):
    grid = shipped_grid
    names = {v.name for v in grid.vehicles.values()}
    assert "reference_car" in names and len(names) > 30
    reference = [n for n, v in grid.vehicles.items() if v.name == "reference_car"]
    assert len(reference) == len(grid.vehicles) // 2  # 3 loads and 3 fleet cars per cell, 1 + 1 per special
    for name, scenario in list(grid.scenarios.items())[::50]:
        vehicle = grid.vehicles[name]
        for key in CALIBRATION_NAMES:
            assert vehicle.calibration[key] == float(scenario.parameters.get(key, vehicle_default(key)))
        errors = [scenario.parameters.get(f"radius_error_{w}", 0.0) for w in WHEELS]
        offset = scenario.parameters.get("pressure_offset", 0.0)
        if name in reference:  # the catalogue's car: no hidden sensor error, its load from mass_factor
            assert errors == [0.0] * 4 and offset == 0.0
            factor = scenario.parameters["vehicle_mass"] / vehicle_default("vehicle_mass")
            assert round(factor, 6) in (0.8, 1.0, 1.2) and name.endswith(f"_m{factor:g}")
        else:
            assert max(abs(e) for e in errors) <= 0.02 and len(set(errors)) == 4
            assert 0.0 < abs(offset) <= 4.0  # fleet.toml [run] pressure_offset
        assert abs(scenario.parameters["mass_error"]) <= 0.05


def test_a_fleet_around_a_given_car_varies_it_by_the_shares(shipped_grid):
    car = {
        "vehicle_mass": 1400.0,
        "wheel_radius": 0.30,
        "brake_gain_front": 15.0,
        "wheelbase": 2.6,
        "cg_to_front": 1.1,
    }
    fleet = load_fleet(around=car)
    assert dict(fleet.reference.parameters) == car
    for vehicle in fleet.members:
        p = vehicle.parameters
        assert p["vehicle_mass"] == pytest.approx(1400.0, rel=0.15)
        assert p["wheel_radius"] == pytest.approx(0.30, rel=0.04)
        assert p["brake_gain_front"] == pytest.approx(15.0, rel=0.15)
        assert p["brake_gain_rear"] == pytest.approx(vehicle_default("brake_gain_rear"), rel=0.15)
    masses = [v.parameters["vehicle_mass"] for v in fleet.members]
    assert np.ptp(masses) > 0.2 * 1400.0
    grid = load_grid(around=car)
    assert grid.source != shipped_grid.source  # a fleet around another car is another dataset
    with pytest.raises(GridError, match="no parameter 'wheel_size'"):
        load_grid(around={"wheel_size": 0.3})


def test_the_tiny_fleet_grid_drives_its_three_vehicles(tmp_path):
    grid = load_grid(write_fleet_grid(tmp_path))
    assert len(grid.scenarios) == 12  # 3 surfaces x 2 profiles x (the reference car + 1 fleet car)
    assert {v.name for v in grid.vehicles.values()} <= {
        "reference_car",
        "fleet_000",
        "fleet_001",
        "fleet_002",
    }


def test_a_malformed_fleet_range_is_named(tmp_path):
    path = write_fleet_grid(tmp_path)
    fleet_file = tmp_path / "fleet.toml"
    fleet_file.write_text(fleet_file.read_text().replace("wheel_radius = [0.28, 0.40]", "wheel_radius = 0.3"))
    with pytest.raises(GridError, match="vehicle.wheel_radius must be"):
        load_grid(path)
    with pytest.raises(FleetError, match="vehicle.wheel_radius"):
        load_fleet(fleet_file)


@pytest.mark.parametrize(
    ("shipped_entry", "bad_entry"),
    [("pressure_offset = 4.0", "pressure_offset = -4.0"), ("radius_error = 0.02", 'radius_error = "2 %"')],
)
def test_a_malformed_per_run_error_is_named(tmp_path, shipped_entry, bad_entry):
    shipped = FLEET_PATH.read_text()
    assert shipped_entry in shipped
    fleet_file = tmp_path / "fleet.toml"
    fleet_file.write_text(shipped.replace(shipped_entry, bad_entry, 1))
    key = shipped_entry.split(" = ")[0]
    with pytest.raises(FleetError, match=f"run.{key} must be a number >= 0"):
        load_fleet(fleet_file)


def test_the_dataset_keeps_each_runs_vehicle_and_calibration(tmp_path, vehicle_fmu):
    from roadmu.training.dataset import get_dataset

    path = write_fleet_grid(tmp_path)
    grid = load_grid(path)
    dataset = get_dataset(path, vehicle_fmu, jobs=1, cache_dir=tmp_path / "cache", progress=False)
    assert list(dataset.calibration_names) == list(CALIBRATION_NAMES)
    for index, name in enumerate(dataset.run_names):
        vehicle = grid.vehicles[str(name)]
        assert dataset.run_vehicles[index] == vehicle.name
        assert dataset.calibration[index].tolist() == [vehicle.calibration[c] for c in CALIBRATION_NAMES]
    cached = get_dataset(path, vehicle_fmu, jobs=1, cache_dir=tmp_path / "cache", progress=False)
    np.testing.assert_array_equal(cached.calibration, dataset.calibration)
    assert len(set(dataset.calibration[:, 0])) > 1  # the vehicles differ in wheel radius


def test_a_car_file_gives_its_parameters_and_names_what_is_wrong(tmp_path):
    from roadmu.training.fleet import read_vehicle_file

    car = tmp_path / "my_car.toml"
    car.write_text("vehicle_mass = 1350.0\nwheel_radius = 0.31\ntyre_model = 1\n")
    assert read_vehicle_file(car) == {"vehicle_mass": 1350.0, "wheel_radius": 0.31, "tyre_model": 1}
    car.write_text("vehicle_mass = 1350.0\nmu_left = 0.5\n")
    with pytest.raises(FleetError, match="mu_left is set per run"):
        read_vehicle_file(car)
    car.write_text("vehicle_mass = 'heavy'\n")
    with pytest.raises(FleetError, match="vehicle_mass must be a finite number"):
        read_vehicle_file(car)
    car.write_text("vehicle_mass = [1\n")
    with pytest.raises(FleetError, match="not valid TOML"):
        read_vehicle_file(car)


def test_a_dataset_around_a_given_car_simulates_that_car_in_every_worker(tmp_path, vehicle_fmu):
    from roadmu.training.dataset import cache_key, get_dataset

    path = write_fleet_grid(tmp_path)
    car = {"vehicle_mass": 1250.0, "wheel_radius": 0.30, "brake_gain_front": 14.0, "brake_gain_rear": 6.0}
    dataset = get_dataset(path, vehicle_fmu, jobs=2, cache_dir=tmp_path / "cache", progress=False, around=car)
    radii = dataset.calibration[:, list(CALIBRATION_NAMES).index("wheel_radius")]
    assert np.all(np.abs(radii / 0.30 - 1.0) <= 0.04)  # the car's 0.30 m, varied by the fleet's 4 %
    assert dataset.key != cache_key(load_grid(path), vehicle_fmu)  # another car, another dataset
