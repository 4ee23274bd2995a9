"""VehicleDynamics' tyre formulations (tyre_model 0 to 4 and the shape scales) and per-wheel
rolling-radius errors, against closed forms: the tyre law compiled on its own and called through
ctypes, and the built FMU."""

from __future__ import annotations

import ctypes
import subprocess

import numpy as np
import pytest
from vehicle_runs import GRAVITY, brake_run, failed_initialisation_messages, stopping_distance, uniform_road

from roadmu.estimator.calibration import PAPER_CAR
from roadmu.estimator.inputs import WHEELS
from roadmu.paths import REPO_ROOT

SOURCE = REPO_ROOT / "vehicle_fmus" / "VehicleDynamics"

SLIPS = np.concatenate([[0.0], np.geomspace(1e-5, 1.0, 4000)])  # dense where stiff curves peak


class TyreParams(ctypes.Structure):
    _fields_ = [
        ("model", ctypes.c_int),
        ("stiffness_scale", ctypes.c_double),
        ("shape_scale", ctypes.c_double),
    ]


class TyreCurve(ctypes.Structure):
    _fields_ = [("model", ctypes.c_int)] + [
        (name, ctypes.c_double) for name in ("peak", "stiffness", "shape", "curvature", "slope")
    ]


@pytest.fixture(scope="module")
def tyre_library(tmp_path_factory):
    library = tmp_path_factory.mktemp("tyre") / "tyre.so"
    command = [
        "gcc",
        "-std=c99",
        "-O2",
        "-fPIC",
        "-shared",
        "-Wall",
        "-Werror",
        str(SOURCE / "tyre.c"),
        "-o",
        str(library),
        "-lm",
    ]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    lib = ctypes.CDLL(str(library))
    lib.tyre_curve.restype = TyreCurve
    lib.tyre_curve.argtypes = [ctypes.POINTER(TyreParams), ctypes.c_double, ctypes.c_double]
    lib.tyre_force_ratio.restype = ctypes.c_double
    lib.tyre_force_ratio.argtypes = [ctypes.POINTER(TyreCurve), ctypes.c_double]
    return lib


def _curve(lib, model, mu, load=4000.0, stiffness=1.0, shape=1.0):
    return lib.tyre_curve(ctypes.byref(TyreParams(model, stiffness, shape)), mu, load)


def _ratios(lib, curve):
    return np.array([lib.tyre_force_ratio(ctypes.byref(curve), s) for s in SLIPS])


