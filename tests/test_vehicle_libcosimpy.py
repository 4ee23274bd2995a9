"""VehicleDynamics.fmu in a second importer: libcosim (libcosimpy) gives fmpy's trajectory."""

from __future__ import annotations

from conftest import run_fresh


def test_libcosimpy_and_fmpy_give_the_same_trajectory(vehicle_fmu):
    result = run_fresh(
        f"""
        import json
        import numpy as np
        import fmpy
        from fmpy.fmi2 import FMU2Slave
        from roadmu.fmi import fmi_logging
        from roadmu.fmi.libcosim_runner import run_libcosim

        fmu = {str(vehicle_fmu)!r}
        outputs = ["vx", "omega_fl", "omega_rr", "p_fl", "p_rr", "x", "y", "yaw_rate", "abs_active"]
        parameters = dict(v0=20.0, mu_left=0.9, mu_right=0.1, mu_left_after=0.9, mu_right_after=0.1,
                          noise_vx=0.05, noise_seed=3)
        demand = lambda t: 0.0 if t < 0.2 else min(150.0, (t - 0.2) * 1500.0)
        step, stop = 1e-3, 2.0
        cosim = run_libcosim(fmu, stop, step, outputs, parameters, {{"p_demand": demand}})

        description = fmpy.read_model_description(fmu)
        refs = {{v.name: v.valueReference for v in description.modelVariables}}
        slave = FMU2Slave(guid=description.guid, unzipDirectory=fmpy.extract(fmu),
                          modelIdentifier="VehicleDynamics", instanceName="fmpy")
        slave.instantiate(callbacks=fmi_logging.callbacks())
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        for name, value in parameters.items():
            if name == "noise_seed":
                slave.setInteger([refs[name]], [value])
            else:
                slave.setReal([refs[name]], [value])
        slave.exitInitializationMode()
        rows = []
        for k in range(int(round(stop / step))):
            slave.setReal([refs["p_demand"]], [demand(k * step)])
            slave.doStep(k * step, step)
            reals = slave.getReal([refs[n] for n in outputs[:-1]])
            rows.append(reals + slave.getBoolean([refs["abs_active"]]))
        fmpy_rows = np.array(rows, dtype=float)
        cosim_rows = np.column_stack([cosim[n] for n in outputs]).astype(float)
        print(json.dumps({{"max_difference": float(np.abs(fmpy_rows - cosim_rows).max()),
                          "rows": len(rows), "cosim_rows": len(cosim_rows),
                          "abs_active_share": float(cosim_rows[:, -1].mean()),
                          "final_vx": float(cosim_rows[-1, 0])}}))
        """
    )
    assert result["rows"] == result["cosim_rows"] == 2000
    # Bit-identical: the FMU rounds the step to whole nanoseconds, as libcosim counts time.
    assert result["max_difference"] == 0.0
    assert result["abs_active_share"] > 0.5  # the run did brake on split mu
    assert result["final_vx"] < 15.0
