"""The model-based reference estimator: wheel-spin balance, load transfer, a Burckhardt curve fitted
with forgetting, its peak reported once the data show saturation (pure Python + numpy).

It has the network estimator's interface (same inputs, parameters but ``input_set``, outputs) and
shares its front end, validity, fault messages and state (per_wheel.py): the input guard
(inputs.py), the sample grid, braking detection, window and buffers of eq. 1-4 (features.py). On every sample at which the
front end refreshes a wheel's features (braking, inside the window, ``buffer_length`` clean
samples), with the buffer means over the last N samples (slip ``s``, pressure ``P``, vehicle
acceleration ``dVx``, the wheel's spin acceleration ``domega/dt``):

- **utilised friction** ``mu_u = Fb / Fz`` (the extractor's ``mu_used`` feature, computed by
  physics.py, the same code input set 7 uses): the braking force from the wheel-spin balance
  ``Fb = (k_axle P + I domega/dt) / r`` (``domega/dt`` < 0 while the wheel slows; rolling
  resistance and drive torque neglected) over the normal load with the static axle shares and the
  load transfer of the measured deceleration ``Fz_front = m (g (L - a_f) + a h) / (2 L)``,
  ``Fz_rear = m (g a_f - a h) / (2 L)`` (calibration: ``k_axle`` = ``brake_gain_front|rear``,
  ``I`` = ``wheel_inertia``, ``r`` = ``wheel_radius``, ``L`` = ``wheelbase``, ``a_f`` =
  ``cg_to_front``, ``h`` = ``cg_height``; ``m`` the mass input, ``a = -dVx``);
- ``mu_u`` against the slip ``s`` is fed to a Burckhardt RLS bank (tyre_fit.py) unless the wheel is
  near lock (``s > SLIP_FIT_MAX``: a locked wheel's brake torque is no longer ``k P``).

What is reported (``mu_hat``), per wheel:

- once the fitted curve is **saturated** (the largest recent slip has reached its flat top, see
  :meth:`~.tyre_fit.BurckhardtBank.saturated`, and the fit has seen ``buffer_length`` samples in
  this braking): the curve's peak within the slips seen; ``valid`` is True from then on in this
  braking (while the wheel's inputs are usable);
- before that: ``max(hold, mu_u)``, ``valid`` False. ``hold`` is the wheel's last identified peak
  (of this or an earlier braking), ``mu_default`` before any. The utilised friction is a lower
  bound of the road's peak, so the estimate is raised to it whenever the car uses more than the
  hold says; without saturation the curve's peak is an extrapolation and is not reported.
- outside braking and the window the estimate is held, as the network estimator's is.

The fit is reset at each braking onset (each braking identifies its own curve; ``hold`` carries
the knowledge over). ``in_domain``: the wheel's inputs are usable (a physical model has no training
domain).

ABS dumps and locked wheels count as saturation too (see ``_estimate``). Constants (chosen on the
training grid's runs, never on the paper's catalogue; the FMU's readme.md says how):
:data:`FORGETTING`, :data:`ELASTICITY`, :data:`RISE`, :data:`SPREAD`, :data:`SLIP_FIT_MAX`,
:data:`DUMP_SHARE`, :data:`DUMP_SLIP`, :data:`MU_MAX`.
"""

from __future__ import annotations

import numpy as np

from .features import FEATURE_NAMES
from .inputs import CheckedSample
from .per_wheel import PerWheelEstimator
from .physics import GRAVITY
from .road_class import UNKNOWN, road_class
from .state import restore, snapshot
from .tyre_fit import BurckhardtBank

FORGETTING = 0.99  # 1 per fitted sample (10 ms): data 0.7 s old weigh half
ELASTICITY = 0.3  # 1, mu'(s) s / mu(s) of the fit at the largest recent slip: the flat top
RISE = 0.92  # 1, the curve at the smallest recent slip over its peak: the rising part was seen
SPREAD = 0.03  # 1, smallest range of recent slips that identifies a curvature (slip noise ~0.01)
SLIP_FIT_MAX = 0.6  # 1, samples at larger slip (wheel near lock) are not fitted
DUMP_SHARE = 0.3  # 1, a wheel's mean pressure this far below its recent peak while braking: ABS dumped
DUMP_SLIP = 0.1  # 1, ... if the wheel's recent largest slip is at least this (not a driver easing off)
MU_MAX = 1.5  # 1, estimates are clipped to [0, MU_MAX]
_DVX, _SLIP, _P, _MU_USED = (FEATURE_NAMES.index(n) for n in ("dVx", "slip", "P", "mu_used"))


