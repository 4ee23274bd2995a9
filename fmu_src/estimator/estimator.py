"""The whole per-step friction estimator that the FrictionEstimator FMU wraps (pure Python + numpy).

Each :meth:`FrictionEstimator.step` checks the raw inputs (inputs.py), feeds the sanitised sample to
the eq. 1-4 pre-processing (features.py) and, for the wheels whose features were refreshed, runs the
eq. 5 network (network.py). Outputs, per wheel (fl, fr, rl, rr):

- ``mu_hat`` [1]: the latest estimate, held outside the braking window; ``mu_default`` before the
  first estimate of that wheel; at input set 7 raised to the class the wheel's recently used
  friction leaves (friction_floor.py), lowered to ice where the wheel's axle slips far at little
  used friction (friction_ceiling.py), then a rear wheel's lowered to its same-side front wheel's
  ice reading of the road under it and raised to that front wheel's floor there (road_memory.py);
- ``valid``: True while the estimate is backed by the current braking, i.e. a braking is in
  progress, the wheel got an estimate since its onset, and the wheel's last ``buffer_length``
  samples and its present sample are all usable, and the wheel is in domain;
- ``in_domain``: the present mass and the wheel's current features lie inside the training domain
  of the weights (domain.py); always True for weights without a recorded domain;
- ``road_class``: road_class.py coding of ``mu_hat`` (0 until the first estimate);

and ``fault_code`` (inputs.py bits) for the present raw sample. Fault appearances, changes and
clearances are queued as ``(level, text)`` messages, level "warning" or "info"; the FMU logs them.
A calibration outside the weights' training domain queues one warning per parameter at construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from .calibration import CALIBRATION_NAMES, PAPER_CAR
from .domain import Domain
from .features import FEATURE_NAMES, INPUT_SET_FEATURES, PAPER_FEATURE_NAMES, FeatureParams
from .friction_ceiling import STATE_FIELDS as CEILING_FIELDS
from .friction_ceiling import FrictionCeiling
from .friction_floor import FrictionFloor
from .inputs import CheckedSample, InputLimits
from .network import WEIGHTS_DIR, Network, weights_path
from .per_wheel import PerWheelEstimator
from .road_class import road_classes
from .road_memory import STATE_FIELDS as MEMORY_FIELDS
from .road_memory import RoadMemory
from .state import restore, snapshot

# Per-wheel zips run over four-wheel lists without strict= (pyproject.toml's per-file-ignores says why).
INPUT_SETS = tuple(INPUT_SET_FEATURES)  # 4, 5, 6: the paper's; 7: with the physics features


@dataclass(frozen=True)
class EstimatorParams:
    """The estimator's parameters, one per FMU parameter (units in the field comments)."""

    wheel_radius: float = PAPER_CAR["wheel_radius"]  # m
    input_set: int = 7  # 7 (physics features, the FMUs' default) or the paper's 4-, 5-, 6-input classifier
    buffer_length: int = 10  # the paper's N
    sample_time: float = 0.01  # s
    brake_pressure_threshold: float = 2.0  # bar
    brake_release_time: float = 0.3  # s
    estimate_min_speed: float = 2.0  # m/s, features and estimate held below this speed
    mu_default: float = 0.9  # 1, mu_hat before a wheel's first estimate
    pressure_max: float = 300.0  # bar, larger pressures are rejected as absurd
    # Vehicle calibration (calibration.py), defaults the paper's car.
    wheel_inertia: float = PAPER_CAR["wheel_inertia"]  # kg.m2
    brake_gain_front: float = PAPER_CAR["brake_gain_front"]  # N.m/bar
    brake_gain_rear: float = PAPER_CAR["brake_gain_rear"]  # N.m/bar
    wheelbase: float = PAPER_CAR["wheelbase"]  # m
    cg_to_front: float = PAPER_CAR["cg_to_front"]  # m
    cg_height: float = PAPER_CAR["cg_height"]  # m

    def __post_init__(self) -> None:
        if self.input_set not in INPUT_SETS:
            raise ValueError(f"input_set must be one of {INPUT_SETS}, got {self.input_set}")
        if not math.isfinite(self.mu_default):
            raise ValueError(f"mu_default must be finite, got {self.mu_default}")
        self.feature_params()
        self.input_limits()

    def feature_params(self) -> FeatureParams:
        return FeatureParams(
            buffer_length=int(self.buffer_length),
            sample_time=self.sample_time,
            brake_pressure_threshold=self.brake_pressure_threshold,
            brake_release_time=self.brake_release_time,
            estimate_min_speed=self.estimate_min_speed,
            **{name: getattr(self, name) for name in CALIBRATION_NAMES},
        )

    def calibration(self) -> dict[str, float]:
        """The vehicle calibration, by calibration.CALIBRATION_NAMES."""
        return {name: getattr(self, name) for name in CALIBRATION_NAMES}

    def input_limits(self) -> InputLimits:
        return InputLimits(
            wheel_radius=self.wheel_radius,
            pressure_max=self.pressure_max,
            brake_pressure_threshold=self.brake_pressure_threshold,
        )


def long_step_warning(step: float, sample_time: float) -> str:
    """The one-time message for a communication step [s] longer than ``sample_time`` [s]."""
    held = math.ceil(step / sample_time - 1e-6)
    return (
        f"communication step {step * 1e3:g} ms is longer than sample_time {sample_time * 1e3:g} ms: "
        f"the inputs of a step are held for the up to {held} samples it spans, so the estimate "
        f"lags the inputs by up to {step * 1e3:g} ms (this is logged once)"
    )