@pytest.mark.parametrize("model", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("mu", [0.05, 0.1, 0.35, 0.65, 0.9, 1.0])
@pytest.mark.parametrize("stiffness, shape", [(1.0, 1.0), (0.8, 0.92), (1.25, 1.08)])
def test_every_tyre_model_peaks_at_exactly_mu(tyre_library, model, mu, stiffness, shape):
    for load in (1500.0, 4000.0, 9000.0):
        ratios = _ratios(tyre_library, _curve(tyre_library, model, mu, load, stiffness, shape))
        assert ratios.max() == pytest.approx(mu, rel=2e-4), (model, mu, load)
        assert ratios.min() >= 0.0


def test_the_peak_scaled_magic_formula_has_the_same_slip_stiffness_on_every_road(tyre_library):
    slopes = [_curve(tyre_library, 1, mu).slope for mu in (0.1, 0.35, 0.9)]
    assert slopes == pytest.approx([10.0 * 1.9] * 3, rel=1e-12)  # B*C*D of dry tarmac
    # ... measured on the curve itself, not just its declared slope: F/Fz at a tiny slip
    small = 1e-5
    measured = [
        tyre_library.tyre_force_ratio(ctypes.byref(_curve(tyre_library, 1, mu)), small) / small
        for mu in (0.1, 0.9)
    ]
    assert measured[0] == pytest.approx(measured[1], rel=1e-3)
    # while the mu-shaped default is far softer on ice than on asphalt
    assert _curve(tyre_library, 0, 0.1).slope < 0.25 * _curve(tyre_library, 0, 0.9).slope


def test_the_default_tyre_is_the_tabulated_magic_formula(tyre_library):
    for mu, (b, c, e) in {
        0.1: (4.0, 2.0, 1.0),
        0.3: (5.0, 2.0, 1.0),
        0.82: (12.0, 2.3, 1.0),
        1.0: (10.0, 1.9, 0.97),
    }.items():
        curve = _curve(tyre_library, 0, mu)
        assert (curve.stiffness, curve.shape, curve.peak, curve.curvature) == (b, c, mu, e)
        assert tyre_library.tyre_force_ratio(ctypes.byref(curve), 0.2) == pytest.approx(
            mu * np.sin(c * np.arctan(b * 0.2 - e * (b * 0.2 - np.arctan(b * 0.2))))
        )


def test_burckhardt_is_softer_per_newton_under_more_load(tyre_library):
    light, heavy = (_curve(tyre_library, 2, 0.9, load) for load in (2000.0, 8000.0))
    # c2 falls like load^-0.3; the slope also carries the normalisation to the peak, so it falls less
    assert light.stiffness / heavy.stiffness == pytest.approx(4.0**0.3, rel=1e-9)
    assert 1.0 < light.slope / heavy.slope < 4.0**0.3
    # its dry-asphalt curve is Burckhardt's c1 (1 - exp(-c2 s)) - c3 s scaled to its own peak 1.17
    dry = _curve(tyre_library, 2, 1.17, 4000.0)
    s = 0.05
    expected = 1.2801 * (1 - np.exp(-23.99 * s)) - 0.52 * s
    assert tyre_library.tyre_force_ratio(ctypes.byref(dry), s) == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize("mu", [0.1, 0.35, 0.9])
def test_the_brush_model_is_its_closed_form(tyre_library, mu):
    load = 6000.0
    k = 20.0 * (load / 4000.0) ** -0.15  # the carcass' slip stiffness, the same on every road
    curve = _curve(tyre_library, 3, mu, load)
    assert curve.slope == pytest.approx(k, rel=1e-12)
    sliding = 3.0 * mu / k  # full sliding: z = k s / (3 mu) = 1
    for s in (0.1 * sliding, 0.5 * sliding, 0.9 * sliding):
        z = k * s / (3.0 * mu)
        assert tyre_library.tyre_force_ratio(ctypes.byref(curve), s) == pytest.approx(mu * (1 - (1 - z) ** 3))
    assert tyre_library.tyre_force_ratio(ctypes.byref(curve), sliding) == pytest.approx(mu, rel=1e-12)
    # the sliding fall: 15 % of the peak lost at a locked wheel, linear in between, held beyond
    assert tyre_library.tyre_force_ratio(ctypes.byref(curve), 1.0) == pytest.approx(0.85 * mu)
    halfway = (sliding + 1.0) / 2.0
    assert tyre_library.tyre_force_ratio(ctypes.byref(curve), halfway) == pytest.approx(0.925 * mu)
    # and a heavier load makes it softer per newton, as k ~ Fz^-0.15 says
    assert _curve(tyre_library, 3, mu, 2.0 * load).slope == pytest.approx(k * 2.0**-0.15, rel=1e-12)


def _tmsimple(mu, load, stiffness=1.0, shape=1.0):
    """TMsimple's closed form: slope k, B from the sliding ratio r, A = K B / k (tyre.c's constants)."""
    a = load / 4000.0
    k = stiffness * (18.0 - 3.0 * (a - 1.0))  # 18 at Fz_N, 15 at 2 Fz_N
    r = 1.0 - shape * (1.0 - (0.8 - 0.05 * (a - 1.0)))  # 0.8 at Fz_N, 0.75 at 2 Fz_N
    b = np.pi - np.arcsin(r)
    return k, r, b, mu * b / k


@pytest.mark.parametrize("mu", [0.1, 0.35, 0.6, 0.9])
@pytest.mark.parametrize(
    "load, stiffness, shape", [(4000.0, 1.0, 1.0), (8000.0, 1.0, 1.0), (2500.0, 0.8, 1.3)]
)
def test_tmsimple_is_its_closed_form(tyre_library, mu, load, stiffness, shape):
    k, r, b, a = _tmsimple(mu, load, stiffness, shape)
    curve = _curve(tyre_library, 4, mu, load, stiffness, shape)
    assert (curve.peak, curve.slope, curve.shape, curve.curvature) == pytest.approx((mu, k, b, a), rel=1e-12)
    force = lambda s: tyre_library.tyre_force_ratio(ctypes.byref(curve), s)  # noqa: E731
    for s in (0.001, 0.02, 0.1, 0.3, 1.0):
        assert force(s) == pytest.approx(mu * np.sin(b * (1.0 - np.exp(-s / a))), rel=1e-12)
    # slope at zero slip: k, the same on every road
    assert force(1e-7) / 1e-7 == pytest.approx(k, rel=1e-5)
    # the peak: exactly mu at s = -A ln(1 - pi / (2 B)), falling on either side
    peak = -a * np.log(1.0 - np.pi / (2.0 * b))
    assert force(peak) == pytest.approx(mu, rel=1e-12)
    assert force(0.9 * peak) < mu and force(1.1 * peak) < mu
    # sliding: the force falls towards r * mu
    assert force(60.0 * a) == pytest.approx(r * mu, rel=1e-9)


def test_tmsimple_keeps_its_slip_stiffness_on_every_road_and_softens_under_load(tyre_library):
    slopes = [_curve(tyre_library, 4, mu, 4000.0).slope for mu in (0.1, 0.35, 0.9)]
    assert slopes == pytest.approx([18.0] * 3, rel=1e-12)
    # the peak's slip grows in proportion to mu (A = mu B / k): on ice it lies at 1.5 %, on asphalt at 13.7 %
    ice, asphalt = (_curve(tyre_library, 4, mu) for mu in (0.1, 0.9))
    peaks = [-c.curvature * np.log(1.0 - np.pi / (2.0 * c.shape)) for c in (ice, asphalt)]
    assert peaks == pytest.approx([0.0152, 0.1368], abs=1e-4)
    # the degressive load rule: per newton softer under more load, linear in Fz / Fz_N (unlike the
    # power laws of Burckhardt's c2 and the brush's k)
    loads = np.array([2000.0, 4000.0, 6000.0, 8000.0])
    per_newton = np.array([_curve(tyre_library, 4, 0.9, load).slope for load in loads])
    assert per_newton == pytest.approx([19.5, 18.0, 16.5, 15.0], rel=1e-12)
    # and held beyond 3 Fz_N so the slope stays positive
    assert _curve(tyre_library, 4, 0.9, 40000.0).slope == pytest.approx(12.0, rel=1e-12)


def test_shape_scales_change_the_curve_and_one_leaves_it(tyre_library):
    nominal = _curve(tyre_library, 0, 0.65)
    assert _curve(tyre_library, 0, 0.65, stiffness=1.0, shape=1.0).slope == nominal.slope
    assert _curve(tyre_library, 0, 0.65, stiffness=1.2).slope == pytest.approx(1.2 * nominal.slope)
    assert _curve(tyre_library, 0, 0.65, shape=1.05).shape == pytest.approx(1.05 * nominal.shape)


@pytest.mark.parametrize("model", [1, 2, 3])
@pytest.mark.parametrize("mu", [0.9, 0.35, 0.1])
def test_abs_stops_near_the_friction_limit_with_every_tyre_model(vehicle_fmu, model, mu):
    v0 = 60 / 3.6
    stop_time = 1.0 + 1.5 * v0 / (mu * GRAVITY)
    result = brake_run(
        vehicle_fmu, v0=v0, stop_time=stop_time, step=0.01, tyre_model=model, **uniform_road(mu)
    )
    ideal = v0**2 / (2 * mu * GRAVITY)
    assert 0.98 * ideal < stopping_distance(result) < 1.2 * ideal


def test_a_radius_error_shifts_free_rolling_omega_r_by_exactly_that_share(vehicle_fmu):
    errors = {"fl": 0.02, "fr": -0.01, "rl": 0.0, "rr": 0.015}
    parameters = {f"radius_error_{w}": e for w, e in errors.items()}
    nominal = brake_run(vehicle_fmu, p_demand=0.0, v0=25.0, stop_time=1.0)
    shifted = brake_run(vehicle_fmu, p_demand=0.0, v0=25.0, stop_time=1.0, **parameters)
    radius = PAPER_CAR["wheel_radius"]
    for wheel, error in errors.items():
        # at the start exactly free rolling: omega * R * (1 + error) = vx
        assert shifted[f"omega_{wheel}"][0] * radius == pytest.approx(25.0 / (1 + error), rel=1e-12)
        # coasting: the same (rolling-resistance) slip on both cars, so omega*R/vx differs by that share
        ratio = (shifted[f"omega_{wheel}"] / shifted["vx_true"]) / (
            nominal[f"omega_{wheel}"] / nominal["vx_true"]
        )
        assert ratio == pytest.approx(np.full(ratio.shape, 1 / (1 + error)), rel=1e-5)
        # and the true slip is the same: the wheel really rolls on its own radius
        assert shifted[f"slip_{wheel}"][-1] == pytest.approx(nominal[f"slip_{wheel}"][-1], abs=1e-6)


def test_a_radius_error_leaves_the_stop_to_the_road(vehicle_fmu):
    plain = stopping_distance(brake_run(vehicle_fmu, v0=20.0, stop_time=8.0, **uniform_road(0.35)))
    errors = {f"radius_error_{w}": 0.02 for w in WHEELS}
    bigger = stopping_distance(brake_run(vehicle_fmu, v0=20.0, stop_time=8.0, **uniform_road(0.35), **errors))
    assert bigger == pytest.approx(plain, rel=0.03)


@pytest.mark.parametrize(
    "name, value, logged",
    [
        ("tyre_model", -1, "parameter tyre_model = -1"),
        ("tyre_model", 5, "parameter tyre_model = 5"),
        ("tyre_stiffness_scale", 0.0, "parameter tyre_stiffness_scale = "),
        ("radius_error_rr", -1.0, "parameter radius_error_rr = "),
    ],
)
def test_an_impossible_tyre_or_radius_parameter_fails_initialisation_naming_it(
    vehicle_fmu, tmp_path, name, value, logged
):
    messages = failed_initialisation_messages(vehicle_fmu, tmp_path, name, value)
    assert any(logged in m for m in messages), messages
