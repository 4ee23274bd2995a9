"""Synthetic vehicle signals for the estimator tests (numpy only: no vehicle FMU needed)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadmu.estimator.calibration import PAPER_CAR
from roadmu.estimator.inputs import WHEELS
from roadmu.estimator.physics import GRAVITY

INPUT_NAMES = ("vx", *(f"omega_{w}" for w in WHEELS), *(f"p_{w}" for w in WHEELS), "mass")
RADIUS = PAPER_CAR["wheel_radius"]  # m


@dataclass
class Trace:
    time: np.ndarray  # [T] s
    vx: np.ndarray  # [T] m/s
    omega: np.ndarray  # [T, 4] rad/s
    pressure: np.ndarray  # [T, 4] bar
    mass: np.ndarray  # [T] kg

    def row(self, k: int) -> tuple[float, float, list[float], list[float], float]:
        """(t, vx, omega, pressure, mass) of sample k as plain Python values."""
        return (
            float(self.time[k]),
            float(self.vx[k]),
            self.omega[k].tolist(),
            self.pressure[k].tolist(),
            float(self.mass[k]),
        )

    def structured(self, truth: float | None = None) -> np.ndarray:
        """fmpy-style structured array: a ``time`` column plus one column per input (and mu_* truth)."""
        names = list(INPUT_NAMES) + ([f"mu_{w}" for w in WHEELS] if truth is not None else [])
        array = np.zeros(len(self.time), dtype=[("time", float)] + [(n, float) for n in names])
        array["time"] = self.time
        array["vx"] = self.vx
        array["mass"] = self.mass
        for i, w in enumerate(WHEELS):
            array[f"omega_{w}"] = self.omega[:, i]
            array[f"p_{w}"] = self.pressure[:, i]
            if truth is not None:
                array[f"mu_{w}"] = truth
        return array

    def save(self, path: Path) -> Path:
        np.save(path, self.structured())
        return path


def braking(
    step: float = 1e-3,
    duration: float = 6.0,
    v_start: float = 20.0,
    t_brake: float = 1.0,
    decel: float = 6.0,
    slip: float = 0.05,
    pressure_rate: float = 1000.0,
    pressure_max: float = 60.0,
    mass: float = 2150.0,
) -> Trace:
    """Cruise at v_start [m/s], then from t_brake [s] decelerate at ``decel`` [m/s2] to a stop with a
    constant braking slip on all wheels while the pressure ramps at pressure_rate [bar/s] to pressure_max."""
    count = int(round(duration / step)) + 1
    time = np.arange(count) * step
    braking_time = np.clip(time - t_brake, 0.0, None)
    vx = np.maximum(v_start - decel * braking_time, 0.0)
    wheel_slip = np.where(time < t_brake, 0.0, slip)
    omega = np.repeat((vx * (1 - wheel_slip) / RADIUS)[:, None], 4, axis=1)
    pressure = np.repeat(np.minimum(braking_time * pressure_rate, pressure_max)[:, None], 4, axis=1)
    return Trace(time, vx, omega, pressure, np.full(count, mass))


def cycles(step: float = 1e-3) -> Trace:
    """Two brakings with an acceleration between: 20 m/s, brake at 1 s to 14 m/s, release, accelerate
    to 25 m/s, brake again at 5 s (release at 7 s)."""
    count = int(round(9.0 / step)) + 1
    time = np.arange(count) * step
    vx = np.empty(count)
    pressure = np.zeros(count)
    for k, t in enumerate(time):
        if t < 1.0:
            vx[k] = 20.0
        elif t < 2.0:
            vx[k] = 20.0 - 6.0 * (t - 1.0)
            pressure[k] = 40.0
        elif t < 5.0:
            vx[k] = 14.0 + 11.0 * (t - 2.0) / 3.0
        elif t < 7.0:
            vx[k] = 25.0 - 4.0 * (t - 5.0)
            pressure[k] = 30.0
        else:
            vx[k] = 17.0
    omega = np.repeat((vx * (1 - np.where(pressure > 0, 0.04, 0.0)) / RADIUS)[:, None], 4, axis=1)
    return Trace(time, vx, omega, np.repeat(pressure[:, None], 4, axis=1), np.full(count, 2150.0))


def in_process_estimates(trace: Trace, **params) -> tuple[np.ndarray, np.ndarray]:
    """mu_hat [T, 4] and mu_valid [T, 4] of the in-process estimator (shipped weights) after each row."""
    from roadmu.estimator.estimator import EstimatorParams, FrictionEstimator

    estimator = FrictionEstimator(EstimatorParams(**params))
    mu, valid = [], []
    for k in range(len(trace.time)):
        estimator.step(*trace.row(k))
        mu.append(estimator.mu_hat.copy())
        valid.append(estimator.valid.copy())
    return np.array(mu), np.array(valid)


def burckhardt_braking(
    c1: float,
    c2: float,
    c3: float,
    slip_end: float,
    step: float = 1e-3,
    v_start: float = 25.0,
    t_brake: float = 1.0,
    ramp_time: float = 2.0,
    duration: float = 5.0,
    mass: float = 1500.0,
    calibration: dict | None = None,
) -> Trace:
    """A braking that follows the road's Burckhardt curve ``mu(s) = c1 (1 - exp(-c2 s)) - c3 s``
    exactly: every wheel's slip ramps from 0 at ``t_brake`` [s] to ``slip_end`` over ``ramp_time`` [s]
    and holds; the car decelerates at ``mu g`` (equal slip, so the load transfer cancels in the
    sum), each wheel's pressure is what its spin balance ``I dw/dt = mu Fz r - k P`` needs with the
    load transfer of that deceleration. ``calibration``: the car (default: the paper's, by name)."""
    from roadmu.estimator.calibration import PAPER_CAR

    car = {**PAPER_CAR, **(calibration or {})}
    count = int(round(duration / step)) + 1
    time = np.arange(count) * step
    slip = slip_end * np.clip((time - t_brake) / ramp_time, 0.0, 1.0)
    mu = c1 * (1.0 - np.exp(-c2 * slip)) - c3 * slip
    decel = mu * GRAVITY
    vx = v_start - np.concatenate(([0.0], np.cumsum(0.5 * (decel[1:] + decel[:-1]) * step)))
    stop = vx <= 0.5
    vx = np.maximum(vx, 0.0)
    decel = np.where(stop, 0.0, decel)
    radius, length = car["wheel_radius"], car["wheelbase"]
    wheel_omega = vx * (1.0 - slip) / radius
    spin_rate = np.gradient(wheel_omega, step)
    transfer = decel * car["cg_height"] / length
    load_front = 0.5 * mass * (GRAVITY * (length - car["cg_to_front"]) / length + transfer)
    load_rear = 0.5 * mass * (GRAVITY * car["cg_to_front"] / length - transfer)
    pressure = np.empty((count, 4))
    for i, (load, gain) in enumerate(
        ((load_front, car["brake_gain_front"]),) * 2 + ((load_rear, car["brake_gain_rear"]),) * 2
    ):
        pressure[:, i] = (mu * load * radius - car["wheel_inertia"] * spin_rate) / gain
    pressure = np.where(stop[:, None], pressure[np.argmax(stop) - 1], np.maximum(pressure, 0.0))
    omega = np.repeat(wheel_omega[:, None], 4, axis=1)
    return Trace(time, vx, omega, pressure, np.full(count, mass))
