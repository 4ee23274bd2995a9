"""A plain ``fmpy simulate X.fmu`` (simulate_fmu without options) runs every built FMU at the
communication step its interface.toml gives (the DefaultExperiment's stepSize; fmpy would double a
step that makes more than 1000 of them) and prints no warning: an estimator warns when the step is
longer than its sample time. Each FMU runs in a fresh interpreter (Python FMUs share sys.modules).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import fmpy
import pytest

from roadmu.fmi.builders import BUILDERS
from roadmu.fmi.interface import load_interface

REPO_ROOT = Path(__file__).resolve().parents[1]


def _plain_simulate(fmu: Path) -> subprocess.CompletedProcess:
    code = textwrap.dedent(f"""
        import json, os, sys
        import fmpy
        import numpy as np
        result = fmpy.simulate_fmu({str(fmu)!r})
        steps = np.diff(result["time"])
        print(json.dumps({{"min": float(steps.min()), "max": float(steps.max()), "end": float(result["time"][-1])}}))
        sys.stdout.flush()
        os._exit(0)  # pythonfmu 0.7.0 can crash in its exit-time finaliser (roadmu.fmi.pythonfmu_exit)
    """)
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO_ROOT, timeout=300
    )


@pytest.mark.parametrize("name", BUILDERS)
def test_a_plain_simulate_steps_at_the_interfaces_step_and_warns_nothing(fmu_dir, name):
    fmu = fmu_dir / f"{name}.fmu"
    run = _plain_simulate(fmu)
    assert run.returncode == 0, run.stderr[-3000:]
    *printed, last = run.stdout.strip().splitlines()
    assert not printed and not run.stderr.strip(), (printed, run.stderr)  # no warning, no log line
    result = json.loads(last)
    md = fmpy.read_model_description(str(fmu))
    step = float(md.defaultExperiment.stepSize)
    assert result["min"] == pytest.approx(step, rel=1e-9) and result["max"] == pytest.approx(step, rel=1e-9)
    assert result["end"] == pytest.approx(float(md.defaultExperiment.stopTime))


def test_a_default_experiment_fmpy_would_coarsen_is_refused(tmp_path):
    source = (REPO_ROOT / "fmu_src" / "EmptyC" / "interface.toml").read_text()
    (tmp_path / "interface.toml").write_text(source.replace("stop_time = 1.0", "stop_time = 10.0"))
    with pytest.raises(ValueError, match=r"more than 1000 steps of step_size 0.001 s.*at most 1 s"):
        load_interface(tmp_path / "interface.toml")