class FrictionEstimator(PerWheelEstimator):
    """Per-wheel road-friction estimator: raw signals in, mu estimates, validity and classes out."""

    def __init__(self, params: EstimatorParams | None = None, weights_dir: str | Path | None = None) -> None:
        """``weights_dir`` holds the ``input_set_<n>.npz`` files (default: the package's weights/)."""
        self.params = params or EstimatorParams()
        directory = WEIGHTS_DIR if weights_dir is None else weights_dir
        path = weights_path(self.params.input_set, directory)
        self.network = Network.load(path)
        self.n_features = INPUT_SET_FEATURES[self.params.input_set]
        self.domain = Domain.load(path, self.n_features)
        expected = FEATURE_NAMES[: self.n_features]
        if self.network.feature_names != expected:
            raise ValueError(
                f"weights expect features {self.network.feature_names}, input_set needs {expected}"
            )
        # Input set 7's physics features, friction floor and ceiling, and road memory only where the
        # network reads them.
        physics = self.n_features > len(PAPER_FEATURE_NAMES)
        super().__init__(self.params, physics_features=physics)
        self.mu_net = list(self._mu_hat)  # the network's own estimates; mu_hat publishes them
        p = self.params
        self.floor = FrictionFloor(p.sample_time, p.buffer_length) if physics else None
        self.ceiling = FrictionCeiling(p.sample_time, p.buffer_length) if physics else None
        self.road_memory = RoadMemory(p.wheelbase, p.sample_time, p.mu_default) if physics else None
        self.messages = [
            ("warning", text)
            for text in self.domain.calibration_warnings(self.params.calibration(), path.name)
        ]
        self.warned_long_step = False  # advance() warns once about steps longer than sample_time
        # The mass in_domain was computed for (None: compute again). in_domain depends only on the
        # mass, the features and which wheels are estimated; the last two change only on a refresh.
        self._domain_mass: float | None = None

    def _update(self, sample: CheckedSample) -> list[bool]:
        """The network's estimate for the wheels whose features were refreshed, published through
        the friction floor, the friction ceiling and the road memory at set 7 (every grid sample:
        evidence ages and the car moves on); ``in_domain`` from the present mass and features.
        Backed: the wheels the extractor publishes in this braking. Plain Python on the four wheels'
        values (per_wheel.py)."""
        extractor = self.extractor
        refreshed = extractor.any_updated
        updated = extractor.updated_wheels()
        rows = extractor.feature_rows()
        if refreshed:
            mu = self.network.one(rows)
            if False in updated:  # the others keep their estimates
                mu = [new if r else old for new, old, r in zip(mu, self.mu_net, updated)]
            self.mu_net = mu
            if False in self._estimated:
                self._estimated = [e or r for e, r in zip(self._estimated, updated)]
            self._domain_mass = None
        if self.road_memory is None:  # a paper input set: the network's estimates as they are
            published = self.mu_net
        else:
            floored = self.floor.apply(self.mu_net, extractor.braking, rows, updated)
            capped = self.ceiling.apply(floored, extractor.braking, rows, updated)
            floors = self.ceiling.uncapped(self.floor.floors)
            published = self.road_memory.follow(capped, sample.vx, floors)
        if refreshed or published != self._mu_hat:
            self._mu_hat = list(published)
            self._road_class = road_classes(self._mu_hat, self._estimated)
        if sample.mass != self._domain_mass:
            self._in_domain = self.domain.in_domain_flags(rows, sample.mass, self._estimated)
            self._domain_mass = sample.mass
        return extractor.published_wheels()

    def advance(self, t: float, h: float, vx: float, omega, pressure, mass: float) -> int:
        """One communication step [t, t + h) [s] with the inputs set before it (as :meth:`step`).

        Every point of the sample grid inside the step is processed with these inputs held, so the
        estimate does not depend on the step size (features.py, "Any communication step"). Returns
        the fault code.
        """
        if self.between_grid_points(t, h):  # the common case
            return self.fault_code
        return self.advance_over_grid(t, h, vx, omega, pressure, mass)

    def advance_over_grid(self, t: float, h: float, vx: float, omega, pressure, mass: float) -> int:
        """:meth:`advance` for a step that :meth:`between_grid_points` has found may hold a point of
        the sample grid (the FMU asks that first, on every step, and then calls this)."""
        sample_time = self.params.sample_time
        if h > sample_time * (1.0 + 1e-6) and not self.warned_long_step:
            self.warned_long_step = True
            self.messages.append(("warning", long_step_warning(h, sample_time)))
        extractor = self.extractor
        times = extractor.sample_times(t, h)  # NaN t0 (first call): from t on
        if times:
            for grid_time in times:
                self.step(grid_time, vx, omega, pressure, mass)
            return self.fault_code
        # No grid point left in the step (one within the grid tolerance was sampled already).
        if extractor.idle(t):
            return self.fault_code
        return self.step(t, vx, omega, pressure, mass)

    def _own_state(self) -> dict:
        own = {"mu_net": list(self.mu_net)}
        if self.road_memory is not None:
            own["floor"] = self.floor.get_state()
            own["ceiling"] = snapshot(self.ceiling, CEILING_FIELDS)
            own["road_memory"] = snapshot(self.road_memory, MEMORY_FIELDS)
        return own

    def _restore_own_state(self, data: dict) -> None:
        self.mu_net = [float(v) for v in data["mu_net"]]
        if self.road_memory is not None:
            self.floor.set_state(data["floor"])
            restore(self.ceiling, CEILING_FIELDS, data["ceiling"])
            restore(self.road_memory, MEMORY_FIELDS, data["road_memory"])

    def set_state(self, data: dict) -> None:
        super().set_state(data)
        self._domain_mass = None
