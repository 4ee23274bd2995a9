"""The whole benchmark in one run, on one trace, and its table.

Measured, side by side:

1. per-step cost [us] of EmptyPython, FrictionEstimator, EmptyC and FrictionEstimatorNative in one
   fmpy master loop (fmu_loop.py) on the first ``steps`` samples of the catalogue trace;
2. the native estimator's bare step (bare_step.py): model_do_step from C, over the same samples, for
   the FMU's float64 build and the float32 ECU build side by side, and the network alone beside the
   scalar libm-tanh network it replaced;
3. the closed co-simulation of the vehicle alone, with EmptyC and with each estimator
   (closed_loop.py, interleaved scenario by scenario) over the catalogue: wall seconds per
   simulated second; the vehicle alone and with the native estimator also in CoSimulation's Python
   step loop beside its C one (roadmu.cosim.c_stepper);
4. the resident set growth of EmptyC and the native FMU over 1000 instantiate/free cycles and over
   1 M steps of one instance (memory.py), and the native step's stack depth and heap calls.

Absolute times on a shared machine are noisy: the ratios are what to quote.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import fmpy
import numpy as np

from roadmu.bench import bare_step, closed_loop, fmu_loop, memory, stack_usage
from roadmu.bench.trace import catalogue_trace
from roadmu.cosim.variants import default_input_set
from roadmu.estimator.network import weights_path
from roadmu.scenarios import load_catalogue

LOOP_FMUS = ("EmptyPython", "FrictionEstimator", "EmptyC", "FrictionEstimatorNative")
# The Python FMU once more at each of these input sets that is not its default and whose weights ship
# (6: the paper's best classifier; 7: ten inputs with the physics features)
PYTHON_EXTRA_SETS = (6, 7)
MEMORY_FMUS = ("EmptyC", "FrictionEstimatorNative")
# EmptyC beside the estimators: what any second FMU costs the master per step
CLOSED_LOOP_FMUS = ("EmptyC", "FrictionEstimator", "FrictionEstimatorNative")
# These closed loops once more in CoSimulation's Python step loop, beside its C one (roadmu.cosim.c_stepper)
PYTHON_LOOP_SUFFIX = ", Python loop"
PYTHON_LOOP_CONFIGURATIONS = ("vehicle alone", "FrictionEstimatorNative")
# The project's speed and memory targets
TARGET_NATIVE_OVER_EMPTY_C = 1.2
TARGET_PYTHON_OVER_EMPTY_PYTHON = 1.3
TARGET_BARE_STEP_US = 1.0
TARGET_NETWORK_US = 0.5
TARGET_REAL_TIME_FACTOR = 80.0
TARGET_CYCLES_KB = 1024
PYTHON_WEIGHTS = "resources/roadmu_estimator/weights"  # the weight files inside FrictionEstimator.fmu
_PYTHON_SET = "FrictionEstimator, input set "


@dataclass
class BenchResult:
    steps: int
    step: float  # communication step [s]
    loop_us: dict[str, float]  # per-step cost in the fmpy loop, by FMU
    bare: dict[str, bare_step.BareStep]  # by build variant: "float64" (the FMU's), "float32"
    macs: int  # multiply-accumulates of eq. 5 for the four wheels
    stack: dict[str, stack_usage.StackUse]  # worst-case stack of model_do_step, by build variant
    memory: dict[str, memory.MemoryGrowth]  # RSS growth over instances and steps: EmptyC, the native FMU
    wall_per_sim: dict[str, float] = field(default_factory=dict)  # "vehicle alone" or estimator name
    simulated: float = 0.0  # simulated seconds of the closed loops

    def ratios(self) -> dict[str, float]:
        loop = self.loop_us
        bare = self.bare["float64"]
        ratios = {
            "FrictionEstimator / EmptyPython": loop["FrictionEstimator"] / loop["EmptyPython"],
            **{
                f"{name} / EmptyPython": cost / loop["EmptyPython"]
                for name, cost in loop.items()
                if name.startswith(_PYTHON_SET)
            },
            "FrictionEstimatorNative / EmptyC": loop["FrictionEstimatorNative"] / loop["EmptyC"],
            "FrictionEstimator / FrictionEstimatorNative": loop["FrictionEstimator"]
            / loop["FrictionEstimatorNative"],
            "network: libm-tanh scalar reference / vectorised": bare.ns_per_reference_network
            / bare.ns_per_network,
            "network: float64 / float32 build": bare.ns_per_network / self.bare["float32"].ns_per_network,
            "bare step: float64 / float32 build": bare.ns_per_step / self.bare["float32"].ns_per_step,
        }
        for name, wall in self.wall_per_sim.items():
            ratios[f"real-time factor, {closed_loop_label(name)}"] = 1.0 / wall
        for name in PYTHON_LOOP_CONFIGURATIONS:
            python = self.wall_per_sim.get(name + PYTHON_LOOP_SUFFIX)
            if python is not None:
                label = f"{closed_loop_label(name)}: Python / C step loop"
                ratios[label] = python / self.wall_per_sim[name]
        return ratios


def closed_loop_label(name: str) -> str:
    """The closed loop's row label: "VehicleDynamics alone" or "VehicleDynamics + <FMU>", and how it steps."""
    if name.startswith("vehicle alone"):
        return "VehicleDynamics alone" + name.removeprefix("vehicle alone")
    return f"VehicleDynamics + {name}"


