"""How friction estimates are scored: the paper's bands, outliers, MAE, eq. 6 and time to band.

One definition for training validation, ``roadmu replay``, ``roadmu evaluate`` and the report.

Bands (the paper's road classes, section III): an estimate of a road whose true mu is
    below 0.2 (ice)             is in band when it is below 0.2;
    0.2 to 0.5 (snow)           is in band when it lies in 0.2..0.5;
    above 0.8 (asphalt)         is in band when it is above 0.8;
    anything else (0.5..0.8)    is in band when it is within +/- 0.1 of the true mu.
An outlier is an estimate outside its band (Tables 1, 3-5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadmu.estimator.road_class import BOUNDARIES

ICE_MAX, SNOW_MAX, ASPHALT_MIN = BOUNDARIES.tolist()  # the estimator's road classes are the paper's bands
OTHER_TOLERANCE = 0.1


def band_limits(mu_true: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper limits [1] of the band each true mu belongs to (inclusive)."""
    mu_true = np.asarray(mu_true, dtype=float)
    lower = np.where(
        mu_true < ICE_MAX,
        -np.inf,
        np.where(
            mu_true <= SNOW_MAX,
            ICE_MAX,
            np.where(mu_true > ASPHALT_MIN, ASPHALT_MIN, mu_true - OTHER_TOLERANCE),
        ),
    )
    upper = np.where(
        mu_true < ICE_MAX,
        ICE_MAX,
        np.where(
            mu_true <= SNOW_MAX, SNOW_MAX, np.where(mu_true > ASPHALT_MIN, np.inf, mu_true + OTHER_TOLERANCE)
        ),
    )
    return lower, upper


def in_band(mu_hat: np.ndarray, mu_true: np.ndarray) -> np.ndarray:
    """True where the estimate lies in the band of the true mu."""
    lower, upper = band_limits(mu_true)
    mu_hat = np.asarray(mu_hat, dtype=float)
    return (mu_hat >= lower) & (mu_hat <= upper)


def surface_name(mu: float) -> str:
    """The paper's road class of a true mu: ice, snow, asphalt, or 'mu 0.60' between them."""
    if mu < ICE_MAX:
        return "ice"
    if mu <= SNOW_MAX:
        return "snow"
    if mu > ASPHALT_MIN:
        return "asphalt"
    return f"mu {mu:.2f}"


def correlation(truth: np.ndarray, estimate: np.ndarray) -> float | None:
    """The paper's eq. 6 (Pearson's correlation coefficient); None where it is undefined, i.e. when
    either series is constant (a constant true mu has no correlation)."""
    x = np.asarray(truth, dtype=float)
    y = np.asarray(estimate, dtype=float)
    n = x.size
    if n < 2:
        return None
    sxx = n * np.sum(x * x) - np.sum(x) ** 2
    syy = n * np.sum(y * y) - np.sum(y) ** 2
    if sxx <= 1e-12 * max(1.0, n * np.sum(x * x)) or syy <= 1e-12 * max(1.0, n * np.sum(y * y)):
        return None
    return float((n * np.sum(x * y) - np.sum(x) * np.sum(y)) / np.sqrt(sxx * syy))


def time_to_band(time: np.ndarray, mu_hat: np.ndarray, mu_true: np.ndarray, start: float) -> float | None:
    """Seconds from ``start`` until the estimate enters its band and stays there to the end of the
    samples given; None if it never settles."""
    time = np.asarray(time, dtype=float)
    inside = in_band(mu_hat, mu_true)
    after = time >= start
    if not after.any():
        return None
    outside = np.flatnonzero(after & ~inside)
    if outside.size == 0:
        return float(time[after][0] - start)
    last_out = outside[-1]
    if last_out + 1 >= time.size:
        return None
    return float(time[last_out + 1] - start)


@dataclass(frozen=True)
class Score:
    """Scores of one series of estimates: samples, outlier share [1] and mean absolute error [1]."""

    samples: int
    outlier_share: float
    mae: float

    @classmethod
    def of(cls, mu_hat: np.ndarray, mu_true: np.ndarray) -> Score:
        mu_hat = np.asarray(mu_hat, dtype=float)
        mu_true = np.asarray(mu_true, dtype=float)
        if mu_hat.size == 0:
            return cls(0, float("nan"), float("nan"))
        return cls(
            int(mu_hat.size),
            float(np.mean(~in_band(mu_hat, mu_true))),
            float(np.mean(np.abs(mu_hat - mu_true))),
        )
