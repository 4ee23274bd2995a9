"""Physics-informed features of input set 7: what the vehicle calibration makes computable.

Per wheel i, from the buffer means of the eq. 1-4 pre-processing (features.py), the vehicle mass m
[kg] and the calibration (calibration.py):

- **wheel force from the wheel-spin balance** ``I dw/dt = -Fx r - T_b`` (VehicleDynamics' wheel
  equation without rolling resistance): the road's braking force ``F_b = (g_axle P + I dw/dt) / r``
  [N], with ``g_axle`` the axle's brake gain [N.m/bar], P the mean pressure [bar] and dw/dt the mean
  wheel angular acceleration [rad/s2] (negative while the wheel slows down);
- **wheel load with the load transfer of the measured deceleration** ax = dVx [m/s2] (eq. 1):
  ``Fz_front = m (g (L - a) - ax h) / (2 L)`` and ``Fz_rear = m (g a + ax h) / (2 L)`` per wheel
  (L wheelbase, a CG to front axle, h CG height, quasi-static), floored at ``FZ_FLOOR_SHARE`` of the
  car's mean static wheel load so that an implausible calibration cannot divide by zero;

and the four features

- ``mu_used`` [1]    utilised friction ``F_b / Fz``: a lower bound of the road's peak mu, reaching
  it once the wheel saturates (ABS, a locking wheel);
- ``brake_norm`` [1] normalised brake force ``g_axle P / (r Fz)``: the friction the brake demands;
  ``mu_used - brake_norm`` is the wheel's own acceleration share, large while ABS releases it;
- ``slip_slope`` [1] the secant slope of the force-slip curve ``mu_used / max(slip, SLOPE_SLIP_FLOOR)``:
  high in the linear region, falling as the tyre nears its peak;
- ``slip_adapted`` [1] the wheel's mean slip minus its free-rolling slip (free_rolling.py): the slip
  the tyre's force makes, without the offset of an uncalibrated rolling radius. ``slip_slope`` uses it.

Each is clipped to +/- its ``*_MAX`` so one absurd sample cannot blow up the normalised input.
These choices are the project's (the paper uses none of them); the C twin (preprocessing.c) does the
same operations in the same order.
"""

from __future__ import annotations

# Per-wheel zips run over four-wheel lists without strict= (pyproject.toml's per-file-ignores says why).
GRAVITY = 9.80665  # m/s2
FZ_FLOOR_SHARE = 0.05  # floor of a wheel load, share of m g / 4
SLOPE_SLIP_FLOOR = 0.02  # 1, slip below which the secant slope uses this slip
MU_USED_MAX = 3.0  # 1, clip of mu_used and brake_norm
SLOPE_MAX = 50.0  # 1, clip of slip_slope
PHYSICS_FEATURE_NAMES = ("mu_used", "brake_norm", "slip_slope", "slip_adapted")
PHYSICS_FEATURE_UNITS = ("1", "1", "1", "1")


def _clip(value: float, limit: float) -> float:
    """min(limit, max(-limit, value)) as conditional expressions (cheaper than two builtin calls)."""
    value = value if value > -limit else -limit
    return value if value < limit else limit


def wheel_friction_features(
    params, mass: float, ax: float, pressure: list[float], domega: list[float], slip: list[float]
) -> list[tuple[float, float, float, float]]:
    """(mu_used, brake_norm, slip_slope, slip_adapted) of the four wheels (fl, fr, rl, rr).

    ``params``: an object with the calibration attributes (FeatureParams); mass [kg], ax [m/s2],
    pressure [bar], domega [rad/s2] are buffer means, ``slip`` [1] the adapted mean slips.
    """
    length, a, h = params.wheelbase, params.cg_to_front, params.cg_height
    radius, inertia = params.wheel_radius, params.wheel_inertia
    floor = FZ_FLOOR_SHARE * mass * GRAVITY / 4.0
    load_front = max(floor, mass * (GRAVITY * (length - a) - ax * h) / (2.0 * length))
    load_rear = max(floor, mass * (GRAVITY * a + ax * h) / (2.0 * length))
    gain_front, gain_rear = params.brake_gain_front, params.brake_gain_rear
    axles = (
        (gain_front, load_front),
        (gain_front, load_front),
        (gain_rear, load_rear),
        (gain_rear, load_rear),
    )
    result = []
    for (gain, load), p, dw, s in zip(axles, pressure, domega, slip):
        torque = gain * p  # N.m, the brake's
        mu_used = _clip((torque + inertia * dw) / radius / load, MU_USED_MAX)  # road force / load
        brake_norm = _clip(torque / radius / load, MU_USED_MAX)
        slope = _clip(mu_used / max(s, SLOPE_SLIP_FLOOR), SLOPE_MAX)
        result.append((mu_used, brake_norm, slope, s))
    return result
