"""The vehicle calibration of both estimator FMUs: defaults are the vehicle FMU's (the paper's car),
and a physically impossible calibration fails initialisation with a message naming the parameter,
in process, in the Python FMU and in the native FMU."""

from __future__ import annotations

import pytest
from conftest import run_fresh
from estimator_traces import braking

from roadmu.estimator.calibration import CALIBRATION_NAMES, PAPER_CAR
from roadmu.estimator.estimator import EstimatorParams
from roadmu.estimator.features import FeatureParams
from roadmu.fmi.interface import load_interface
from roadmu.paths import REPO_ROOT
from roadmu.scenarios.catalogue import vehicle_interface

ESTIMATOR_INTERFACE = REPO_ROOT / "fmu_src" / "FrictionEstimator" / "interface.toml"
# (parameter, impossible value, words the error must contain)
IMPOSSIBLE = [
    ("wheel_radius", 0.0, "wheel_radius must be finite and > 0, got 0"),
    ("wheel_inertia", 0.0, "wheel_inertia must be finite and > 0, got 0"),
    ("brake_gain_front", -24.0, "brake_gain_front must be finite and > 0, got -24"),
    ("brake_gain_rear", 0.0, "brake_gain_rear must be finite and > 0, got 0"),
    ("wheelbase", -2.0, "wheelbase must be finite and > 0, got -2"),
    (
        "cg_to_front",
        3.2,
        "cg_to_front must lie strictly inside the wheelbase (0 < cg_to_front < 2.874 m), got 3.2",
    ),
    ("cg_to_front", 0.0, "cg_to_front must lie strictly inside the wheelbase"),
    ("cg_height", 0.0, "cg_height must be finite and > 0, got 0"),
]


def test_defaults_are_the_vehicle_fmus_parameters():
    vehicle = vehicle_interface()
    estimator = load_interface(ESTIMATOR_INTERFACE)
    for name in CALIBRATION_NAMES:
        assert estimator[name].unit == vehicle[name].unit, name
        assert estimator[name].start == vehicle[name].start == PAPER_CAR[name], name
        assert getattr(EstimatorParams(), name) == getattr(FeatureParams(), name) == PAPER_CAR[name], name


@pytest.mark.parametrize("name, value, words", IMPOSSIBLE)
def test_an_impossible_calibration_is_rejected_naming_it(name, value, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        EstimatorParams(**{name: value})


def test_a_possible_foreign_car_is_accepted():
    van = {
        "wheel_radius": 0.36,
        "wheel_inertia": 2.1,
        "brake_gain_front": 40.0,
        "brake_gain_rear": 22.0,
        "wheelbase": 3.4,
        "cg_to_front": 1.5,
        "cg_height": 0.9,
    }
    assert EstimatorParams(**van).calibration() == van


def _initialise_with(fmu_path: str, trace_path: str, cases: list[tuple[str, float]]) -> dict:
    """Replay a short trace through a fresh process's FMU once per (parameter, value) case."""
    return run_fresh(
        f"""
        import json
        import numpy as np
        from roadmu.fmi import fmi_logging
        from roadmu.evaluation.replay import run_fmu
        trace = np.load({trace_path!r})
        report = {{}}
        for index, (name, value) in enumerate({cases!r}):
            with fmi_logging.capture() as messages:
                try:
                    run_fmu({fmu_path!r}, trace, {{name: value}})
                    failed = False
                except Exception:
                    failed = True
            report[str(index)] = {{"failed": failed, "messages": [m.message for m in messages]}}
        print(json.dumps(report))
        """
    )


def test_an_impossible_calibration_fails_initialisation_of_both_fmus(fmu_dir, tmp_path):
    trace_path = str(braking(duration=0.05).save(tmp_path / "trace.npy"))
    cases = [(name, value) for name, value, _ in IMPOSSIBLE]
    native = _initialise_with(str(fmu_dir / "FrictionEstimatorNative.fmu"), trace_path, cases)
    result = {f"FrictionEstimatorNative {k}": v for k, v in native.items()}
    # The Python FMU's guard answers the exception with fmi2Error and leaves pythonfmu's raised instance
    # alone, but each case still gets a fresh process: pythonfmu FMUs share the host's sys.modules.
    for index, case in enumerate(cases):
        python = _initialise_with(str(fmu_dir / "FrictionEstimator.fmu"), trace_path, [case])
        result[f"FrictionEstimator {index}"] = python["0"]
    for fmu in ("FrictionEstimator", "FrictionEstimatorNative"):
        for index, (name, value, words) in enumerate(IMPOSSIBLE):
            outcome = result[f"{fmu} {index}"]
            assert outcome["failed"], f"{fmu} accepted {name} = {value}"
            assert any(words in m for m in outcome["messages"]), (fmu, name, outcome["messages"])
