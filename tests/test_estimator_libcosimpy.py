"""FrictionEstimator.fmu in a second importer: libcosim (libcosimpy) gives fmpy's outputs exactly."""

from __future__ import annotations

import numpy as np
from conftest import run_fresh
from estimator_traces import braking, in_process_estimates


def test_libcosimpy_and_fmpy_give_identical_outputs(fmu_dir, tmp_path):
    trace = braking(decel=7.0, slip=0.06, pressure_rate=500.0, pressure_max=90.0, duration=4.0)
    np.save(tmp_path / "trace.npy", trace.structured())
    result = run_fresh(
        f"""
        import json
        from pathlib import Path
        import numpy as np
        import fmpy
        from roadmu.fmi.libcosim_runner import run_libcosim
        from roadmu.evaluation.replay import run_fmu

        fmu = Path({str(fmu_dir / "FrictionEstimator.fmu")!r})
        trace = np.load({str(tmp_path / "trace.npy")!r})
        step = 1e-3
        md = fmpy.read_model_description(str(fmu))
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        parameters = {{"input_set": 5, "buffer_length": 8}}
        signals = {{name: (lambda column: lambda t: column[int(round(t / step))])(trace[name]) for name in inputs}}
        cosim = run_libcosim(fmu, 4.0, step, outputs, parameters, signals)
        reference, _ = run_fmu(fmu, trace, parameters)
        differences = {{name: float(np.abs(np.asarray(cosim[name], dtype=float)
                                          - np.asarray(reference[name], dtype=float)).max())
                       for name in outputs}}
        print(json.dumps({{"differences": differences, "rows": [len(cosim["time"]), len(reference)],
                          "valid_share": float(np.mean(cosim["mu_valid_fl"])),
                          "final_mu": float(cosim["mu_hat_fl"][-1])}}))
        """
    )
    assert result["rows"] == [4000, 4000]
    assert all(d == 0.0 for d in result["differences"].values()), result["differences"]
    assert result["valid_share"] > 0.5  # the run did estimate
    mu, _ = in_process_estimates(trace, input_set=5, buffer_length=8)
    assert result["final_mu"] == mu[-2, 0]  # the FMU's row k holds the outputs after trace row k
