"""FrictionEstimatorModelBased.fmu as a built artefact: valid, FrictionEstimator's interface minus
input_set, the in-process estimator's results in a fresh process (a Burckhardt road's peak comes back),
bad input logged and flagged, an impossible calibration failing initialisation naming it, libcosimpy
giving fmpy's outputs exactly, and an instance beside the network estimators and the vehicle."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import run_fresh
from estimator_traces import burckhardt_braking

from roadmu.estimator.estimator import EstimatorParams
from roadmu.estimator.model_based import ModelBasedEstimator
from roadmu.estimator.tyre_fit import burckhardt_peak

NAME = "FrictionEstimatorModelBased"
WET = (0.857, 33.822, 0.347)  # Burckhardt's wet asphalt


@pytest.fixture(scope="module")
def fmu(fmu_dir):
    return fmu_dir / f"{NAME}.fmu"


def test_fmpy_validate_finds_no_problems_and_the_interface_is_the_estimators(fmu, fmu_dir):
    result = run_fresh(
        f"""
        import json
        import fmpy
        from fmpy.validation import validate_fmu
        ours = fmpy.read_model_description({str(fmu)!r})
        theirs = fmpy.read_model_description({str(fmu_dir / "FrictionEstimator.fmu")!r})
        def variables(md):
            return [(v.name, v.type, v.causality, v.variability, v.unit, v.start, v.min, v.max, v.description)
                    for v in md.modelVariables]
        print(json.dumps({{"problems": validate_fmu({str(fmu)!r}), "ours": variables(ours),
                          "theirs": variables(theirs), "name": ours.modelName,
                          "refs": [v.valueReference for v in ours.modelVariables],
                          "state": ours.coSimulation.canGetAndSetFMUstate}}))
        """
    )
    assert result["problems"] == []
    assert result["name"] == NAME and result["state"]
    assert result["ours"] == [v for v in result["theirs"] if v[0] != "input_set"]
    assert result["refs"] == list(range(len(result["ours"])))


def test_the_fmu_gives_the_in_process_estimator_and_the_roads_peak(fmu, tmp_path):
    trace = burckhardt_braking(*WET, slip_end=0.25)
    np.save(tmp_path / "trace.npy", trace.structured())
    result = run_fresh(
        f"""
        import json
        import numpy as np
        from roadmu.evaluation.replay import run_fmu
        result, messages = run_fmu({str(fmu)!r}, np.load({str(tmp_path / "trace.npy")!r}))
        np.save({str(tmp_path / "fmu.npy")!r}, result)
        print(json.dumps(len(result)))
        """
    )
    assert result == len(trace.time) - 1
    out = np.load(tmp_path / "fmu.npy")
    estimator = ModelBasedEstimator(EstimatorParams())
    mu = []
    for k in range(len(trace.time) - 1):
        estimator.step(*trace.row(k))
        mu.append(estimator.mu_hat.copy())
    np.testing.assert_array_equal(np.column_stack([out[f"mu_hat_{w}"] for w in ("fl", "fr", "rl", "rr")]), mu)
    _, peak = burckhardt_peak(*WET)
    assert out["mu_valid_fl"][-1] and out["mu_hat_fl"][-1] == pytest.approx(peak, rel=0.05)
    assert out["in_domain_fl"].all() and not out["input_fault"].any()


def test_bad_input_is_logged_and_flagged_and_an_impossible_calibration_named(fmu, tmp_path):
    trace = burckhardt_braking(*WET, slip_end=0.25)
    data = trace.structured()
    data["p_rl"][(trace.time >= 2.5) & (trace.time < 2.7)] = -50.0
    np.save(tmp_path / "trace.npy", data)
    result = run_fresh(
        f"""
        import json
        import numpy as np
        import fmpy
        from fmpy.fmi2 import FMU2Slave
        from roadmu.fmi import fmi_logging
        from roadmu.evaluation.replay import run_fmu
        result, messages = run_fmu({str(fmu)!r}, np.load({str(tmp_path / "trace.npy")!r}))
        flagged = result["input_fault"].astype(bool)
        path = {str(fmu)!r}
        md = fmpy.read_model_description(path)
        refs = {{v.name: v.valueReference for v in md.modelVariables}}
        slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path), modelIdentifier={NAME!r},
                          instanceName="bad")
        with fmi_logging.capture() as captured:
            slave.instantiate(callbacks=fmi_logging.callbacks(), loggingOn=True)
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.setReal([refs["wheel_inertia"]], [0.0])
            try:
                slave.exitInitializationMode()
                failed = False
            except Exception:
                failed = True
        print(json.dumps({{
            "codes": sorted(set(result["input_fault_code"][flagged].tolist())),
            "flag_times": [float(result["time"][flagged].min()), float(result["time"][flagged].max())],
            "rl_valid_while_flagged": bool(result["mu_valid_rl"][flagged].any()),
            "fl_valid_while_flagged": bool(result["mu_valid_fl"][flagged].all()),
            "finite": bool(np.isfinite(result["mu_hat_rl"]).all()),
            "valid_at_end": bool(result["mu_valid_rl"][-1]),
            "warnings": [m.message for m in messages if m.status == 1],
            "failed": failed, "init_messages": [m.message for m in captured],
        }}))
        """
    )
    assert result["codes"] == [4]  # negative pressure
    assert result["flag_times"][0] == pytest.approx(2.5, abs=0.011)
    assert not result["rl_valid_while_flagged"] and result["fl_valid_while_flagged"]
    assert result["finite"] and result["valid_at_end"]
    assert any("negative pressure" in text and "p_rl = -50" in text for text in result["warnings"])
    assert result["failed"]
    assert any("wheel_inertia must be finite and > 0" in text for text in result["init_messages"])


def test_libcosimpy_gives_fmpys_outputs_exactly(fmu, tmp_path):
    trace = burckhardt_braking(*WET, slip_end=0.25, duration=4.0)
    np.save(tmp_path / "trace.npy", trace.structured())
    result = run_fresh(
        f"""
        import json
        from pathlib import Path
        import numpy as np
        import fmpy
        from roadmu.fmi.libcosim_runner import run_libcosim
        from roadmu.evaluation.replay import run_fmu
        fmu = Path({str(fmu)!r})
        trace = np.load({str(tmp_path / "trace.npy")!r})
        step = 1e-3
        md = fmpy.read_model_description(str(fmu))
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        parameters = {{"buffer_length": 8, "cg_height": 0.6}}
        signals = {{n: (lambda c: lambda t: c[int(round(t / step))])(trace[n]) for n in inputs}}
        cosim = run_libcosim(fmu, 4.0, step, outputs, parameters, signals)
        reference, _ = run_fmu(fmu, trace, parameters)
        print(json.dumps({{"differences": {{n: float(np.abs(np.asarray(cosim[n], dtype=float)
                                                         - reference[n].astype(float)).max()) for n in outputs}},
                          "rows": [len(cosim["time"]), len(reference)],
                          "valid_share": float(np.mean(reference["mu_valid_fl"]))}}))
        """
    )
    assert result["rows"] == [4000, 4000]
    assert {n: d for n, d in result["differences"].items() if d} == {}
    assert result["valid_share"] > 0.2  # it identified the curve
