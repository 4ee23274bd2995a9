"""Why normal braking on an unseen tyre law is hard: the slip at which each tyre law reaches the same
utilised friction, on snow and on asphalt.

    python tools/tyre_observability.py [--vehicle saloon_1100] [--band 0.18 0.26]

Drives the foreign suite's ``<vehicle>_snow_50`` and ``<vehicle>_asphalt_50`` runs (a ramp to
0.27 g and to 0.5 g, training/foreign.toml) with each of VehicleDynamics' tyre laws (``tyre_model``
0, 1, 2) and prints, over the refreshed samples whose utilised friction (input set 7's ``mu_used``)
lies in the band, the median wheel slip and force-slip secant slope. Below the friction limit these
are all a network sees of the road: where a snow row of one law matches an asphalt row of another,
no estimator trained on the one can read the other's snow correctly before the tyre saturates.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from roadmu.cosim import Component, CoSimulation
from roadmu.estimator.features import FEATURE_NAMES, FeatureParams
from roadmu.paths import VEHICLE_FMU
from roadmu.scenarios.calibration import calibration_of
from roadmu.scenarios.foreign import foreign_suite
from roadmu.training.dataset_runs import run_rows

TYRE_LAWS = {
    0: "Magic Formula, mu-interpolated",
    1: "Magic Formula, peak-scaled",
    2: "Burckhardt",
    3: "brush",
    4: "TMsimple",
}


def band_medians(
    result: np.ndarray, params: FeatureParams, band: tuple[float, float]
) -> tuple[float, float, int]:
    """Median slip and secant slope [1] over the samples with mu_used in ``band``, and their count."""
    rows = run_rows(result, params)["features"]  # the training dataset's rows of this run
    used = rows[:, FEATURE_NAMES.index("mu_used")]
    here = (used >= band[0]) & (used <= band[1])
    if not here.any():
        return float("nan"), float("nan"), 0
    slip = rows[here, FEATURE_NAMES.index("slip")]
    slope = rows[here, FEATURE_NAMES.index("slip_slope")]
    return float(np.median(slip)), float(np.median(slope)), int(here.sum())


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--vehicle", default="saloon_1100", help="a vehicle of training/foreign.toml")
    parser.add_argument("--band", nargs=2, type=float, default=(0.18, 0.26), help="mu_used band [1]")
    args = parser.parse_args()
    suite = foreign_suite()
    print(f"{args.vehicle}, samples with mu_used in [{args.band[0]}, {args.band[1]}]:")
    print(f"{'tyre law':34s} {'road':8s} {'slip':>7s} {'slope':>6s} {'samples':>8s}")
    with CoSimulation([Component(VEHICLE_FMU, name="VehicleDynamics")], step=0.01) as cosim:
        for model, law in TYRE_LAWS.items():
            for road in ("snow", "asphalt"):
                scenario = suite.scenarios[f"{args.vehicle}_{road}_50"]
                parameters = {**scenario.parameters, "tyre_model": model}
                run = replace(scenario, parameters=parameters)
                result = cosim.run(run.duration, dict(run.signals), {"VehicleDynamics": parameters})
                slip, slope, count = band_medians(
                    result, FeatureParams(**calibration_of(parameters)), args.band
                )
                print(f"{law:34s} {road:8s} {slip:7.4f} {slope:6.1f} {count:8d}")


if __name__ == "__main__":
    main()
