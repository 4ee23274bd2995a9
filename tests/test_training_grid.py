"""The training grid: expansion into catalogue scenarios, split by run, bad grids."""

from __future__ import annotations

import pytest
from training_support import SMALL_GRID, write_grid

from roadmu.scenarios import scenario_names
from roadmu.training.grid import GridError, load_grid


def test_the_shipped_grid_spans_surfaces_speeds_profiles_and_the_fleets_masses():
    grid = load_grid()
    scenarios = grid.scenarios.values()
    mus = {s.parameters["mu_left"] for s in scenarios}
    assert {0.1, 0.35, 0.9} <= mus and min(mus) < 0.1 and max(mus) > 0.9 and len(mus) >= 8
    assert {s.speed_kmh for s in scenarios} >= {20.0, 120.0}
    masses = {s.parameters["vehicle_mass"] for s in scenarios}
    assert min(masses) < 1000 and max(masses) > 3000  # the fleet's 900-3500 kg
    assert {s.parameters.get("tyre_model", 0) for s in scenarios} == {0, 1, 3}  # 2 is the foreign suite's
    assert {s.kind for s in scenarios} == {"normal", "abs", "cycles", "jump", "split"}
    assert {s.parameters["abs_enabled"] for s in scenarios} == {True, False}
    assert all(s.parameters["noise_vx"] > 0 for s in scenarios)
    assert not set(grid.scenarios) & set(scenario_names())  # the paper runs stay unseen


def test_validation_runs_are_whole_runs_and_reproducible():
    grid = load_grid()
    held_out = grid.validation_names()
    assert held_out == load_grid().validation_names()
    assert 0.15 < len(held_out) / len(grid.scenarios) < 0.25
    assert held_out <= set(grid.scenarios)


def test_a_run_and_its_side_of_the_split_do_not_change_when_the_grid_grows(tmp_path):
    small = load_grid(write_grid(tmp_path))
    bigger = load_grid(
        write_grid(
            tmp_path, SMALL_GRID.replace("speed_kmh = [35, 50, 65, 80]", "speed_kmh = [35, 50, 60, 65, 80]")
        )
    )
    name = "snow_65kmh_step_hard_m1"
    assert small.scenarios[name] == bigger.scenarios[name]
    assert small.validation_names() == bigger.validation_names() & set(small.scenarios)


def test_an_empty_grid_is_a_clear_error(tmp_path):
    empty = SMALL_GRID.replace("speed_kmh = [35, 50, 65, 80]", "speed_kmh = []")
    with pytest.raises(GridError, match="empty"):
        load_grid(write_grid(tmp_path, empty))


def test_a_profile_that_never_brakes_is_a_clear_error(tmp_path):
    no_brake = SMALL_GRID.replace("level = 150.0", "level = 0.0")
    with pytest.raises(GridError, match="never brakes"):
        load_grid(write_grid(tmp_path, no_brake))


def test_broken_toml_names_the_file(tmp_path):
    with pytest.raises(GridError, match="not valid TOML"):
        load_grid(write_grid(tmp_path, SMALL_GRID + "\n[[profile]\n"))
