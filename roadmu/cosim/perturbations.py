"""Sensor and calibration errors applied in the connection between the vehicle and an estimator.

A ``Perturbation`` changes what one downstream FMU (the friction estimator) reads from the bus, not
what the vehicle does: ``roadmu.cosim.CoSimulation.run(input_hooks={instance: perturbation})`` calls
it on that instance's Real inputs at every communication point, after the bus values are copied into
the instance's input buffer and before they are set. Any co-simulation can use it: it sees only
input names (the vehicle's measured outputs: ``vx``, ``omega_<wheel>``, ``p_<wheel>``, ``mass``)
and the time, and inputs it does not know pass unchanged.

What each field means (the paper is silent on all of them; the choices are recorded here):

- ``mass_error`` [1]: the mass estimate the estimator reads is the vehicle's ``mass`` output times
  (1 + mass_error).
- ``radius_error`` [1] per wheel (fl, fr, rl, rr): the estimator's rolling radius is (1 + e) times
  the wheel's actual one (a worn tyre: e > 0). The estimator only ever uses omega * R, so this is
  applied as the wheel speed it reads times (1 + e), with its ``wheel_radius`` parameter unchanged.
- ``pressure_gain_error`` [1] and ``pressure_offset`` [bar]: every wheel pressure reads
  p * (1 + gain_error) + offset (a miscalibrated sensor; the offset also shows at zero pressure).
- ``noise_scale`` [1, >= 1]: the standard deviation of the sensor noise on vx, the wheel speeds and
  the pressures is ``noise_scale`` times the vehicle's own (``base_noise``: its noise_vx [m/s],
  noise_omega [rad/s], noise_p [bar] parameters). The vehicle's noise is white per communication
  step, so independent Gaussian noise of sqrt(scale^2 - 1) times that standard deviation is added;
  a scale below 1 cannot be made by adding noise and is refused.
- ``dropout_rate`` [1]: wheel speeds arrive as frames every ``frame_period`` [s] (a CAN message
  cycle; 10 ms, the estimator's sample period); each wheel's frame is lost with this probability,
  and a lost frame leaves the previous frame's value in place (the receiver holds the last message).
  With dropouts on, wheel speeds are held over each frame, which on the estimator's 10 ms grid is
  what it reads anyway.

Noise and dropouts draw from generators seeded by ``seed``; the draws restart at every ``bind``
(every run), so a run is reproducible and two estimators given the same perturbation see the same
perturbed signals.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace

import numpy as np

from roadmu.estimator.inputs import WHEELS

# Vehicle noise parameter [its unit] -> the inputs it is the standard deviation of.
NOISE_PARAMETERS = {
    "noise_vx": ("vx",),
    "noise_omega": tuple(f"omega_{w}" for w in WHEELS),
    "noise_p": tuple(f"p_{w}" for w in WHEELS),
}
# Sweep-level names of the scalar fields, with their units (the per-wheel radius error is
# addressed as radius_error (all four wheels) or radius_error_<wheel>).
UNITS = {
    "mass_error": "1",
    "radius_error": "1",
    **{f"radius_error_{w}": "1" for w in WHEELS},
    "noise_scale": "1",
    "pressure_offset": "bar",
    "pressure_gain_error": "1",
    "dropout_rate": "1",
    "frame_period": "s",
    "seed": "1",
}

InputHook = Callable[[float, np.ndarray], None]


class PerturbationError(ValueError):
    """A perturbation value is out of its range; the message names the field."""


@dataclass(frozen=True)
class Perturbation:
    """Errors between the vehicle's measured outputs and an estimator's inputs (module doc)."""

    mass_error: float = 0.0
    radius_error: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    noise_scale: float = 1.0
    base_noise: Mapping[str, float] = field(default_factory=dict)
    pressure_offset: float = 0.0
    pressure_gain_error: float = 0.0
    dropout_rate: float = 0.0
    frame_period: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        if len(self.radius_error) != len(WHEELS):
            raise PerturbationError(
                f"radius_error needs one value per wheel {WHEELS}, got {self.radius_error}"
            )
        if self.noise_scale < 1.0:
            raise PerturbationError(
                f"noise_scale must be >= 1 (noise can only be added to the vehicle's), got {self.noise_scale}"
            )
        if not 0.0 <= self.dropout_rate < 1.0:
            raise PerturbationError(f"dropout_rate must be in [0, 1), got {self.dropout_rate}")
        if self.frame_period <= 0.0:
            raise PerturbationError(f"frame_period must be positive, got {self.frame_period} s")
        if self.mass_error <= -1.0 or min(self.radius_error) <= -1.0 or self.pressure_gain_error <= -1.0:
            raise PerturbationError("mass_error, radius_error and pressure_gain_error must be > -1")
        unknown = set(self.base_noise) - set(NOISE_PARAMETERS)
        if unknown:
            raise PerturbationError(f"base_noise knows {sorted(NOISE_PARAMETERS)}, got {sorted(unknown)}")

    @property
    def is_identity(self) -> bool:
        """True if the estimator reads exactly what the vehicle outputs."""
        neutral = Perturbation(base_noise=self.base_noise, frame_period=self.frame_period, seed=self.seed)
        return self == neutral

    def with_value(self, name: str, value: float) -> Perturbation:
        """A copy with the sweep-level field ``name`` (see ``UNITS``) set to ``value``."""
        if name == "radius_error":
            return replace(self, radius_error=(float(value),) * len(WHEELS))
        if name.startswith("radius_error_") and name[len("radius_error_") :] in WHEELS:
            errors = list(self.radius_error)
            errors[WHEELS.index(name[len("radius_error_") :])] = float(value)
            return replace(self, radius_error=tuple(errors))
        if name not in UNITS:
            raise PerturbationError(f"unknown perturbation {name!r}; known: {', '.join(UNITS)}")
        return replace(self, **{name: int(value) if name == "seed" else float(value)})

    def as_dict(self) -> dict:
        """Every field as plain data (for content keys and tables)."""
        data = {f.name: getattr(self, f.name) for f in fields(self)}
        data["radius_error"] = list(self.radius_error)
        data["base_noise"] = dict(sorted(self.base_noise.items()))
        return data

    def bind(self, names: Sequence[str]) -> InputHook | None:
        """The hook for an instance whose Real inputs are ``names`` (in buffer order), None if this
        perturbation changes nothing. Called by the co-simulation once per run."""
        if self.is_identity:
            return None
        return _Applied(self, list(names))


class _Applied:
    """A perturbation bound to one instance's input order: gains and offsets as vectors, the noise and
    dropout generators, and the held wheel-speed frames."""

    def __init__(self, perturbation: Perturbation, names: list[str]):
        p = perturbation
        index = {name: i for i, name in enumerate(names)}
        size = len(names)
        self.gain = np.ones(size)
        self.offset = np.zeros(size)
        self.sigma = np.zeros(size)
        for wheel, error in zip(WHEELS, p.radius_error, strict=True):
            if f"omega_{wheel}" in index:
                self.gain[index[f"omega_{wheel}"]] = 1.0 + error
            if f"p_{wheel}" in index:
                self.gain[index[f"p_{wheel}"]] = 1.0 + p.pressure_gain_error
                self.offset[index[f"p_{wheel}"]] = p.pressure_offset
        if "mass" in index:
            self.gain[index["mass"]] = 1.0 + p.mass_error
        extra = math.sqrt(p.noise_scale**2 - 1.0)
        for parameter, inputs in NOISE_PARAMETERS.items():
            for name in inputs:
                if name in index:
                    self.sigma[index[name]] = extra * float(p.base_noise.get(parameter, 0.0))
        self.noisy = bool(self.sigma.any())
        self.noise = np.random.default_rng([p.seed, 1])
        self.wheels = np.array([index[f"omega_{w}"] for w in WHEELS if f"omega_{w}" in index], dtype=np.intp)
        self.dropout_rate = p.dropout_rate if self.wheels.size else 0.0
        self.drops = np.random.default_rng([p.seed, 2])
        self.frame_period = p.frame_period
        self.frame = -1
        self.held = np.zeros(self.wheels.size)

    def __call__(self, time: float, values: np.ndarray) -> None:
        """Perturb ``values`` (the instance's Real inputs at ``time`` [s]) in place."""
        values *= self.gain
        values += self.offset
        if self.noisy:
            values += self.sigma * self.noise.standard_normal(values.size)
        if self.dropout_rate:
            # 1e-6 of a frame absorbs the rounding of t = k * step at frame starts.
            frame = math.floor(time / self.frame_period + 1e-6)
            if frame != self.frame:
                delivered = self.drops.random(self.wheels.size) >= self.dropout_rate
                if self.frame < 0:
                    delivered[:] = True  # the first frame always arrives: there is nothing to hold
                self.held[delivered] = values[self.wheels[delivered]]
                self.frame = frame
            values[self.wheels] = self.held