def run(
    fmu_dir: Path,
    steps: int = 100_000,
    step: float = 1e-3,
    scenarios: list[str] | None = None,
    memory_sizes: dict[str, int] | None = None,
) -> BenchResult:
    """Run every measurement; ``scenarios`` (default: the whole catalogue) for the closed loops,
    ``memory_sizes`` (``cycles``, ``steps``; default 1000 and 1 M) for the memory benchmark."""
    fmu_dir = Path(fmu_dir)
    missing = [n for n in (*LOOP_FMUS, "VehicleDynamics") if not (fmu_dir / f"{n}.fmu").exists()]
    if missing:
        raise FileNotFoundError(f"{fmu_dir} lacks {', '.join(missing)}.fmu: run python build.py first")
    vehicle = fmu_dir / "VehicleDynamics.fmu"
    trace = catalogue_trace(vehicle, step, max_steps=steps)
    loop = fmu_loop.per_step_costs(loop_fmus(fmu_dir), trace, step)
    native = fmu_dir / "FrictionEstimatorNative.fmu"
    bare = bare_step.time_bare_steps(native, trace, step)
    stack = {name: stack_usage.step_stack_use(native, flags) for name, flags in bare_step.VARIANTS.items()}
    sizes = memory_sizes or {}
    growth = {
        name: memory.memory_growth(fmu_dir / f"{name}.fmu", trace, step, **sizes) for name in MEMORY_FMUS
    }
    catalogue = load_catalogue()
    chosen = [catalogue[name] for name in (scenarios or list(catalogue))]
    configurations = {"vehicle alone": None, **{name: fmu_dir / f"{name}.fmu" for name in CLOSED_LOOP_FMUS}}
    python_loop = [name + PYTHON_LOOP_SUFFIX for name in PYTHON_LOOP_CONFIGURATIONS]
    configurations.update(
        zip(python_loop, (configurations[n] for n in PYTHON_LOOP_CONFIGURATIONS), strict=True)
    )
    walls = closed_loop.wall_per_simulated_second(vehicle, configurations, chosen, step, python_loop)
    return BenchResult(
        len(trace), step, loop, bare, network_macs(), stack, growth, walls, sum(s.duration for s in chosen)
    )


def python_set_label(input_set: int) -> str:
    return f"{_PYTHON_SET}{input_set}"


def loop_fmus(fmu_dir: Path) -> dict[str, Path | tuple[Path, dict[str, int]]]:
    """The fmpy loop's FMUs by label: LOOP_FMUS, and the Python FMU at its other shipped input sets."""
    fmus: dict[str, Path | tuple[Path, dict[str, int]]] = {n: fmu_dir / f"{n}.fmu" for n in LOOP_FMUS}
    python = fmu_dir / "FrictionEstimator.fmu"
    default = next(
        int(v.start) for v in fmpy.read_model_description(str(python)).modelVariables if v.name == "input_set"
    )
    with zipfile.ZipFile(python) as archive:
        shipped = archive.namelist()
    for input_set in PYTHON_EXTRA_SETS:
        if input_set != default and f"{PYTHON_WEIGHTS}/input_set_{input_set}.npz" in shipped:
            fmus[python_set_label(input_set)] = (python, {"input_set": input_set})
    return fmus


def network_macs(input_set: int | None = None) -> int:
    """Multiply-accumulates of one eq. 5 evaluation for the four wheels of ``input_set`` (default: the
    FMU's default input set, the network the bare-step timer times)."""
    if input_set is None:
        input_set = default_input_set()
    with np.load(weights_path(input_set)) as weights:
        per_wheel = sum(
            weights[name].shape[-1] * weights[name].shape[-2] for name in ("W1", "W2", "W3", "W4")
        )
    return 4 * per_wheel


_RATIO_WIDTH = 72  # the longest ratio label: the native closed loop's real-time factor in the Python loop


