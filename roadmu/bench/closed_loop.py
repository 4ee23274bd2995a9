"""Closed co-simulation cost: the vehicle FMU plus one estimator FMU over catalogue scenarios.

Runs :class:`roadmu.cosim.CoSimulation` (the project's master, connected by name) exactly as
``roadmu simulate`` does, and reports wall seconds per simulated second; its inverse is how many
times faster than real time the co-simulation runs.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

from roadmu.cosim import Component, CoSimulation
from roadmu.scenarios import Scenario


def wall_per_simulated_second(
    vehicle_fmu: Path, estimator_fmu: Path | None, scenarios: Sequence[Scenario], step: float = 1e-3
) -> float:
    """Wall time [s] per simulated second of ``scenarios`` run back to back (vehicle alone if None)."""
    components: list[Component] = [Component(Path(vehicle_fmu), name="VehicleDynamics")]
    if estimator_fmu is not None:
        components.append(Component(Path(estimator_fmu)))
    simulated = sum(scenario.duration for scenario in scenarios)
    with CoSimulation(components, step=step) as cosim:
        start = time.perf_counter()
        for scenario in scenarios:
            cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
        elapsed = time.perf_counter() - start
    return elapsed / simulated
