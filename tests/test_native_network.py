"""The native estimator's network.c on its own: its tanh against libm's over the whole double range
(the 1e-10 relative bound proven in network.c), the float build's tanh, and the vector builds: the
AVX2 clone (chosen at load time on this x86-64) and the SSE2 baseline give bit-identical networks."""

from __future__ import annotations

import ctypes
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO_ROOT

from roadmu.fmi.c_fmu import CFLAGS

DRIVER = REPO_ROOT / "tests" / "native_network_driver.c"
TANH_BOUND = 1e-10  # network.c: |network_tanh(x) - tanh(x)| <= 1e-10 |tanh(x)| for every double x
TANH_BOUND_FLOAT = 4e-7  # the float build: a few float roundings (2^-24 = 6e-8 each)
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def _compile(fmu: Path, work: Path, flags: tuple[str, ...]) -> ctypes.CDLL:
    sources = work / "sources"
    if not sources.exists():
        with zipfile.ZipFile(fmu) as archive:
            for name in archive.namelist():
                if name.startswith("sources/"):
                    archive.extract(name, work)
    library = work / f"network{'_'.join(f.strip('-') for f in flags)}.so"
    command = [
        "gcc",
        *CFLAGS,
        *flags,
        f"-I{sources}",
        str(DRIVER),
        str(sources / "network.c"),
        "-o",
        str(library),
        "-lm",
    ]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    lib = ctypes.CDLL(str(library))
    lib.tanh_many.argtypes = [_DOUBLE_P, _DOUBLE_P, _DOUBLE_P, ctypes.c_long]
    lib.network_many.argtypes = [ctypes.c_int, _DOUBLE_P, _DOUBLE_P, ctypes.c_long]
    return lib


@pytest.fixture(scope="module")
def builds(fmu_dir, tmp_path_factory):
    """The driver compiled with network.c of the built FMU: double, float and the baseline ISA."""
    work = tmp_path_factory.mktemp("network")
    fmu = fmu_dir / "FrictionEstimatorNative.fmu"
    variants = {"double": (), "float": ("-DESTIMATOR_FLOAT32",), "baseline": ("-DESTIMATOR_BASELINE_ISA",)}
    return {name: _compile(fmu, work, flags) for name, flags in variants.items()}


def _tanh(lib: ctypes.CDLL, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.ascontiguousarray(x, dtype=float)
    approx, reference = np.empty_like(x), np.empty_like(x)
    lib.tanh_many(*(a.ctypes.data_as(_DOUBLE_P) for a in (x, approx, reference)), len(x))
    return approx, reference


def _dense_points(rng: np.random.Generator) -> np.ndarray:
    """Uniform over [-25, 25], log-uniform from 1e-300 to 1e300 (both signs), and the seams of the
    range reduction: |x| = (j + 1/2) ln 2 / 2 (where k steps) and the clamp at 20, to +-1e-12."""
    uniform = rng.uniform(-25.0, 25.0, 2_000_000)
    logarithmic = 10.0 ** rng.uniform(-300.0, 300.0, 1_000_000) * rng.choice([-1.0, 1.0], 1_000_000)
    seams = np.append((np.arange(60) + 0.5) * np.log(2.0) / 2.0, 20.0)
    near = (seams[:, None] * (1.0 + np.linspace(-1e-12, 1e-12, 401))).ravel()
    tiny = np.array([5e-324, 1e-310, 2.2250738585072014e-308, 1e-200, 1e-20, 1e-9])
    return np.concatenate([uniform, logarithmic, near, -near, tiny, -tiny])


def _relative_errors(approx: np.ndarray, reference: np.ndarray) -> np.ndarray:
    return np.abs(approx - reference) / np.abs(reference)


def test_tanh_is_within_its_proven_bound_of_libm_everywhere(builds):
    x = _dense_points(np.random.default_rng(13))
    approx, reference = _tanh(builds["double"], x)
    errors = _relative_errors(approx, reference)
    worst = int(np.argmax(errors))
    assert errors[worst] <= TANH_BOUND, f"tanh({x[worst]!r}): relative error {errors[worst]:.3g}"
    assert np.abs(approx - reference).max() <= TANH_BOUND  # so absolute too (|tanh| <= 1)
    # The bound is not loose by orders of magnitude: the polynomial's truncation shows near the seams.
    assert errors.max() > 1e-12
    assert np.array_equal(np.sign(approx), np.sign(x))


def test_tanh_special_values(builds):
    x = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 20.0, -20.0, 1e300])
    approx, _ = _tanh(builds["double"], x)
    assert approx[0] == 0.0 and not np.signbit(approx[0])
    assert approx[1] == 0.0 and np.signbit(approx[1])
    assert list(approx[2:4]) == [1.0, -1.0] and np.isnan(approx[4])
    assert list(approx[5:]) == [1.0, -1.0, 1.0]