def _row(label: str, value: str) -> str:
    return f"  {label:<62}{value:>14}"


def _cost_rows(result: BenchResult) -> list[str]:
    lines = [f"{'per-step cost':<64}{'us / step':>14}"]
    for name, cost in result.loop_us.items():
        lines.append(_row(f"fmpy loop (set 10, doStep, get all): {name}", f"{cost:.2f}"))
    for variant, bare in result.bare.items():
        lines.append(
            _row(
                f"bare C step, model_do_step, {variant} (mean over the trace)",
                f"{bare.ns_per_step / 1e3:.3f}",
            )
        )
    for variant, bare in result.bare.items():
        lines.append(
            _row(f"bare C network, eq. 5 for four wheels, {variant}", f"{bare.ns_per_network / 1e3:.3f}")
        )
    reference = result.bare["float64"].ns_per_reference_network
    lines.append(
        _row("bare C network, scalar with libm tanh (the old one), float64", f"{reference / 1e3:.3f}")
    )
    ns_per_mac = result.bare["float64"].ns_per_network / result.macs
    lines.append(_row(f"  {result.macs} multiply-accumulates: ns per MAC, float64", f"{ns_per_mac:.3f}"))
    return lines


def _memory_rows(result: BenchResult) -> list[str]:
    lines = [f"{'memory of the native step':<64}{'bytes':>14}"]
    for variant, use in result.stack.items():
        lines.append(_row(f"stack, deepest path from model_do_step, {variant}", f"{use.bytes:d}"))
    for variant, bare in result.bare.items():
        lines.append(_row(f"heap calls in {bare.steps_run} bare steps, {variant}", f"{bare.heap_calls:d}"))
    lines += ["", f"{'resident set growth (fmpy host, raw FMI calls)':<64}{'kB':>14}"]
    for name, growth in result.memory.items():
        lines.append(_row(f"{name}: {growth.cycles} instantiate/free cycles", f"{growth.cycles_growth_kb:d}"))
        lines.append(_row(f"{name}: {growth.steps} steps of one instance", f"{growth.steps_growth_kb:d}"))
    return lines


def _closed_loop_rows(result: BenchResult) -> list[str]:
    lines = [
        f"{f'closed co-simulation, {result.simulated:g} s simulated, interleaved':<64}{'wall s / sim s':>14}"
    ]
    for name, wall in result.wall_per_sim.items():
        lines.append(_row(closed_loop_label(name), f"{wall:.4f}"))
    return lines


def _ratio_rows(result: BenchResult) -> list[str]:
    targets = {
        "FrictionEstimatorNative / EmptyC": f"(target <= {TARGET_NATIVE_OVER_EMPTY_C:g})",
        "real-time factor, VehicleDynamics + FrictionEstimatorNative": f"(target >= {TARGET_REAL_TIME_FACTOR:g})",
        "FrictionEstimator / EmptyPython": f"(target <= {TARGET_PYTHON_OVER_EMPTY_PYTHON:g})",
        **{
            f"{python_set_label(n)} / EmptyPython": f"(target <= {TARGET_PYTHON_OVER_EMPTY_PYTHON:g})"
            for n in PYTHON_EXTRA_SETS
        },
    }
    lines = ["ratios"]
    for name, value in result.ratios().items():
        lines.append(f"  {name:<{_RATIO_WIDTH}}{value:>8.2f}  {targets.get(name, '')}")
    bare_us = result.bare["float64"].ns_per_step / 1e3
    lines.append(f"  {'bare step [us]':<{_RATIO_WIDTH}}{bare_us:>8.3f}  (target < {TARGET_BARE_STEP_US:g})")
    network_us = result.bare["float64"].ns_per_network / 1e3
    lines.append(
        f"  {'bare network, four wheels [us]':<{_RATIO_WIDTH}}{network_us:>8.3f}  (target <= {TARGET_NETWORK_US:g})"
    )
    worst = max(growth.cycles_growth_kb for growth in result.memory.values())
    lines.append(
        f"  {'RSS growth over the instantiate/free cycles [kB]':<{_RATIO_WIDTH}}{worst:>8d}  (target <= {TARGET_CYCLES_KB})"
    )
    return lines


def table(result: BenchResult) -> str:
    """The benchmark as a plain-text table (us, bytes, wall s per simulated s, ratios with their targets)."""
    head = f"trace: {result.steps} samples of the catalogue's vehicle outputs, {result.step * 1e3:g} ms steps"
    sections = [
        [head],
        _cost_rows(result),
        _memory_rows(result),
        _closed_loop_rows(result),
        _ratio_rows(result),
    ]
    return "\n\n".join("\n".join(section) for section in sections)
