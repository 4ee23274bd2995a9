"""Figures of a braking run in the paper's layout (its Figs. 7-19), headless with matplotlib's Agg.

(a) vehicle speed vx and the wheel speeds omega * R [km/h]; (b) the four wheel brake pressures [bar];
then one friction panel per estimate set: the true road mu under each wheel (dashed) and that set's
per-wheel estimates. Figs. 7-11 show three estimate sets (4-, 5- and 6-input classifiers), Figs. 12-19
one; with no estimate set the last panel shows the true mu alone.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from roadmu.estimator.inputs import WHEELS
from roadmu.scenarios.catalogue import vehicle_default  # noqa: E402

WHEEL_COLOURS = {"fl": "tab:blue", "fr": "tab:orange", "rl": "tab:green", "rr": "tab:red"}
KMH_PER_MS = 3.6


@dataclass(frozen=True)
class EstimateSet:
    """Per-wheel friction estimates over time: ``mu_hat`` maps fl/fr/rl/rr to arrays [1] on ``time`` [s]."""

    label: str
    time: np.ndarray
    mu_hat: Mapping[str, np.ndarray]


def estimates_from_result(
    result: np.ndarray, label: str = "estimate", prefix: str = "mu_hat_"
) -> list[EstimateSet]:
    """The estimate set recorded in a co-simulation result (columns ``mu_hat_fl`` ...), if any."""
    names = result.dtype.names
    columns = {
        w: next((n for n in names if n == prefix + w or n.endswith("." + prefix + w)), None) for w in WHEELS
    }
    if not all(columns.values()):
        return []
    return [EstimateSet(label, result["time"], {w: result[c] for w, c in columns.items()})]


def _speed_panel(ax: Axes, result: np.ndarray, radius: float) -> None:
    """Vehicle speed and every wheel's circumferential speed omega * R [km/h]."""
    t = result["time"]
    ax.plot(t, result["vx"] * KMH_PER_MS, color="black", lw=1.5, label="$V_x$")
    for w in WHEELS:
        omega_r = result[f"omega_{w}"] * radius * KMH_PER_MS
        ax.plot(t, omega_r, color=WHEEL_COLOURS[w], lw=0.8, label=rf"$\omega_{{{w.upper()}}} R$")
    ax.set_ylabel("speed [km/h]")
    ax.legend(loc="best", ncol=5, fontsize="small")


def _pressure_panel(ax: Axes, result: np.ndarray) -> None:
    """Every wheel's brake pressure [bar]."""
    for w in WHEELS:
        ax.plot(
            result["time"], result[f"p_{w}"], color=WHEEL_COLOURS[w], lw=0.8, label=f"$P_{{{w.upper()}}}$"
        )
    ax.set_ylabel("pressure [bar]")
    ax.legend(loc="best", ncol=4, fontsize="small")


def _friction_panel(ax: Axes, result: np.ndarray, estimates: EstimateSet | None) -> None:
    """Every wheel's true road mu (dashed) and, if given, one estimator's estimates [1]."""
    for w in WHEELS:
        colour = WHEEL_COLOURS[w]
        ax.plot(
            result["time"],
            result[f"mu_{w}"],
            color=colour,
            lw=1.0,
            ls="--",
            label=rf"$\mu_{{{w.upper()}}}$ true",
        )
        if estimates is not None:
            ax.plot(
                estimates.time, estimates.mu_hat[w], color=colour, lw=0.9, label=rf"$\hat\mu_{{{w.upper()}}}$"
            )
    ax.set_ylabel(r"$\mu$ [1]")
    ax.set_ylim(0.0, 1.1)
    label = estimates.label if estimates is not None else "road friction"
    ax.set_title(label, fontsize="small", loc="left")
    ax.legend(loc="best", ncol=4, fontsize="x-small")


def plot_run(
    result: np.ndarray,
    estimate_sets: Sequence[EstimateSet] = (),
    title: str | None = None,
    wheel_radius: float | None = None,
) -> Figure:
    """A figure of one run: ``result`` is a co-simulation record (time, vx, omega_*, p_*, mu_*).

    ``wheel_radius`` [m] converts wheel speeds to circumferential speeds (default: the vehicle FMU's).
    """
    radius = float(vehicle_default("wheel_radius")) if wheel_radius is None else wheel_radius
    n_mu = max(1, len(estimate_sets))
    fig, axes = plt.subplots(2 + n_mu, 1, sharex=True, figsize=(8, 2.2 * (2 + n_mu)), squeeze=False)
    axes = axes[:, 0]
    _speed_panel(axes[0], result, radius)
    _pressure_panel(axes[1], result)
    sets: Sequence[EstimateSet | None] = estimate_sets or [None]
    for ax, estimates in zip(axes[2:], sets, strict=True):
        _friction_panel(ax, result, estimates)
    for letter, ax in zip("abcdefgh", axes, strict=False):
        ax.grid(True, alpha=0.3)
        ax.text(-0.09, 1.0, f"({letter})", transform=ax.transAxes, va="top", fontweight="bold")
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_run_plot(
    result: np.ndarray,
    path: str | Path,
    estimate_sets: Sequence[EstimateSet] = (),
    title: str | None = None,
    wheel_radius: float | None = None,
) -> Path:
    """Plot one run (see ``plot_run``) into a PNG at ``path`` and close the figure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = plot_run(result, estimate_sets, title=title, wheel_radius=wheel_radius)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
