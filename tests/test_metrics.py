"""The scoring rules: the paper's bands, eq. 6 and time to band."""

from __future__ import annotations

import numpy as np
import pytest

from roadmu.evaluation.metrics import Score, correlation, in_band, surface_name, time_to_band


@pytest.mark.parametrize(
    "mu_hat, mu_true, expected",
    [
        (0.15, 0.1, True),
        (0.25, 0.1, False),  # ice: below 0.2
        (0.3, 0.35, True),
        (0.49, 0.35, True),
        (0.19, 0.35, False),
        (0.55, 0.35, False),  # snow 0.2..0.5
        (0.85, 0.9, True),
        (1.2, 0.9, True),
        (0.75, 0.9, False),  # asphalt: above 0.8
        (0.65, 0.6, True),
        (0.72, 0.6, False),
        (0.49, 0.6, False),  # elsewhere: +/- 0.1
    ],
)
def test_bands_follow_the_paper(mu_hat, mu_true, expected):
    assert bool(in_band(np.array([mu_hat]), np.array([mu_true]))[0]) is expected


def test_score_counts_outliers_and_mean_absolute_error():
    score = Score.of(np.array([0.9, 0.7, 0.85, 0.95]), np.full(4, 0.9))
    assert score.samples == 4
    assert score.outlier_share == pytest.approx(0.25)
    assert score.mae == pytest.approx((0 + 0.2 + 0.05 + 0.05) / 4)


def test_correlation_is_eq_6_and_undefined_for_a_constant_truth():
    rng = np.random.default_rng(1)
    x = rng.uniform(0.1, 0.9, 200)
    y = 0.5 * x + rng.normal(0, 0.05, 200)
    assert correlation(x, y) == pytest.approx(np.corrcoef(x, y)[0, 1], rel=1e-12)
    assert correlation(np.full(10, 0.9), rng.uniform(size=10)) is None


def test_time_to_band_is_the_last_entry_into_the_band():
    time = np.arange(0, 2, 0.01)
    estimate = np.where(time < 0.73, 0.5, 0.9)
    estimate[50] = 0.9  # an early visit that does not last
    assert time_to_band(time, estimate, np.full_like(time, 0.9), start=0.5) == pytest.approx(0.23)
    assert time_to_band(time, np.full_like(time, 0.5), np.full_like(time, 0.9), start=0.5) is None


def test_surface_names():
    assert [surface_name(m) for m in (0.1, 0.35, 0.9, 0.6)] == ["ice", "snow", "asphalt", "mu 0.60"]


# Every band edge, exactly on it (inclusive) and one step beyond it. The upper and lower edges of
# the "other" band are the true mu +/- 0.1 as floating-point sums, as the definition states them.
EPS = 1e-9
BAND_EDGES = [
    # (true mu, lower edge or None, upper edge or None)
    (0.1, None, 0.2),  # ice: below 0.2
    (0.2, 0.2, 0.5),  # a true 0.2 is snow
    (0.35, 0.2, 0.5),
    (0.5, 0.2, 0.5),  # a true 0.5 is still snow
    (0.6, 0.6 - 0.1, 0.6 + 0.1),  # between snow and asphalt: +/- 0.1
    (0.8, 0.8 - 0.1, 0.8 + 0.1),  # a true 0.8 is not yet asphalt
    (0.8 + EPS, 0.8, None),  # asphalt: above 0.8
    (0.9, 0.8, None),
]


@pytest.mark.parametrize("mu_true, lower, upper", BAND_EDGES)
def test_band_edges_are_inclusive_and_a_hair_beyond_is_out(mu_true, lower, upper):
    def inside(mu_hat: float) -> bool:
        return bool(in_band(np.array([mu_hat]), np.array([mu_true]))[0])

    if lower is not None:
        assert inside(lower) and not inside(lower - EPS)
    else:
        assert inside(-1.0)
    if upper is not None:
        assert inside(upper) and not inside(upper + EPS)
    else:
        assert inside(5.0)


@pytest.mark.parametrize(
    "mu, name",
    [
        (0.2 - EPS, "ice"),
        (0.2, "snow"),
        (0.5, "snow"),
        (0.5 + 1e-3, "mu 0.50"),
        (0.8, "mu 0.80"),
        (0.8 + EPS, "asphalt"),
    ],
)
def test_surface_names_at_the_class_edges(mu, name):
    assert surface_name(mu) == name


def test_time_to_band_to_the_sample_on_a_hand_made_series():
    time = np.round(np.arange(0, 1.0, 0.01), 10)
    truth = np.full(time.size, 0.35)  # snow: 0.2 .. 0.5
    estimate = np.full(time.size, 0.6)
    estimate[30:] = 0.5  # exactly on the upper edge from t = 0.30 s: in band
    estimate[12] = 0.3  # an early in-band sample that does not last
    estimate[47] = 0.5 + EPS  # one sample out at 0.47 s: the estimate settles at 0.48 s
    assert time_to_band(time, estimate, truth, start=0.1) == pytest.approx(0.38, abs=1e-12)
    assert time_to_band(time, estimate, truth, start=0.48) == pytest.approx(0.0, abs=1e-12)
    estimate[-1] = 0.1  # out at the last sample: it never settles
    assert time_to_band(time, estimate, truth, start=0.1) is None
    assert time_to_band(time, estimate, truth, start=2.0) is None  # no sample after the start