def test_float_tanh_is_within_a_few_float_roundings(builds):
    x = np.clip(_dense_points(np.random.default_rng(14)), -3e38, 3e38).astype(np.float32).astype(float)
    x = x[np.isfinite(x) & (np.abs(x) >= np.finfo(np.float32).tiny)]  # float normals
    approx, reference = _tanh(builds["float"], x)
    errors = _relative_errors(approx, reference)
    worst = int(np.argmax(errors))
    assert errors[worst] <= TANH_BOUND_FLOAT, f"tanhf({x[worst]!r}): relative error {errors[worst]:.3g}"


def _network(lib: ctypes.CDLL, input_set: int, features: np.ndarray) -> np.ndarray:
    features = np.ascontiguousarray(features, dtype=float)
    mu = np.empty(features.shape[:2])
    assert (
        lib.network_many(
            input_set, features.ctypes.data_as(_DOUBLE_P), mu.ctypes.data_as(_DOUBLE_P), len(features)
        )
        == 0
    )
    return mu


def _random_features(rng: np.random.Generator, n: int, width: int) -> np.ndarray:
    """[n, 4, width] features spread over and beyond the trained range (features.py units)."""
    scale = np.array([40.0, 15.0, 1.0, 3000.0, 200.0, 2000.0])[:width]
    scale = np.pad(scale, (0, width - len(scale)), constant_values=1.0)
    return rng.uniform(-0.5, 1.5, (n, 4, width)) * scale


def test_the_vector_builds_give_bit_identical_networks(builds):
    lib = builds["double"]
    width = lib.feature_count()
    features = _random_features(np.random.default_rng(15), 20_000, width)
    for input_set in (4, 5, 6, 7):
        assert np.array_equal(
            _network(lib, input_set, features), _network(builds["baseline"], input_set, features)
        )


def test_the_network_matches_numpy_with_libm_tanh(builds):
    # The Python estimator's network (np.tanh) on the same features: the tanh's 1e-10 shows only as
    # differences far below the FMU parity tolerance.
    from roadmu.estimator.network import Network, weights_path

    lib = builds["double"]
    features = _random_features(np.random.default_rng(16), 5_000, lib.feature_count())
    for input_set in (4, 5, 6, 7):
        network = Network.load(weights_path(input_set))
        python = network(features[..., : network.feature_max.size])
        assert np.abs(_network(lib, input_set, features) - python).max() <= 1e-9


@pytest.fixture(scope="module")
def catalogue(vehicle_fmu):
    from roadmu.bench.trace import catalogue_trace

    return catalogue_trace(vehicle_fmu, 1e-3)


def test_the_float32_build_stays_within_1e_4_of_the_float64_one_on_the_catalogue(fmu_dir, catalogue):
    from roadmu.bench.bare_step import VARIANTS, mu_hat_trace

    fmu = fmu_dir / "FrictionEstimatorNative.fmu"
    float64 = mu_hat_trace(fmu, catalogue, 1e-3, VARIANTS["float64"])
    float32 = mu_hat_trace(fmu, catalogue, 1e-3, VARIANTS["float32"])
    assert len(np.unique(float64)) > 1000  # the estimate moves: the comparison means something
    assert np.abs(float32 - float64).max() <= 1e-4


def test_the_step_allocates_nothing_and_has_a_static_stack_bound(fmu_dir, catalogue):
    from roadmu.bench.bare_step import VARIANTS, time_bare_steps
    from roadmu.bench.stack_usage import step_stack_use

    fmu = fmu_dir / "FrictionEstimatorNative.fmu"
    runs = time_bare_steps(fmu, catalogue[:20_000], 1e-3, rounds=1, repeats=1)
    assert {name: run.heap_calls for name, run in runs.items()} == {"float64": 0, "float32": 0}
    for flags in VARIANTS.values():
        use = step_stack_use(fmu, flags)
        # The whole step needs a few kB (network or logging path), not more.
        assert use.path[0] == "model_do_step" and 1000 < use.bytes < 8000
        assert "malloc" not in use.outside and "calloc" not in use.outside
