"""A small training grid for the training tests (the real one takes minutes)."""

from __future__ import annotations

from pathlib import Path

SMALL_GRID = """
seed = 18  # its held-out runs: two per surface (a test checks the coverage)
step = 0.01
max_duration = 9.0
brake_start = 0.5
validation_share = 0.25
noise = { vx = 0.05, omega = 0.1, p = 0.3, factor_range = [0.8, 1.2] }
mass_error = 0.02

[surfaces]
ice = 0.1
snow = 0.35
asphalt = 0.9

[axes]
speed_kmh = [35, 50, 65, 80]
mass_factor = [1.0]

[[profile]]
name = "ramp_medium"
kind = "normal"
shape = "ramp"
rate = 25.0
level = 80.0

[[profile]]
name = "step_hard"
kind = "abs"
shape = "step"
level = 150.0
"""


def write_grid(directory: Path, text: str = SMALL_GRID) -> Path:
    path = directory / "grid.toml"
    path.write_text(text)
    return path


# A tiny fleet (three sampled vehicles) and a grid that drives it: 6 runs, for fleet tests.
TINY_FLEET = (
    (Path(__file__).resolve().parents[1] / "training" / "fleet.toml")
    .read_text()
    .replace("size = 48 ", "size = 3 ")
)
TINY_FLEET_GRID = (
    SMALL_GRID.replace("seed = 18 ", 'fleet = "fleet.toml"\nseed = 18 ')
    .replace("mass_factor = [1.0]", "mass_factor = [1.0]\nvehicles = 1")
    .replace("speed_kmh = [35, 50, 65, 80]", "speed_kmh = [50]")
)


def write_fleet_grid(directory: Path) -> Path:
    """The tiny fleet grid and its fleet file in ``directory``; returns the grid's path."""
    (directory / "fleet.toml").write_text(TINY_FLEET)
    return write_grid(directory, TINY_FLEET_GRID)
