"""FrictionEstimatorNative.fmu in a small C host compiled here with gcc (dlopen, fmi2Instantiate with a
logger, step through a trace): no Python in that process, and the Python FMU's results to 1e-6."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import fmpy
import numpy as np
from conftest import REPO_ROOT, run_fresh
from native_helpers import INPUT_NAMES, TOLERANCE, vehicle_trace, write_trace_csv

from roadmu.fmi.c_fmu import FMI2_HEADERS

HOST_SOURCE = REPO_ROOT / "tests" / "native_c_host.c"


def _layout_header(md: fmpy.model_description.ModelDescription) -> str:
    refs = {v.name: v.valueReference for v in md.modelVariables}
    outputs = {
        kind: [v for v in md.modelVariables if v.causality == "output" and v.type == kind]
        for kind in ("Real", "Boolean", "Integer")
    }

    def array(name: str, values: list[int]) -> str:
        return f"static const fmi2ValueReference {name}[{len(values)}] = {{{', '.join(map(str, values))}}};"

    header = ",".join(v.name for kind in ("Real", "Boolean", "Integer") for v in outputs[kind])
    return "\n".join(
        [
            f"#define N_INPUTS {len(INPUT_NAMES)}",
            array("INPUT_VRS", [refs[n] for n in INPUT_NAMES]),
            f"#define N_REALS {len(outputs['Real'])}",
            array("REAL_VRS", [v.valueReference for v in outputs["Real"]]),
            f"#define N_BOOLS {len(outputs['Boolean'])}",
            array("BOOL_VRS", [v.valueReference for v in outputs["Boolean"]]),
            f"#define N_INTS {len(outputs['Integer'])}",
            array("INT_VRS", [v.valueReference for v in outputs["Integer"]]),
            f'#define OUTPUT_HEADER "{header}"',
            "",
        ]
    )


def _build_host(md: fmpy.model_description.ModelDescription, folder: Path) -> Path:
    """native_c_host.c compiled with gcc against ``md``'s value references (host_layout.h)."""
    (folder / "host_layout.h").write_text(_layout_header(md))
    host = folder / "host"
    compiled = subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            f"-I{FMI2_HEADERS}",
            f"-I{folder}",
            str(HOST_SOURCE),
            "-o",
            str(host),
            "-ldl",
        ],
        capture_output=True,
        text=True,
    )
    assert compiled.returncode == 0, compiled.stderr
    return host


def _python_fmu_result(fmu: Path, trace: np.ndarray, folder: Path) -> np.ndarray:
    """The Python FrictionEstimator FMU replayed over ``trace``, in a fresh process."""
    np.save(folder / "trace.npy", trace)
    rows = run_fresh(
        f"""
        import json
        import numpy as np
        from roadmu.evaluation.replay import run_fmu
        trace = np.load({str(folder / "trace.npy")!r})
        result, _ = run_fmu({str(fmu)!r}, trace)
        np.save({str(folder / "python.npy")!r}, result)
        print(json.dumps(len(result)))
        """
    )
    reference = np.load(folder / "python.npy")
    assert rows == len(reference)
    return reference


def test_c_host_runs_the_native_fmu_like_the_python_fmu(fmu_dir, vehicle_fmu, tmp_path):
    native = fmu_dir / "FrictionEstimatorNative.fmu"
    md = fmpy.read_model_description(str(native))
    unzipped = Path(fmpy.extract(str(native), str(tmp_path / "fmu")))
    host = _build_host(md, tmp_path)

    trace = vehicle_trace(vehicle_fmu, "abs_snow_80")
    fault = (trace["time"] >= 3.0) & (trace["time"] < 3.2)
    trace["p_rl"][fault] = -50.0  # a bad input: warning, flagged wheel, recovery
    csv = write_trace_csv(trace, tmp_path / "trace.csv")
    out = tmp_path / "native.csv"
    binary = unzipped / "binaries" / "linux64" / "FrictionEstimatorNative.so"
    run = subprocess.run(
        [str(host), str(binary), md.guid, (unzipped / "resources").as_uri(), str(csv), str(out)],
        capture_output=True,
        text=True,
        timeout=60,
        env={"PATH": "/usr/bin:/bin"},
    )
    assert run.returncode == 0, run.stderr[-2000:]
    report = json.loads(run.stdout.strip().splitlines()[-1])
    assert report["python_mapped"] == 0  # no libpython in the host process
    assert report["steps"] == len(trace) - 1
    assert report["warning_steps"] == 1 and report["logged_warnings"] == 1
    assert "negative pressure" in run.stderr and "p_rl = -50 bar" in run.stderr

    reference = _python_fmu_result(fmu_dir / "FrictionEstimator.fmu", trace, tmp_path)
    native_result = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert len(reference) == len(native_result)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    for name in ["time", *outputs]:
        difference = np.abs(native_result[name] - reference[name].astype(float)).max()
        assert difference <= TOLERANCE, f"{name}: {difference}"
    assert reference["input_fault"].any() and reference["mu_valid_rl"].any()
