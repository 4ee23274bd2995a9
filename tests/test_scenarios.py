"""The scenario catalogue: the paper's runs are all there, as the paper describes them, and bad data is refused."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from roadmu.fmi.interface import load_interface
from roadmu.scenarios import (
    KINDS,
    CatalogueError,
    UnknownScenarioError,
    get_scenario,
    load_catalogue,
    parse_catalogue,
)
from roadmu.scenarios.catalogue import VEHICLE_INTERFACE_PATH

ASPHALT, SNOW, ICE = 0.9, 0.35, 0.1
# name -> (kind, initial speed km/h, mu left/right before x_jump, mu left/right after)
PAPER_RUNS = {
    "asphalt_50": ("normal", 50, (ASPHALT, ASPHALT), (ASPHALT, ASPHALT)),
    "asphalt_80": ("normal", 80, (ASPHALT, ASPHALT), (ASPHALT, ASPHALT)),
    "snow_45": ("normal", 45, (SNOW, SNOW), (SNOW, SNOW)),
    "snow_80": ("normal", 80, (SNOW, SNOW), (SNOW, SNOW)),
    "ice_30": ("normal", 30, (ICE, ICE), (ICE, ICE)),
    "cycles_asphalt": ("cycles", None, (ASPHALT, ASPHALT), (ASPHALT, ASPHALT)),
    "cycles_snow": ("cycles", None, (SNOW, SNOW), (SNOW, SNOW)),
    "cycles_ice": ("cycles", None, (ICE, ICE), (ICE, ICE)),
    "abs_ice_50": ("abs", 50, (ICE, ICE), (ICE, ICE)),
    "abs_snow_80": ("abs", 80, (SNOW, SNOW), (SNOW, SNOW)),
    "jump_60": ("jump", 60, (ASPHALT, ASPHALT), (ICE, ICE)),
    "split_25": ("split", 25, (ASPHALT, ICE), (ASPHALT, ICE)),
}


@pytest.fixture(scope="module")
def catalogue():
    return load_catalogue()


@pytest.fixture(scope="module")
def interface():
    return load_interface(VEHICLE_INTERFACE_PATH)


def minimal(**scenario) -> dict:
    entry = {
        "name": "probe",
        "description": "d",
        "paper": "Fig. 0",
        "kind": "normal",
        "duration": 5.0,
        "speed_kmh": 36.0,
        "road": {"surface": "asphalt"},
        "signals": {"p_demand": [[0.0, 0.0], [1.0, 0.0], [2.0, 50.0]]},
    }
    entry.update(scenario)
    return {"surfaces": {"asphalt": 0.9, "ice": 0.1}, "scenario": [entry]}


def test_every_paper_run_is_there_with_the_papers_road_and_speed(catalogue):
    for name, (kind, speed_kmh, before, after) in PAPER_RUNS.items():
        scenario = catalogue[name]
        p = scenario.parameters
        assert scenario.kind == kind, name
        assert (p["mu_left"], p["mu_right"]) == before, name
        assert (p["mu_left_after"], p["mu_right_after"]) == after, name
        if speed_kmh is not None:
            assert scenario.speed_kmh == speed_kmh
        assert p["v0"] == pytest.approx(scenario.speed_kmh / 3.6)
        assert scenario.paper.startswith("Fig."), name
        assert p["abs_enabled"] is True, f"{name}: the test car has ABS at four wheels"


def test_every_scenario_is_well_formed(catalogue):
    seeds = set()
    for scenario in catalogue.values():
        assert scenario.kind in KINDS
        assert set(scenario.signals) == {"p_demand", "throttle", "steer"}
        assert scenario.brake_start is not None and 0.5 <= scenario.brake_start <= 1.5, (
            f"{scenario.name}: cruise briefly before braking"
        )
        assert scenario.parameters["noise_vx"] > 0 and scenario.parameters["noise_omega"] > 0
        seeds.add(scenario.parameters["noise_seed"])
    assert len(seeds) == len(catalogue), "each scenario has its own fixed noise seed"


def test_normal_braking_ramps_slowly_and_abs_runs_step_hard(catalogue):
    for scenario in catalogue.values():
        p = scenario.signals["p_demand"]
        rates = np.diff(p.values) / np.diff(p.times)
        if scenario.kind in ("normal", "cycles"):
            assert rates.max() <= 100.0, f"{scenario.name}: normal braking rises slowly"
        else:
            start = scenario.brake_start
            assert p(start + 0.2) >= 140.0, f"{scenario.name}: ABS runs step the pedal within 0.2 s"


def test_jump_and_split_roads_match_the_paper(catalogue):
    jump = catalogue["jump_60"]
    x_jump = jump.parameters["x_jump"]
    # The front axle (1.38 m ahead of the CG) must meet the jump after ~1-2 s of braking on asphalt.
    cruise = jump.brake_start * jump.v0
    assert cruise + 1.38 < x_jump < cruise + 1.38 + 2.0 * jump.v0
    assert catalogue["split_25"].speed_kmh == 25


def test_signals_sample_into_an_fmpy_input_array(catalogue):
    scenario = catalogue["asphalt_50"]
    array = scenario.input_array(step=0.01)
    assert array.dtype.names == ("time", "p_demand", "throttle", "steer")
    assert array["time"][0] == 0.0 and array["time"][-1] == pytest.approx(scenario.duration)
    assert len(array) == round(scenario.duration / 0.01) + 1
    assert array["p_demand"][array["time"] < 1.0].max() == 0.0
    at = scenario.inputs_at(2.0)
    assert at == {"p_demand": pytest.approx(30.0), "throttle": 0.0, "steer": 0.0}
    assert scenario.signals["p_demand"](100.0) == 60.0, "the last value holds"


def test_unknown_scenario_names_the_known_ones():
    with pytest.raises(UnknownScenarioError) as error:
        get_scenario("asphalt_51")
    for name in PAPER_RUNS:
        assert name in str(error.value)


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"parameters": {"no_such_parameter": 1.0}}, "parameters.no_such_parameter"),
        ({"parameters": {"v0": 10.0}}, "speed_kmh"),
        ({"parameters": {"mu_left": 0.5}}, "road table"),
        ({"parameters": {"abs_enabled": 1}}, "Boolean"),
        ({"parameters": {"noise_vx": -0.1}}, "minimum"),
        ({"signals": {"p_demand": [[0.0, 0.0], [2.0, 10.0], [1.0, 20.0]]}}, "strictly increase"),
        ({"signals": {"p_demand": [[0.0, 0.0], [1.0, 300.0]]}}, "outside"),
        ({"signals": {"p_demand": [[0.0, 0.0], [9.0, 10.0]]}}, "outside the run"),
        ({"signals": {"brake": [[0.0, 0.0]]}}, "signals.brake"),
        ({"signals": {"throttle": [[0.0]]}}, "[time, value]"),
        ({"road": {"surface": "gravel"}}, "unknown surface"),
        ({"road": {"surface": "asphalt", "after": "ice"}}, "x_jump"),
        ({"road": {"surface": -0.2}}, "negative"),
        ({"kind": "sprint"}, "kind"),
        ({"duration": 0.0}, "duration"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_bad_data_is_refused_naming_scenario_and_field(interface, change, expected):
    with pytest.raises(CatalogueError) as error:
        parse_catalogue(minimal(**change), interface)
    assert "probe" in str(error.value)
    assert expected in str(error.value)


def test_duplicate_names_are_refused(interface):
    data = minimal()
    data["scenario"].append(copy.deepcopy(data["scenario"][0]))
    with pytest.raises(CatalogueError, match="defined twice"):
        parse_catalogue(data, interface)


def test_road_forms(interface):
    split_jump = minimal(
        road={"left": "asphalt", "right": 0.5, "left_after": "ice", "right_after": "ice", "x_jump": 12.0}
    )
    p = parse_catalogue(split_jump, interface)["probe"].parameters
    assert (p["mu_left"], p["mu_right"], p["mu_left_after"], p["mu_right_after"], p["x_jump"]) == (
        0.9,
        0.5,
        0.1,
        0.1,
        12.0,
    )
