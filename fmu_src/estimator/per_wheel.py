"""What the network estimator (estimator.py) and the model-based reference (model_based.py) share:
the front end, the per-wheel outputs and their validity, the fault messages and the state.

A subclass says only how a sample refreshes the estimates (:meth:`PerWheelEstimator._update`):
:meth:`PerWheelEstimator.step` runs the input guard and the eq. 1-4 front end
(:func:`~.features.process_sample`), calls it on each point of the sample grid, and then sets
``valid`` and the fault messages the same way for both estimators:

- ``valid`` [per wheel]: while braking, the wheel's estimate is backed by this braking (the mask
  ``_update`` returns), its last ``buffer_length`` samples and its present sample are usable, and it
  is ``in_domain``; False outside braking;
- a change of the fault code queues one ``(level, text)`` message (inputs.fault_message), at most
  ``MAX_QUEUED_MESSAGES`` between two :meth:`pop_messages`.

The per-wheel outputs live in plain Python lists (``_mu_hat``, ...): a grid sample updates four
values, and numpy's call overhead on 4-element arrays cost more than the work. They read as numpy
arrays (:class:`~.state.ListArray`, a new array per read) and :meth:`PerWheelEstimator.wheel_values` gives
the list itself to the FMU, which publishes the values as they are.
"""

from __future__ import annotations

import numpy as np

from .features import FeatureExtractor, process_sample
from .inputs import MAX_QUEUED_MESSAGES, CheckedSample, InputGuard, fault_message
from .road_class import UNKNOWN
from .state import ListArray, restore, snapshot


def valid_flags(
    backed: list[bool], usable: list[bool], clean: list[int], in_domain: list[bool], buffer_length: int
) -> list[bool]:
    """Per wheel while braking: its estimate is ``backed`` by this braking, its present sample
    ``usable``, its last ``buffer_length`` samples too (``clean`` counts them) and it is ``in_domain``.
    Python bools in, Python bools out."""
    if False in backed or False in usable or min(clean) < buffer_length:
        return [
            b and ok and count >= buffer_length and inside
            for b, ok, count, inside in zip(backed, usable, clean, in_domain)
        ]
    return list(in_domain)  # every wheel backed, usable and with a full buffer (the common case)


# Per-wheel zips run over four-wheel lists without strict= (pyproject.toml's per-file-ignores says why).
class PerWheelEstimator:
    """Raw signals in; per wheel ``mu_hat``, ``estimated``, ``road_class``, ``valid``, ``in_domain``
    and the ``fault_code`` out. ``params`` is an :class:`~.estimator.EstimatorParams`."""

    OUTPUT_FIELDS = ("mu_hat", "estimated", "road_class", "valid", "in_domain", "fault_code")
    STATE_FIELDS = OUTPUT_FIELDS  # a subclass puts its own evolving fields in front
    mu_hat = ListArray(float)  # [1]
    estimated = ListArray(bool)
    road_class = ListArray(np.int64)  # road_class.py codes
    valid = ListArray(bool)
    in_domain = ListArray(bool)

    def __init__(self, params, physics_features: bool = True) -> None:
        """``physics_features``: the extractor also computes input set 7's (features.py)."""
        self.params = params
        self.guard = InputGuard(params.input_limits())
        self.extractor = FeatureExtractor(params.feature_params(), physics_features=physics_features)
        self._mu_hat = [float(params.mu_default)] * 4
        self._estimated = [False] * 4
        self._road_class = [UNKNOWN] * 4
        self._valid = [False] * 4
        self._in_domain = [True] * 4
        self.fault_code = 0
        self.messages: list[tuple[str, str]] = []
        self._sample_time = float(params.sample_time)  # s, the longest step between_grid_points passes
        self._buffer_length = int(params.buffer_length)

    def wheel_values(self, name: str) -> list:
        """The per-wheel output ``name`` (one of OUTPUT_FIELDS but fault_code) as its plain list, in
        wheel order; the list itself, to read, not to modify."""
        return getattr(self, "_" + name)

    def wheel_lists(self) -> tuple[list[float], list[bool], list[int], list[bool]]:
        """:meth:`wheel_values` of mu_hat, valid, road_class and in_domain, in one call (the FMU
        publishes them at every grid sample)."""
        return self._mu_hat, self._valid, self._road_class, self._in_domain

    def _update(self, sample: CheckedSample) -> list[bool]:
        """Refresh the estimates and ``in_domain`` from a sample on the grid (the extractor has
        processed it); return per wheel whether its estimate is backed by the current braking."""
        raise NotImplementedError

    def between_grid_points(self, t: float, h: float) -> bool:
        """True if the communication step [t, t + h) [s] holds no point of the sample grid not
        sampled yet, after doing all that such a step does (the refresh flags clear; the outputs,
        the state and the fault code stay): the cheap path of nine in ten steps at 1 ms, three
        comparisons (features.FeatureExtractor._next_quiet). False (nothing done) if the step may
        hold one, or is longer than a sample period.
        """
        extractor = self.extractor
        if t < extractor.quiet_start and t + h < extractor.quiet_end and h <= self._sample_time:
            if extractor.any_updated:
                extractor.skip()
            return True
        return False

    def step(self, t: float, vx: float, omega, pressure, mass: float) -> int:
        """Process the raw inputs at time ``t`` [s]; return the fault code (0: inputs plausible).

        vx [m/s], omega[4] [rad/s], pressure[4] [bar], mass [kg], wheels in the order fl, fr, rl, rr.
        """
        extractor = self.extractor
        sample = process_sample(self.guard, extractor, t, vx, omega, pressure, mass)
        if sample is None:  # between two points of the sample grid: nothing to do
            return self.fault_code
        backed = self._update(sample)
        if extractor.braking:
            self._valid = valid_flags(
                backed, sample.wheel_ok, extractor.clean, self._in_domain, self._buffer_length
            )
        else:
            self._valid = [False] * 4
        if sample.fault_code != self.fault_code:
            self._report(t, sample.fault_code, sample.problems)
        return sample.fault_code

    def _report(self, t: float, code: int, problems: list[str]) -> None:
        self.fault_code = code
        if len(self.messages) < MAX_QUEUED_MESSAGES:
            self.messages.append(fault_message(t, code, problems, self.params.buffer_length))

    def pop_messages(self) -> list[tuple[str, str]]:
        """Return and clear the queued ``(level, text)`` messages."""
        messages, self.messages = self.messages, []
        return messages

    def _own_state(self) -> dict:
        """A subclass's evolving parts beyond ``STATE_FIELDS`` (plain data), by name."""
        return {}

    def _restore_own_state(self, data: dict) -> None:
        """Restore what :meth:`_own_state` returned."""

    def get_state(self) -> dict:
        """A plain-data deep copy of everything that evolves (not the parameters or weights)."""
        return {
            "guard": self.guard.get_state(),
            "extractor": self.extractor.get_state(),
            **self._own_state(),
            "outputs": snapshot(self, self.STATE_FIELDS),
        }

    def set_state(self, data: dict) -> None:
        self.guard.set_state(data["guard"])
        self.extractor.set_state(data["extractor"])
        self._restore_own_state(data)
        restore(self, self.STATE_FIELDS, data["outputs"])
        self.messages = []
