"""The paper-layout run figure: panels, axis labels with units, one line per wheel and the data they show."""

from __future__ import annotations

import numpy as np

from roadmu.estimator.inputs import WHEELS
from roadmu.report.plots import KMH_PER_MS, EstimateSet, estimates_from_result, plot_run, save_run_plot

RADIUS = 0.3  # m


def record() -> np.ndarray:
    time = np.linspace(0.0, 2.0, 201)
    names = ["vx", *(f"{p}_{w}" for p in ("omega", "p", "mu", "mu_hat") for w in WHEELS)]
    result = np.zeros(time.size, dtype=[("time", float)] + [(n, float) for n in names])
    result["time"] = time
    result["vx"] = 20.0 - 5.0 * time
    for i, w in enumerate(WHEELS):
        result[f"omega_{w}"] = (20.0 - 5.0 * time) * (1 - 0.01 * (i + 1)) / RADIUS
        result[f"p_{w}"] = 10.0 * (i + 1) * time
        result[f"mu_{w}"] = 0.9
        result[f"mu_hat_{w}"] = 0.8 + 0.01 * i
    return result


def test_panels_labels_and_one_line_per_wheel_with_its_data():
    result = record()
    sets = estimates_from_result(result, label="6-input")
    fig = plot_run(result, sets, title="a run", wheel_radius=RADIUS)
    speed, pressure, mu = fig.axes
    assert speed.get_ylabel() == "speed [km/h]"
    assert pressure.get_ylabel() == "pressure [bar]"
    assert mu.get_ylabel() == r"$\mu$ [1]" and mu.get_xlabel() == "time [s]"
    assert mu.get_title(loc="left") == "6-input"
    # Speed panel: vx and the four circumferential wheel speeds, in km/h.
    lines = speed.get_lines()
    assert len(lines) == 5
    np.testing.assert_allclose(lines[0].get_ydata(), result["vx"] * KMH_PER_MS)
    for line, w in zip(lines[1:], WHEELS, strict=True):
        np.testing.assert_allclose(line.get_ydata(), result[f"omega_{w}"] * RADIUS * KMH_PER_MS)
    # Pressure panel: one line per wheel in bar.
    for line, w in zip(pressure.get_lines(), WHEELS, strict=True):
        np.testing.assert_allclose(line.get_ydata(), result[f"p_{w}"])
    assert len(pressure.get_lines()) == 4
    # Friction panel: per wheel the true mu and its estimate.
    mu_lines = mu.get_lines()
    assert len(mu_lines) == 8
    for k, w in enumerate(WHEELS):
        np.testing.assert_allclose(mu_lines[2 * k].get_ydata(), result[f"mu_{w}"])
        np.testing.assert_allclose(mu_lines[2 * k + 1].get_ydata(), result[f"mu_hat_{w}"])
        assert mu_lines[2 * k].get_color() == mu_lines[2 * k + 1].get_color()


def test_one_friction_panel_per_estimate_set_and_truth_alone_without_one(tmp_path):
    result = record()
    sets = [
        EstimateSet(f"{n}-input", result["time"], {w: result[f"mu_hat_{w}"] for w in WHEELS})
        for n in (4, 5, 6)
    ]
    assert len(plot_run(result, sets, wheel_radius=RADIUS).axes) == 5
    alone = plot_run(result, wheel_radius=RADIUS)
    assert len(alone.axes) == 3 and len(alone.axes[2].get_lines()) == 4
    assert alone.axes[2].get_title(loc="left") == "road friction"
    path = save_run_plot(result, tmp_path / "sub" / "run.png", sets, wheel_radius=RADIUS)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_estimate_set_when_a_wheel_column_is_missing():
    result = record()
    names = [n for n in result.dtype.names if n != "mu_hat_rr"]
    assert estimates_from_result(result[names]) == []
