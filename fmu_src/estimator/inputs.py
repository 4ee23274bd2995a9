"""Plausibility checks of the estimator's raw input signals (bad-input handling).

Every call of :meth:`InputGuard.check` takes one sample of the raw inputs and returns a sanitised
copy plus a per-wheel "usable" mask. A rejected value is replaced by the last accepted value of the
same signal, so nothing non-finite or absurd ever reaches the feature buffers; the mask tells the
feature extractor which wheels' buffer entries are trustworthy (see ``features.FeatureExtractor``).

Fault codes are bits, OR-ed into one integer (the FMU's ``input_fault_code`` output):

====  ======================  ==============================================================
bit   name                    raised when
====  ======================  ==============================================================
1     NONFINITE               any input is NaN or +-Inf
2     NEGATIVE_SPEED          vx or a wheel's circumferential speed omega*R < -speed_tolerance
4     NEGATIVE_PRESSURE       a brake pressure < -pressure_tolerance
8     ABSURD_PRESSURE         a brake pressure > pressure_max
16    BAD_MASS                mass <= 0, > mass_max, or non-finite
32    STUCK_WHEEL             a wheel speed stays at zero while the car moves and that wheel is
                              not braked (a real lock needs brake pressure), for >= stuck_time;
                              latched until the wheel speed leaves zero
64    ABSURD_SPEED            vx or omega*R > speed_max
====  ======================  ==============================================================

Faults of vx or mass make every wheel unusable; faults of one wheel's omega or pressure only that
wheel. Small negative values within the tolerances are sensor noise around zero and pass unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .calibration import PAPER_CAR
from .state import restore, snapshot

NONFINITE = 1
NEGATIVE_SPEED = 2
NEGATIVE_PRESSURE = 4
ABSURD_PRESSURE = 8
BAD_MASS = 16
STUCK_WHEEL = 32
ABSURD_SPEED = 64

FAULT_NAMES = {
    NONFINITE: "non-finite input",
    NEGATIVE_SPEED: "negative speed",
    NEGATIVE_PRESSURE: "negative pressure",
    ABSURD_PRESSURE: "absurd pressure",
    BAD_MASS: "implausible mass",
    STUCK_WHEEL: "wheel speed stuck at zero",
    ABSURD_SPEED: "absurd speed",
}
# Per-wheel zips run over four-wheel lists without strict= (pyproject.toml's per-file-ignores says why).
WHEELS = ("fl", "fr", "rl", "rr")
MAX_QUEUED_MESSAGES = 100  # messages an estimator keeps between two pops (the FMU logs them per step)


def describe_faults(code: int) -> str:
    """Human-readable list of the faults in ``code`` (``"none"`` for 0)."""
    names = [name for bit, name in FAULT_NAMES.items() if code & bit]
    return ", ".join(names) if names else "none"


def fault_message(t: float, code: int, problems: list[str], buffer_length: int) -> tuple[str, str]:
    """The ``(level, text)`` message an estimator queues when its fault code changes to ``code`` at
    ``t`` [s]: a warning naming the faults and values, or "info" when the inputs are plausible again
    (estimates resume after ``buffer_length`` clean samples)."""
    if code:
        return "warning", (
            f"t = {t:.6g} s: implausible input ({describe_faults(code)}: {'; '.join(problems)}); "
            "affected wheels hold their estimate and are flagged not valid"
        )
    return (
        "info",
        f"t = {t:.6g} s: inputs plausible again; estimates resume after {buffer_length} clean samples",
    )


@dataclass(frozen=True)
class InputLimits:
    """Plausibility limits of the raw inputs (units in the field comments)."""

    wheel_radius: float = PAPER_CAR["wheel_radius"]  # m, converts omega to a circumferential speed
    speed_tolerance: float = 0.5  # m/s, noise allowance below zero for vx and omega*R
    speed_max: float = 100.0  # m/s
    pressure_tolerance: float = 2.0  # bar, noise allowance below zero
    pressure_max: float = 300.0  # bar
    mass_max: float = 40000.0  # kg
    stuck_speed: float = 3.0  # m/s, vx above which a wheel at zero speed is suspicious
    stuck_omega: float = 1e-3  # rad/s, |omega| at or below this counts as zero
    stuck_time: float = 0.2  # s, how long the suspicion must last before the wheel is flagged
    brake_pressure_threshold: float = 2.0  # bar, a wheel below this is not braked (cannot lock)
    initial_mass: float = 2150.0  # kg, "last good" mass until a plausible one arrives

    def __post_init__(self) -> None:
        for name in ("wheel_radius", "speed_max", "pressure_max", "mass_max", "initial_mass"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")


@dataclass(slots=True)
class CheckedSample:
    """One sanitised input sample and what was wrong with the raw one."""

    vx: float
    omega: list[float]
    pressure: list[float]
    mass: float
    wheel_ok: list[bool]
    fault_code: int
    problems: list[str]


class InputGuard:
    """Stateful plausibility check of the raw inputs; its state is the last accepted values."""

    STATE_FIELDS = ("last_vx", "last_omega", "last_pressure", "last_mass", "suspect_since", "stuck")

    def __init__(self, limits: InputLimits | None = None) -> None:
        self.limits = limits or InputLimits()
        self.last_vx = 0.0
        self.last_omega = [0.0] * 4
        self.last_pressure = [0.0] * 4
        self.last_mass = float(self.limits.initial_mass)
        # Per wheel: time since which the stuck-at-zero condition holds (NaN: it does not).
        self.suspect_since = [math.nan] * 4
        self.stuck = [False] * 4
        lim = self.limits
        # The bounds of _plausible; its chained comparisons reject NaN, but not an infinity when a
        # maximum is infinite, so then every sample takes the per-signal checks.
        self._speed_bounds = (-lim.speed_tolerance, lim.speed_max)  # m/s
        self._pressure_bounds = (-lim.pressure_tolerance, lim.pressure_max)  # bar
        self._all_maxima_finite = all(
            math.isfinite(v) for v in (lim.speed_max, lim.pressure_max, lim.mass_max, lim.wheel_radius)
        )

    def get_state(self) -> dict:
        return snapshot(self, self.STATE_FIELDS)

    def set_state(self, data: dict) -> None:
        restore(self, self.STATE_FIELDS, data)

    def check(
        self, t: float, vx: float, omega: list[float], pressure: list[float], mass: float
    ) -> CheckedSample:
        """Check one raw sample taken at time ``t`` [s]; vx [m/s], omega [rad/s], pressure [bar], mass [kg]."""
        if self._all_maxima_finite and self._plausible(vx, omega, pressure, mass):
            return self._accept(vx, omega, pressure, mass)
        return self._check_each(t, vx, omega, pressure, mass)

    def _plausible(self, vx: float, omega: list[float], pressure: list[float], mass: float) -> bool:
        """True if :meth:`_check_each` would accept every value with no fault and leave no wheel
        stuck or suspected of it: the common case, judged in one pass without the per-signal calls.
        The same comparisons as :func:`_range_fault` (a NaN fails them); an infinity fails them too
        because the maxima are finite (checked by the caller)."""
        low, high = self._speed_bounds
        lim = self.limits
        if not (low <= vx <= high and 0.0 < mass <= lim.mass_max):
            return False
        radius, zero = lim.wheel_radius, lim.stuck_omega
        for w in omega:
            if not (low <= w * radius <= high and abs(w) > zero):
                return self._at_rest_plausible(vx, omega, pressure)
        return self._pressures_plausible(pressure)

    def _at_rest_plausible(self, vx: float, omega: list[float], pressure: list[float]) -> bool:
        """:meth:`_plausible` once a wheel speed is out of range or at zero: the speeds in range, and
        each wheel at zero speed neither stuck nor becoming suspect of it (the car slower than
        ``stuck_speed`` or the wheel braked), as at a standstill."""
        lim = self.limits
        low, high = self._speed_bounds
        radius, zero = lim.wheel_radius, lim.stuck_omega
        slow = vx <= lim.stuck_speed
        for w, p, stuck in zip(omega, pressure, self.stuck):
            if not low <= w * radius <= high:
                return False
            if not abs(w) > zero and (stuck or not (slow or p >= lim.brake_pressure_threshold)):
                return False
        return self._pressures_plausible(pressure)

    def _pressures_plausible(self, pressure: list[float]) -> bool:
        low, high = self._pressure_bounds
        for p in pressure:
            if not low <= p <= high:
                return False
        return True

    def _accept(self, vx: float, omega: list[float], pressure: list[float], mass: float) -> CheckedSample:
        """The sample :meth:`_check_each` gives for a :meth:`_plausible` one: every value accepted, no
        wheel stuck or suspected of it, no fault."""
        omega, pressure = list(omega), list(pressure)
        # The sample and the last accepted values share these lists: nothing modifies either in place
        # (_check_each gives the last values new lists first).
        self.last_vx, self.last_mass, self.last_omega, self.last_pressure = vx, mass, omega, pressure
        self.suspect_since = [math.nan] * 4
        self.stuck = [False] * 4
        return CheckedSample(vx, omega, pressure, mass, [True] * 4, 0, [])

    def _check_each(
        self, t: float, vx: float, omega: list[float], pressure: list[float], mass: float
    ) -> CheckedSample:
        """:meth:`check` signal by signal, with the faults' bits and wording."""
        self.last_omega, self.last_pressure = list(self.last_omega), list(self.last_pressure)
        problems: list[str] = []
        vx, code = self._vehicle_speed(vx, problems)
        mass, mass_code = self._mass(mass, problems)
        vehicle_ok = not (code or mass_code)
        code |= mass_code
        omega_out = [0.0] * 4
        pressure_out = [0.0] * 4
        wheel_ok = [vehicle_ok] * 4
        for i in range(4):
            w, wheel_code = self._wheel_speed(i, omega[i], problems)
            p, pressure_code = self._pressure(i, pressure[i], problems)
            if self._stuck(i, t, vx, w, p, wheel_code == 0 and vehicle_ok):
                wheel_code |= STUCK_WHEEL
                problems.append(f"omega_{WHEELS[i]} stuck at zero at vx = {vx:g} m/s")
            if wheel_code or pressure_code:
                wheel_ok[i] = False
                code |= wheel_code | pressure_code
            omega_out[i] = w
            pressure_out[i] = p
        return CheckedSample(vx, omega_out, pressure_out, mass, wheel_ok, code, problems)

    def _vehicle_speed(self, vx: float, problems: list[str]) -> tuple[float, int]:
        """(vx to use [m/s], fault bits): a rejected vx is replaced by the last accepted one."""
        lim = self.limits
        code = _range_fault(vx, 1.0, -lim.speed_tolerance, lim.speed_max, NEGATIVE_SPEED, ABSURD_SPEED)
        if not code:
            self.last_vx = vx
            return vx, 0
        problems.append(f"vx = {vx}" if code == NONFINITE else f"vx = {vx:g} m/s")
        return self.last_vx, code

    def _mass(self, mass: float, problems: list[str]) -> tuple[float, int]:
        """(mass to use [kg], fault bits): a rejected mass is replaced by the last accepted one."""
        if math.isfinite(mass) and 0.0 < mass <= self.limits.mass_max:
            self.last_mass = mass
            return mass, 0
        problems.append(f"mass = {mass:g} kg")
        return self.last_mass, BAD_MASS | (0 if math.isfinite(mass) else NONFINITE)

    def _wheel_speed(self, i: int, omega: float, problems: list[str]) -> tuple[float, int]:
        """(omega to use [rad/s], fault bits) of wheel ``i``, judged by its circumferential speed."""
        lim = self.limits
        code = _range_fault(
            omega, lim.wheel_radius, -lim.speed_tolerance, lim.speed_max, NEGATIVE_SPEED, ABSURD_SPEED
        )
        if not code:
            self.last_omega[i] = omega
            return omega, 0
        problems.append(f"omega_{WHEELS[i]} = {omega:g} rad/s")
        return self.last_omega[i], code

    def _pressure(self, i: int, pressure: float, problems: list[str]) -> tuple[float, int]:
        """(brake pressure to use [bar], fault bits) of wheel ``i``."""
        lim = self.limits
        code = _range_fault(
            pressure, 1.0, -lim.pressure_tolerance, lim.pressure_max, NEGATIVE_PRESSURE, ABSURD_PRESSURE
        )
        if not code:
            self.last_pressure[i] = pressure
            return pressure, 0
        problems.append(f"p_{WHEELS[i]} = {pressure:g} bar")
        return self.last_pressure[i], code

    def _stuck(self, i: int, t: float, vx: float, omega: float, pressure: float, trusted: bool) -> bool:
        lim = self.limits
        at_zero = abs(omega) <= lim.stuck_omega
        if self.stuck[i]:
            self.stuck[i] = at_zero
            return at_zero
        if trusted and at_zero and vx > lim.stuck_speed and pressure < lim.brake_pressure_threshold:
            if math.isnan(self.suspect_since[i]):
                self.suspect_since[i] = t
            if t - self.suspect_since[i] >= lim.stuck_time:
                self.stuck[i] = True
                self.suspect_since[i] = math.nan
                return True
        else:
            self.suspect_since[i] = math.nan
        return False


def _range_fault(value: float, scale: float, low: float, high: float, low_code: int, high_code: int) -> int:
    """The fault bit of ``value``: NONFINITE, ``low_code`` if ``value * scale < low``, ``high_code``
    if it is above ``high``, else 0."""
    if not math.isfinite(value):
        return NONFINITE
    if value * scale < low:
        return low_code
    if value * scale > high:
        return high_code
    return 0
