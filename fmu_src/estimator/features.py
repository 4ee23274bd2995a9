"""The paper's pre-processing (section II, eq. 1-4) as a streaming per-sample feature extractor.

Per wheel i the features are, in this order (:data:`FEATURE_NAMES`, SI units in :data:`FEATURE_UNITS`):

- ``V0``   [m/s]    vehicle speed captured at the braking onset;
- ``dVx``  [m/s2]   eq. 1, mean gradient of vx over the buffer (negative while braking);
- ``slip`` [1]      eq. 2, mean slip ratio ``(vx - omega_i*R) / vx`` over the buffer;
- ``mass`` [kg]     the vehicle mass estimate;
- ``P``    [bar]    eq. 3, mean brake pressure of the wheel over the buffer;
- ``dP``   [bar/s]  eq. 4, mean pressure gradient of the wheel over the buffer.

- ``mu_used``, ``brake_norm``, ``slip_slope``, ``slip_adapted`` [1]: the physics-informed features
  of physics.py (utilised friction from the wheel-spin balance and the load transfer, normalised
  brake force, secant slope of the force-slip curve, the slip relative to the wheel's free-rolling
  slip of free_rolling.py), computed from the same buffer means and the vehicle calibration; the
  buffer holds each wheel's angular acceleration for them.

The paper's 4-, 5- and 6-input classifiers use the first 4, 5 or 6 of them, exactly as the paper
defines them; input set 7 (the project's, beyond the paper) uses all ten (:data:`INPUT_SET_FEATURES`).

Choices where the paper is silent or self-contradictory:

- **Eq. 2 and 3 as printed average sample-to-sample differences** ``(sigma_t - sigma_t-1)`` and
  ``(P_t - P_t-1)``, which would make them copies of a gradient without the 1/dt and contradicts
  the text ("average slip ratio", "average braking pressure"). Implemented: the *means of the
  slip ratio and of the pressure* over the buffer, as the text says.
- **Fixed sample period.** Samples enter the circular buffers on a grid of ``sample_time``
  (default 10 ms, the ECU cycle) counted from the first call, whatever the caller's step: with a
  1 ms communication step every 10th call pushes, with 20 ms every call does. Every gradient is
  divided by the real elapsed time between the two buffered samples, so a constant deceleration
  gives the same dVx for any step from 1 to 20 ms. Braking detection also runs on that grid.
- **Any communication step** (:meth:`FeatureExtractor.sample_times`): a step [t, t + h) samples
  every grid point inside it with the inputs set before the step, held (a zero-order hold, as an
  ECU task reads the latest bus values). Steps of 1 or 10 ms sample exactly as a 1 ms run does; a
  7 ms or a mixed 1/7/3/0.5 ms pattern samples the same grid with inputs up to one step old; a
  20 ms step feeds two grid points the same inputs (the estimator warns once about that lag).
- **Buffers run continuously** (like an ECU's), N = ``buffer_length`` entries per signal; each
  entry of a gradient buffer is ``(x_k - x_k-1) / (t_k - t_k-1)``. A wheel's features are only
  published once its last N entries are all built from usable samples (see ``clean`` below).
- **Braking onset**: the largest wheel pressure reaches ``brake_pressure_threshold`` (bar);
  V0 is vx at that sample. **Braking end**: every pressure stays below the threshold for
  ``brake_release_time``; the next onset re-arms the window with a new V0 (the accelerate/brake
  cycles of the paper's Fig. 12-14), so ABS dumps shorter than that time do not restart braking.
- **Window** of eq. 1-4: features are refreshed while braking and max(0.2 km/h,
  ``estimate_min_speed``) < vx < 0.99 V0, and held otherwise. The paper holds them only below
  0.2 km/h; near standstill, though, the slip ratio is dominated by the wheel-speed resolution
  and the ABS has stopped regulating (locked wheels), so by default the features (and with them
  the estimate) are held below 2 m/s (7.2 km/h). ``estimate_min_speed = 0`` gives the paper's
  window.
- **Slip ratio** denominator is ``max(|vx|, slip_speed_floor)`` and the ratio is clipped to
  [-1, 1], so it stays finite near standstill (a locked wheel gives 1 above the floor).

The extractor's state is explicit (:meth:`FeatureExtractor.get_state` / ``set_state``) so an FMU can
save and restore it bit-identically. :func:`compute_features` runs exactly this streaming code over
a whole recorded run: the training pipeline must use it, never re-implement the features.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np

from . import free_rolling
from .calibration import CALIBRATION_NAMES, PAPER_CAR, calibration_problem
from .inputs import CheckedSample, InputGuard, InputLimits
from .physics import PHYSICS_FEATURE_NAMES, PHYSICS_FEATURE_UNITS, wheel_friction_features
from .state import ListArray, restore, snapshot

PAPER_FEATURE_NAMES = ("V0", "dVx", "slip", "mass", "P", "dP")
FEATURE_NAMES = (*PAPER_FEATURE_NAMES, *PHYSICS_FEATURE_NAMES)
FEATURE_UNITS = ("m/s", "m/s2", "1", "kg", "bar", "bar/s", *PHYSICS_FEATURE_UNITS)
# Input set -> the number of leading FEATURE_NAMES it uses: the paper's 4, 5, 6; set 7 all ten.
INPUT_SET_FEATURES = {4: 4, 5: 5, 6: 6, 7: len(FEATURE_NAMES)}
V_STOP = 0.2 / 3.6  # m/s, eq. 1-4: below 0.2 km/h the features are held
WINDOW_FRACTION = 0.99  # eq. 1-4: features only below 0.99 V0
# Columns of the combined circular buffer: dVx, then slip, pressure, pressure gradient and wheel
# angular acceleration per wheel.
_DVX, _SLIP, _P, _DP, _DOMEGA = 0, slice(1, 5), slice(5, 9), slice(9, 13), slice(13, 17)
BUFFER_COLUMNS = 17
# One buffer row as bytes: a row enters the buffer by one struct call on its memory instead of
# numpy's conversion from a list (numpy calls are the dearest part of a grid sample in a loop of
# FMUs, whose other calls leave the caches cold).
_ROW = struct.Struct(f"{BUFFER_COLUMNS}d")
_pack_row = _ROW.pack_into
_NO_PHYSICS = ((0.0,) * len(PHYSICS_FEATURE_NAMES),) * 4  # the paper's sets: columns 6-9 stay 0
# Per-wheel zips run over four-wheel lists without strict= (pyproject.toml's per-file-ignores says why).
_GRID_TOLERANCE = 1e-6  # fraction of a sample period: absorbs rounding of the caller's time
# How far ``quiet_start`` stays before the next grid point: this fraction of a sample period (wider
# than the grid tolerance) and at least _QUIET_MIN [s] (beyond sample_clock's rounding to 1 ns).
_QUIET_MARGIN = 1e-5
_QUIET_MIN = 2e-9


@dataclass(frozen=True)
class FeatureParams:
    """Parameters of the pre-processing (units in the field comments)."""

    wheel_radius: float = PAPER_CAR["wheel_radius"]  # m
    buffer_length: int = 10  # the paper's N
    sample_time: float = 0.01  # s, period of the buffer pushes
    brake_pressure_threshold: float = 2.0  # bar
    brake_release_time: float = 0.3  # s
    slip_speed_floor: float = 0.5  # m/s
    estimate_min_speed: float = 2.0  # m/s, features held below this speed (see the module doc)
    # The rest of the vehicle calibration (calibration.py; wheel_radius above is its first entry).
    wheel_inertia: float = PAPER_CAR["wheel_inertia"]  # kg.m2
    brake_gain_front: float = PAPER_CAR["brake_gain_front"]  # N.m/bar
    brake_gain_rear: float = PAPER_CAR["brake_gain_rear"]  # N.m/bar
    wheelbase: float = PAPER_CAR["wheelbase"]  # m
    cg_to_front: float = PAPER_CAR["cg_to_front"]  # m
    cg_height: float = PAPER_CAR["cg_height"]  # m

    def __post_init__(self) -> None:
        if int(self.buffer_length) != self.buffer_length or self.buffer_length < 2:
            raise ValueError(f"buffer_length must be an integer >= 2, got {self.buffer_length}")
        for name in ("wheel_radius", "sample_time", "brake_pressure_threshold", "slip_speed_floor"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")
        if not (math.isfinite(self.estimate_min_speed) and self.estimate_min_speed >= 0):
            raise ValueError(f"estimate_min_speed must be >= 0, got {self.estimate_min_speed}")
        if not (math.isfinite(self.brake_release_time) and self.brake_release_time >= 0):
            raise ValueError(f"brake_release_time must be >= 0, got {self.brake_release_time}")
        problem = calibration_problem(self.calibration())
        if problem:
            raise ValueError(problem)

    def calibration(self) -> dict[str, float]:
        """The vehicle calibration, by calibration.CALIBRATION_NAMES."""
        return {name: getattr(self, name) for name in CALIBRATION_NAMES}


class FeatureExtractor:
    """Streaming eq. 1-4 for the four wheels at once.

    After each :meth:`update`: ``features`` [4, 10] holds the current (possibly held) features,
    ``updated`` [4] says which wheels' features were refreshed by this call, ``braking`` whether a
    braking is in progress and ``published`` [4] which wheels got features during it.
    ``clean`` [4] counts the newest buffer entries per wheel built from usable samples only.
    Scalars and short lists are plain Python (faster than numpy at this size); ``features``,
    ``updated`` and ``published`` read as numpy arrays made from plain lists (state.ListArray), whose
    rows a refresh replaces and never modifies in place.
    """

    features = ListArray(float)
    published = ListArray(bool)
    updated = ListArray(bool)

    STATE_FIELDS = (
        "t0",
        "sample_index",
        "prev_t",
        "prev_vx",
        "prev_wheels",
        "prev_ok",
        "buffer",
        "head",
        "clean",
        "braking",
        "v0",
        "release_since",
        "features",
        "published",
        "updated",
        "any_updated",
        "slip_offset",
        "offset_count",
    )

    def __init__(self, params: FeatureParams | None = None, physics_features: bool = True) -> None:
        """``physics_features=False``: columns 6-9 (input set 7's) stay 0 and no free-rolling slip
        is tracked, for the paper's sets."""
        self.params = params or FeatureParams()
        self.physics_features = physics_features
        n = int(self.params.buffer_length)
        self.t0 = math.nan  # origin of the sample grid: time of the first update
        self.sample_index = -1  # grid index of the last pushed sample
        self.prev_t = math.nan
        self.prev_vx = 0.0
        self.prev_wheels = [0.0] * 8  # the last sample's pressures [bar], then wheel speeds [rad/s]
        self.prev_ok = [False] * 4
        self.buffer = np.zeros((n, BUFFER_COLUMNS))
        self._bind_buffer()
        self.head = 0
        self.clean = [0] * 4
        self._full = [n] * 4  # clean when every wheel's buffer is usable
        self._zero_gradients = [0.0] * 8  # the gradient entries of the first push
        self.braking = False
        self.v0 = 0.0
        self.release_since = math.nan
        self._features = [[0.0] * len(FEATURE_NAMES) for _ in range(4)]
        self._published = [False] * 4
        self._updated = [False] * 4
        self.any_updated = False
        self.slip_offset = [0.0] * 4  # free-rolling slip per wheel (free_rolling.py), set 7 only
        self.offset_count = [0] * 4
        self.offset_memory = free_rolling.samples(self.params.sample_time)
        self.quiet_start = self.quiet_end = math.nan  # see _next_quiet; NaN before the first sample
        self._quiet_margin = max(_QUIET_MARGIN * self.params.sample_time, _QUIET_MIN)  # s
        self._window_low = max(V_STOP, self.params.estimate_min_speed)  # m/s, eq. 1-4 window

    def feature_rows(self) -> list[list[float]]:
        """``features`` as its plain rows [4][10], to read, not to modify (no copy)."""
        return self._features

    def updated_wheels(self) -> list[bool]:
        """``updated`` as its plain list [4], to read, not to modify (no copy)."""
        return self._updated

    def published_wheels(self) -> list[bool]:
        """``published`` as its plain list [4], to read, not to modify (no copy)."""
        return self._published

    def get_state(self) -> dict:
        return snapshot(self, self.STATE_FIELDS)

    def set_state(self, data: dict) -> None:
        restore(self, self.STATE_FIELDS, data)
        self._bind_buffer()
        self._next_quiet()

    def _bind_buffer(self) -> None:
        """Derive from ``buffer`` what :meth:`_push` writes besides it: its dVx column as plain
        floats (:meth:`_adapt_radius` sums them) and its bytes, into which a row is packed."""
        self._dvx_column = self.buffer[:, _DVX].tolist()
        self._buffer_bytes = memoryview(self.buffer).cast("B")

    def _next_quiet(self) -> None:
        """Set ``quiet_start`` and ``quiet_end`` [s]: a communication step [t, t + h) with
        t < quiet_start and t + h < quiet_end samples nothing, neither by :meth:`sample_times` (the
        next grid point is at least half the grid tolerance beyond the step's end) nor by
        :meth:`due` at t (it is clear of the grid tolerance and of the rounding to whole
        nanoseconds before it). NaN (every comparison False) before the first sample. Derived from
        ``t0`` and ``sample_index``, so not part of the state."""
        sample_time = self.params.sample_time
        next_grid_point = self.t0 + (self.sample_index + 1) * sample_time
        self.quiet_start = next_grid_point - self._quiet_margin
        self.quiet_end = next_grid_point + 0.5 * _GRID_TOLERANCE * sample_time

    def due(self, t: float) -> bool:
        """True if a sample at ``t`` [s] enters the buffers: the first call, or a new grid point."""
        if self.t0 != self.t0:  # NaN: first call
            return True
        return math.floor((t - self.t0) / self.params.sample_time + _GRID_TOLERANCE) > self.sample_index

    def sample_times(self, t: float, h: float) -> list[float]:
        """The points of the sample grid inside the communication step [t, t + h) not sampled yet [s].

        A grid point within the grid tolerance of ``t`` is returned as ``t`` itself, so steps that
        start on the grid (1 ms, 10 ms) sample exactly at the step's start as :meth:`due` does. On
        the first call the grid starts at ``t``.
        """
        ts = self.params.sample_time
        t0 = t if self.t0 != self.t0 else self.t0
        first = max(self.sample_index + 1, math.ceil((t - t0) / ts - _GRID_TOLERANCE))
        end = math.ceil((t + h - t0) / ts - _GRID_TOLERANCE)
        times = []
        for k in range(first, end):
            grid_time = t0 + k * ts
            times.append(t if abs(grid_time - t) <= _GRID_TOLERANCE * ts else grid_time)
        return times

    def skip(self) -> None:
        """A call between grid points: nothing enters the buffers and nothing is refreshed."""
        if self.any_updated:
            self._updated = [False] * 4
            self.any_updated = False

    def idle(self, t: float) -> bool:
        """True, after :meth:`skip`, if a sample at ``t`` [s] (rounded as :func:`sample_clock` does)
        does not enter the buffers."""
        if self.due(sample_clock(t)):
            return False
        self.skip()
        return True

    def update(self, t: float, vx: float, omega, pressure, mass: float, wheel_ok) -> bool:
        """Feed one sanitised sample at time ``t`` [s]; return True if it entered the buffers.

        vx [m/s], omega[4] [rad/s], pressure[4] [bar], mass [kg]; ``wheel_ok[4]`` marks the wheels
        whose sample is usable (see :class:`~.inputs.InputGuard`).
        """
        params = self.params
        if self.any_updated:
            self._updated = [False] * 4
            self.any_updated = False
        if self.t0 != self.t0:  # NaN: first call
            self.t0 = t
        k = math.floor((t - self.t0) / params.sample_time + _GRID_TOLERANCE)
        if k <= self.sample_index:
            return False
        self.sample_index = k
        self._next_quiet()
        slip = self._push(t, vx, omega, pressure, wheel_ok)
        self._track_braking(t, vx, pressure)
        if self.physics_features:
            self._adapt_radius(vx, slip)
        if self.braking and self._window_low < vx < WINDOW_FRACTION * self.v0:
            n = params.buffer_length
            ready = [True] * 4 if self.clean == self._full else [count >= n for count in self.clean]
            if True in ready:
                self._refresh(ready, mass)
        return True

    def _adapt_radius(self, vx: float, slip: list[float]) -> None:
        """Update the free-rolling slips with this sample's ``slip`` [1] if the car rolls free."""
        if not free_rolling.may_roll_free(self.braking, vx):  # braking or slow: no buffer sum
            return
        n = self.params.buffer_length
        total = 0.0  # the buffer's mean dVx, summed in row order as the C twin does
        for value in self._dvx_column:
            total += value
        if free_rolling.steady(total / n):
            full = [count >= n for count in self.clean]  # dVx is a mean of real samples only then
            self.slip_offset, self.offset_count = free_rolling.adapt(
                self.slip_offset, self.offset_count, slip, full, self.offset_memory
            )

    def _refresh(self, ready: list[bool], mass: float) -> None:
        """New features from the buffer means for the ``ready`` wheels; the others keep theirs.

        Plain Python on the 4 x 9 values: numpy's masked assignments cost more than the arithmetic
        here. The physics features are computed only if wanted.
        """
        # ndarray.mean is this sum (row by row, in row order) divided by the count, without its
        # Python-level wrapper; the division in Python is the same IEEE division, a numpy call less.
        n = self.params.buffer_length
        means = [total / n for total in np.add.reduce(self.buffer, axis=0).tolist()]
        dvx, slip, pressure, dp = means[_DVX], means[_SLIP], means[_P], means[_DP]
        if self.physics_features:
            adapted = [s - offset for s, offset in zip(slip, self.slip_offset)]
            extras = wheel_friction_features(self.params, mass, dvx, pressure, means[_DOMEGA], adapted)
        else:
            extras = _NO_PHYSICS
        v0 = self.v0
        fresh = [[v0, dvx, s, mass, p, d, *extra] for s, p, d, extra in zip(slip, pressure, dp, extras)]
        if False in ready:  # the others keep their rows
            fresh = [new if now else row for new, row, now in zip(fresh, self._features, ready)]
        self._features = fresh
        self._updated = ready
        self.any_updated = True
        if False in self._published:
            self._published = [done or now for done, now in zip(self._published, ready)]

    def _push(
        self, t: float, vx: float, omega: list[float], pressure: list[float], wheel_ok: list[bool]
    ) -> list[float]:
        """Buffer one sample; return its slip ratio per wheel [1].

        ``omega``, ``pressure`` [4] and ``wheel_ok`` [4] may be any sequences (the input guard gives
        lists); ``wheel_ok`` is kept as Python bools in a list of its own (the state's JSON holds no
        numpy booleans, and a caller may reuse its list).
        """
        # Plain Python on 13 numbers is faster than numpy calls on 4-element arrays, and conditional
        # expressions than min/max calls: the clip below is min(1, max(-1, s)) exactly, NaN to -1.
        radius = self.params.wheel_radius
        scale = 1.0 / max(abs(vx), self.params.slip_speed_floor)
        slip = [(s if s < 1.0 else 1.0) if (s := (vx - w * radius) * scale) > -1.0 else -1.0 for w in omega]
        wheels = [*pressure, *omega]  # the per-wheel signals with a gradient column, in buffer order
        dt = t - self.prev_t
        if dt > 0:  # False on the first push (prev_t is NaN)
            dvx = (vx - self.prev_vx) / dt
            gradients = [(now - before) / dt for now, before in zip(wheels, self.prev_wheels)]
        else:
            dvx, gradients = 0.0, self._zero_gradients
        head = self.head
        _pack_row(self._buffer_bytes, head * _ROW.size, dvx, *slip, *pressure, *gradients)
        self._dvx_column[head] = dvx
        self.head = (head + 1) % self.params.buffer_length
        ok = list(map(bool, wheel_ok))
        self._count_clean(dt > 0, ok)
        self.prev_t, self.prev_vx, self.prev_wheels, self.prev_ok = t, vx, wheels, ok
        return slip

    def _count_clean(self, has_prev: bool, ok: list[bool]) -> None:
        """Advance ``clean``: an entry is usable if this sample and (for the gradients) the previous
        one are; counts stop at the buffer length."""
        n = self.params.buffer_length
        if not has_prev:
            self.clean = [0] * 4
        elif self.clean != self._full or False in ok or False in self.prev_ok:  # else all stay full
            self.clean = [
                (count + 1 if count < n else n) if now and before else 0
                for count, now, before in zip(self.clean, ok, self.prev_ok)
            ]

    def _track_braking(self, t: float, vx: float, pressure) -> None:
        params = self.params
        if max(pressure) >= params.brake_pressure_threshold:
            self.release_since = math.nan
            if not self.braking:
                self.braking = True
                self.v0 = vx
                self._published = [False] * 4
        elif self.braking:
            if self.release_since != self.release_since:
                self.release_since = t
            if t - self.release_since >= params.brake_release_time - _GRID_TOLERANCE * params.sample_time:
                self.braking = False
                self.release_since = math.nan


def sample_clock(t: float) -> float:
    """``t`` [s] rounded to whole nanoseconds (see :func:`process_sample`)."""
    return round(t * 1e9) / 1e9


def process_sample(
    guard: InputGuard, extractor: FeatureExtractor, t: float, vx: float, omega, pressure, mass: float
) -> CheckedSample | None:
    """One step of the front end: check the raw sample, then feed the sanitised one to eq. 1-4.

    The estimator and :func:`compute_features` both call this, so training and the FMU see the
    same features. ``t`` is rounded to whole nanoseconds first, so importers that count time
    differently (fmpy adds floats, libcosim counts integer nanoseconds) give bit-identical results.
    Inputs are only read on the sample grid (like an ECU task with period ``sample_time``): between
    grid points nothing is checked or buffered and None is returned.
    """
    t = sample_clock(t)
    if not extractor.due(t):
        extractor.skip()
        return None
    sample = guard.check(t, vx, omega, pressure, mass)
    extractor.update(t, sample.vx, sample.omega, sample.pressure, sample.mass, sample.wheel_ok)
    return sample


@dataclass
class FeatureTrace:
    """:func:`compute_features` output for a run of T samples."""

    time: np.ndarray  # [T] s
    features: np.ndarray  # [T, 4, 10] features after each sample (held between refreshes)
    updated: np.ndarray  # [T, 4] bool, features refreshed at this sample: the training rows
    braking: np.ndarray  # [T] bool
    fault_code: np.ndarray  # [T] int, see inputs.py


def compute_features(
    time: np.ndarray,
    vx: np.ndarray,
    omega: np.ndarray,
    pressure: np.ndarray,
    mass: np.ndarray,
    params: FeatureParams | None = None,
    limits: InputLimits | None = None,
) -> FeatureTrace:
    """Run the streaming pre-processing (input checks + eq. 1-4) over a recorded run.

    time [T] s, vx [T] m/s, omega [T, 4] rad/s (fl, fr, rl, rr), pressure [T, 4] bar, mass [T] kg
    (a scalar is broadcast). Calls exactly what the estimator calls at each step, in the same order.
    """
    params = params or FeatureParams()
    time = np.asarray(time, dtype=float)
    count = time.shape[0]
    vx = np.broadcast_to(np.asarray(vx, dtype=float), (count,))
    omega = np.broadcast_to(np.asarray(omega, dtype=float), (count, 4))
    pressure = np.broadcast_to(np.asarray(pressure, dtype=float), (count, 4))
    mass = np.broadcast_to(np.asarray(mass, dtype=float), (count,))
    guard = InputGuard(limits or limits_for(params))
    extractor = FeatureExtractor(params)
    features = np.empty((count, 4, len(FEATURE_NAMES)))
    updated = np.zeros((count, 4), dtype=bool)
    braking = np.zeros(count, dtype=bool)
    fault_code = np.zeros(count, dtype=np.int64)
    rows = zip(time.tolist(), vx.tolist(), omega.tolist(), pressure.tolist(), mass.tolist(), strict=True)
    current = extractor.features  # the features change only when a sample refreshes them
    for k, (t, v, w, p, m) in enumerate(rows):
        sample = process_sample(guard, extractor, t, v, w, p, m)
        if extractor.any_updated:
            current = extractor.features
            updated[k] = extractor.updated
        features[k] = current
        braking[k] = extractor.braking
        fault_code[k] = sample.fault_code if sample is not None else fault_code[k - 1] if k else 0
    return FeatureTrace(time, features, updated, braking, fault_code)


def limits_for(params: FeatureParams, **overrides) -> InputLimits:
    """The input limits that go with ``params`` (same wheel radius and brake threshold)."""
    return InputLimits(
        wheel_radius=params.wheel_radius,
        brake_pressure_threshold=params.brake_pressure_threshold,
        **overrides,
    )