class ModelBasedEstimator(PerWheelEstimator):
    """Per-wheel model-based friction estimator with the outputs of :class:`~.estimator.FrictionEstimator`.

    ``params`` is an :class:`~.estimator.EstimatorParams` (``input_set`` is not used).
    """

    STATE_FIELDS = (
        "was_braking",
        "hold",
        "identified",
        "dumped",
        "pressure_peak",
        "utilised_peak",
        "utilised",
        *PerWheelEstimator.OUTPUT_FIELDS,
    )

    def __init__(self, params) -> None:
        super().__init__(params)
        self.bank = BurckhardtBank(forgetting=FORGETTING)
        self.was_braking = False
        self.hold = np.full(4, float(params.mu_default))
        self.identified = np.zeros(4, dtype=bool)  # a peak identified in this braking
        self.dumped = np.zeros(4, dtype=bool)  # ABS dumped this wheel's pressure in this braking
        self.pressure_peak = np.zeros(4)  # recent largest mean pressure [bar], decaying with FORGETTING
        self.utilised_peak = np.zeros(4)  # recent largest utilised friction [1], decaying likewise
        self.utilised = np.zeros(4)  # latest mu_u [1]

    def _update(self, sample: CheckedSample) -> list[bool]:
        """A new curve at each braking onset; the estimate of the refreshed wheels (module doc).
        In domain: the wheels whose inputs are usable. Backed: the wheels identified in this braking."""
        extractor = self.extractor
        if extractor.braking and not self.was_braking:  # onset: a new curve
            self.bank.reset(np.ones(4, dtype=bool))
            self.identified = np.zeros(4, dtype=bool)
            self.dumped = np.zeros(4, dtype=bool)
            self.pressure_peak = np.zeros(4)
            self.utilised_peak = np.zeros(4)
        self.was_braking = extractor.braking
        if extractor.any_updated:
            self._estimate(extractor.updated)
        self._in_domain = list(sample.wheel_ok)
        return self.identified.tolist()

    def _estimate(self, refreshed: np.ndarray) -> None:
        features = self.extractor.features
        slip = features[:, _SLIP]
        # dVx is the same buffer mean for every refreshed wheel (a held wheel's row may be older).
        deceleration = -float(features[int(np.argmax(refreshed)), _DVX])
        locked = slip > SLIP_FIT_MAX
        utilised = features[:, _MU_USED]
        # A (nearly) locked wheel's brake torque is not k P any more: the car's deceleration / g,
        # the friction the four wheels use on average, stands in for its utilised friction.
        utilised = np.clip(np.where(locked, deceleration / GRAVITY, utilised), 0.0, MU_MAX)
        fit = refreshed & ~locked
        self.bank.update(slip, utilised, fit)
        saturated = fit & (self.bank.count >= self.params.buffer_length)
        saturated &= self.bank.saturated(ELASTICITY, RISE, SPREAD)
        peak = np.clip(self.bank.peak(), 0.0, MU_MAX)
        # A locked wheel is saturation too: the road gives no more than the sliding friction.
        locked &= refreshed
        peak = np.where(locked, utilised, peak)
        # An ABS dump is saturation too: the wheel's pressure falls while the braking goes on and its
        # slip was high (a driver easing off a moderate braking does so at a few per cent of slip).
        # The largest recent utilised friction (decaying with FORGETTING) is then the estimate.
        pressure = features[:, _P]
        self.pressure_peak = np.where(
            refreshed, np.maximum(pressure, FORGETTING * self.pressure_peak), self.pressure_peak
        )
        released = pressure < (1.0 - DUMP_SHARE) * self.pressure_peak
        self.dumped |= refreshed & released & (self.bank.slip_high >= DUMP_SLIP)
        self.utilised_peak = np.where(
            fit, np.maximum(utilised, FORGETTING * self.utilised_peak), self.utilised_peak
        )
        by_abs = refreshed & self.dumped & ~locked
        peak = np.where(
            by_abs, np.where(saturated, np.maximum(peak, self.utilised_peak), self.utilised_peak), peak
        )
        saturated |= locked | by_abs
        self.hold = np.where(saturated, peak, self.hold)
        self.identified |= saturated
        estimate = np.where(saturated, peak, np.maximum(self.hold, utilised))
        self.utilised = np.where(refreshed, utilised, self.utilised)
        self.mu_hat = np.where(refreshed, estimate, self.mu_hat)
        self.estimated |= refreshed
        self.road_class = np.where(self.estimated, road_class(self.mu_hat), UNKNOWN)

    def _own_state(self) -> dict:
        return {"bank": snapshot(self.bank, BurckhardtBank.STATE_FIELDS)}

    def _restore_own_state(self, data: dict) -> None:
        restore(self.bank, BurckhardtBank.STATE_FIELDS, data["bank"])
