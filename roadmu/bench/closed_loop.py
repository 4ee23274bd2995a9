"""Closed co-simulation cost: the vehicle FMU plus one estimator FMU over catalogue scenarios.

Runs :class:`roadmu.cosim.CoSimulation` (the project's master, connected by name) exactly as
``roadmu simulate`` does, and reports wall seconds per simulated second; its inverse is how many
times faster than real time the co-simulation runs. The configurations (vehicle alone, vehicle plus
each FMU) are all loaded at once and take turns scenario by scenario, so that all see the same
machine load. A configuration may run in CoSimulation's Python step loop instead of its C one
(``python_loop``): the two side by side are what the C loop saves (roadmu.cosim.c_stepper).
"""

from __future__ import annotations

import time
from collections.abc import Collection, Mapping, Sequence
from contextlib import ExitStack
from pathlib import Path

from roadmu.cosim import Component, CoSimulation, c_stepper
from roadmu.scenarios import Scenario


def wall_per_simulated_second(
    vehicle_fmu: Path,
    downstream: Mapping[str, Path | None],
    scenarios: Sequence[Scenario],
    step: float = 1e-3,
    python_loop: Collection[str] = (),
) -> dict[str, float]:
    """Wall time [s] per simulated second of ``scenarios`` for each configuration (name -> the FMU
    co-simulated after the vehicle, None for the vehicle alone), interleaved scenario by scenario;
    the configurations named in ``python_loop`` step in CoSimulation's Python loop."""
    simulated = sum(scenario.duration for scenario in scenarios)
    elapsed = dict.fromkeys(downstream, 0.0)
    c_stepper.library()  # built or loaded before the clock runs
    with ExitStack() as stack:
        cosims = {}
        for name, fmu in downstream.items():
            components = [Component(Path(vehicle_fmu), name="VehicleDynamics")]
            if fmu is not None:
                components.append(Component(Path(fmu)))
            cosims[name] = stack.enter_context(
                CoSimulation(components, step=step, c_stepper=name not in python_loop)
            )
        for scenario in scenarios:
            for name, cosim in cosims.items():
                start = time.perf_counter()
                cosim.run(scenario.duration, scenario.signals, {"VehicleDynamics": scenario.parameters})
                elapsed[name] += time.perf_counter() - start
    return {name: seconds / simulated for name, seconds in elapsed.items()}
