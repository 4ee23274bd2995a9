"""Braking scenarios of the paper's field runs, defined as data (catalogue.toml)."""

from roadmu.scenarios.catalogue import (
    CATALOGUE_PATH,
    KINDS,
    CatalogueError,
    Scenario,
    UnknownScenarioError,
    get_scenario,
    load_catalogue,
    parse_catalogue,
    scenario_names,
)
from roadmu.scenarios.signals import PiecewiseLinear, sample_signals, time_grid

__all__ = [
    "CATALOGUE_PATH",
    "KINDS",
    "CatalogueError",
    "PiecewiseLinear",
    "Scenario",
    "UnknownScenarioError",
    "get_scenario",
    "load_catalogue",
    "parse_catalogue",
    "sample_signals",
    "scenario_names",
    "time_grid",
]
