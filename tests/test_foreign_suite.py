"""The foreign-vehicle suite (training/foreign.toml): never in training, parted into dev and test,
each vehicle's demand from its own brakes, its data-sheet calibration passed to the estimator, and
scored by evaluate's code with the decel/g baseline beside it."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from conftest import run_evaluate

from roadmu.estimator.inputs import WHEELS
from roadmu.evaluation.metrics import band_limits, in_band
from roadmu.evaluation.transfer import FAMILIES, baseline_score, deceleration_over_g
from roadmu.scenarios.calibration import CALIBRATION_NAMES
from roadmu.scenarios.foreign import (
    FOREIGN_ONLY,
    FOREIGN_PATH,
    GRAVITY,
    estimator_calibration,
    foreign_mechanisms,
    foreign_suite,
)
from roadmu.training.fleet import load_fleet
from roadmu.training.grid import load_grid


def test_dev_and_test_share_no_vehicle_and_each_drives_every_family():
    suite = foreign_suite()
    dev, test = ({suite.vehicle[n] for n in suite.select(p).scenarios} for p in ("dev", "test"))
    assert dev and test and not dev & test
    for vehicle in dev | test:
        kinds = {s.kind for n, s in suite.scenarios.items() if suite.vehicle[n] == vehicle}
        assert kinds == set(FAMILIES)
    assert {"ice", "snow", "asphalt"} <= {s.road.split(",")[0] for s in suite.scenarios.values()}
    assert "dev" in FOREIGN_PATH.read_text() and "test" in FOREIGN_PATH.read_text()


def test_every_vehicle_brakes_with_abs_on_ice_and_wet_and_normally_on_wet_and_across_a_damp_snow_jump():
    suite = foreign_suite()
    for vehicle in set(suite.vehicle.values()):
        runs = {
            n.removeprefix(f"{vehicle}_"): s
            for n, s in suite.scenarios.items()
            if suite.vehicle[n] == vehicle
        }
        p = runs["abs_ice_30"].parameters
        assert runs["abs_ice_30"].kind == "abs" and p["mu_left"] == p["mu_right"] == 0.1
        assert runs["abs_wet_70"].kind == "abs" and runs["abs_wet_70"].parameters["mu_left"] == 0.6
        assert runs["wet_60"].kind == "normal" and runs["wet_60"].parameters["mu_right"] == 0.6
        jump = runs["jump_damp_snow_70"].parameters
        assert runs["jump_damp_snow_70"].kind == "jump"
        assert (jump["mu_left"], jump["mu_left_after"]) == (0.75, 0.35)


def test_the_wet_and_damp_roads_are_scored_in_bands_about_their_own_mu():
    surfaces = {s.parameters["mu_left"] for s in foreign_suite().scenarios.values()}
    assert {0.6, 0.75} <= surfaces  # wet and damp, between the paper's snow and asphalt classes
    lower, upper = band_limits(np.array([0.6, 0.75]))
    np.testing.assert_allclose(lower, [0.5, 0.65])
    np.testing.assert_allclose(upper, [0.7, 0.85])
    # a wet road read as asphalt (0.9, set 7's class value) is an outlier, read as itself it is not
    assert not in_band(np.array([0.9, 0.9]), np.array([0.6, 0.75])).any()
    assert in_band(np.array([0.6, 0.75]), np.array([0.6, 0.75])).all()


@pytest.fixture(scope="module")
def fleet():
    return load_fleet()


@pytest.fixture(scope="module")
def grid():
    return load_grid()


def test_its_tyre_laws_and_vehicles_never_appear_in_training(fleet, grid):
    suite = foreign_suite()
    assert {2, 4} <= set(suite.tyre_model.values())
    assert not {2, 4} & {v.parameters["tyre_model"] for v in fleet.members}
    assert all(s.parameters.get("tyre_model", 0) not in (2, 4) for s in grid.scenarios.values())
    assert not set(suite.vehicle.values()) & {v.name for v in grid.vehicles.values()}
    masses = [s.parameters["vehicle_mass"] for s in suite.scenarios.values()]
    assert min(masses) < 900  # below the fleet's range
    errors = [abs(s.parameters[f"radius_error_{w}"]) for s in suite.scenarios.values() for w in WHEELS]
    assert 0.007 < min(errors) and max(errors) < 0.013  # about 1 % per wheel


def test_no_foreign_only_mechanism_reaches_the_training_and_both_parts_hold_them_all(fleet, grid):
    every = {f"{name} {value}" for name, values in FOREIGN_ONLY.items() for value in values or ()}
    every |= {name for name, values in FOREIGN_ONLY.items() if values is None}
    assert every == {
        "tyre_model 2",
        "tyre_model 4",
        "abs_logic 1",
        "abs_logic 2",
        "omega_resolution",
        "sensor_period",
    }
    # the training: every fleet vehicle and every grid run (which sets per-run parameters on top)
    for vehicle in fleet.members:
        assert foreign_mechanisms(vehicle.parameters) == [], vehicle.name
    for name, scenario in grid.scenarios.items():
        assert foreign_mechanisms(scenario.parameters) == [], name
    # the suite: each part has every mechanism, on vehicles of its own
    suite = foreign_suite()
    for part in ("dev", "test"):
        used = {m for s in suite.select(part).scenarios.values() for m in foreign_mechanisms(s.parameters)}
        assert used == every, part
    # ... and the check sees a mechanism wherever it is set
    assert foreign_mechanisms({"abs_logic": 1, "sensor_period": 0.01}) == ["abs_logic 1", "sensor_period"]
    assert foreign_mechanisms({"tyre_model": 3, "abs_logic": 0, "omega_resolution": 0.0}) == []


def test_the_demand_is_each_vehicles_pressure_for_the_runs_deceleration():
    scenario = foreign_suite().scenarios["saloon_1100_asphalt_50"]
    p = scenario.parameters
    level = scenario.signals["p_demand"].values[-1]
    torque = 2 * (p["brake_gain_front"] + p["brake_gain_rear"]) * level  # N.m at all wheels
    assert torque / (p["wheel_radius"] * p["vehicle_mass"]) == pytest.approx(0.5 * GRAVITY, rel=1e-3)


def test_the_estimator_is_told_the_nominal_calibration_where_it_has_the_parameter():
    scenario = foreign_suite().scenarios["van_1500_snow_50"]
    assert estimator_calibration(scenario, {"wheel_radius", "input_set"}) == {"wheel_radius": 0.33}
    full = estimator_calibration(scenario, set(CALIBRATION_NAMES))
    assert full == {name: float(scenario.parameters[name]) for name in CALIBRATION_NAMES}
    assert scenario.parameters["radius_error_fl"] != 0.0  # ... and never the hidden radius error


def test_the_decel_baseline_reads_a_constant_deceleration_over_g():
    time = np.arange(0.0, 6.0, 1e-3)
    vx = np.clip(20.0 - 3.0 * np.clip(time - 1.0, 0.0, None), 0.0, None)
    estimate = deceleration_over_g(time, vx)
    steady = time > 3.0  # window (0.3 s) and low-pass (0.1 s) settled
    assert estimate[steady] == pytest.approx(3.0 / GRAVITY, rel=1e-6)
    assert estimate[time < 1.0].max() == 0.0
    record = np.zeros(
        time.size,
        dtype=[(n, float) for n in ["time", "vx", *(f"{k}_{w}" for k in ("p", "mu") for w in WHEELS)]],
    )
    record["time"], record["vx"] = time, vx
    for w in WHEELS:
        record[f"p_{w}"] = np.where(time >= 1.0, 30.0, 0.0)
        record[f"mu_{w}"] = 3.0 / GRAVITY  # a road the baseline reads exactly once braking settles
    score = baseline_score(record)
    assert score.overall.samples > 0 and score.overall.outlier_share < 0.1


def test_evaluate_scores_foreign_runs_with_evaluates_code(fmu_dir, tmp_path):
    out = tmp_path / "foreign"
    runs = "saloon_1100_split_asphalt_ice_50,compact_1250_abs_wet_70"
    result = run_evaluate(
        fmu_dir, out, "--suite", "foreign", "--part", "dev", "--input-set", "6", "--scenarios", runs
    )
    assert result.returncode == 0, result.stderr
    assert "vehicles not seen in training (dev)" in result.stdout
    report = (out / "foreign.md").read_text()
    assert "vehicles not seen in training" in report and "saloon_1100" in report and "Burckhardt" in report
    assert "compact_1250" in report and "slip-target ABS" in report
    assert "### Targets" in report and "| 6-input | abs, jump, split: every run <= 10 % |" in report
    assert "targets met, 6-input:" in result.stdout
    assert "![outliers per run](figures/foreign_outliers.png)" in report
    assert (out / "figures" / "foreign_outliers.png").read_bytes()[:4] == b"\x89PNG"
    with (out / "foreign_runs.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert [row["run"] for row in rows] == runs.split(",")
    assert [row["tyre"] for row in rows] == ["Burckhardt", "TMsimple"]
    assert {"6-input: outliers % (MAE)", "model-based: outliers % (MAE)", "decel/g: outliers % (MAE)"} <= set(
        rows[0]
    )
    with (out / "foreign_families.csv").open() as stream:
        families = list(csv.DictReader(stream))
    assert {(row["family"], row["estimator"]) for row in families} == {
        (family, estimator)
        for family in ("abs", "split")
        for estimator in ("6-input", "model-based", "decel/g")  # the reference estimator and the baseline
    }


def test_an_unknown_foreign_run_is_a_usage_error(fmu_dir, tmp_path):
    result = run_evaluate(fmu_dir, tmp_path, "--suite", "foreign", "--scenarios", "no_such_run", timeout=120)
    assert result.returncode == 2 and "unknown foreign run(s) no_such_run" in result.stderr
    assert "Traceback" not in result.stderr
