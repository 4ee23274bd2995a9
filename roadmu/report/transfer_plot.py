"""The foreign suite's outliers per run and estimator as one bar chart (headless, matplotlib's Agg).

One row of bars per run of the scored part (grouped by vehicle, the run's tyre law in its label), one
bar per estimator: the paper's 6-input network, the default input set 7, the model-based reference
and the decel/g baseline where they were scored; the transfer target (10 % outliers on every run) as
a line. ``roadmu evaluate --suite foreign`` writes it beside foreign.md.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from roadmu.evaluation.transfer import DECEL_BASELINE, TARGET_EXTREME_EACH, TYRE_LABELS, TransferResult  # noqa: E402

PLOTTED = ("6-input", "7-input", "model-based", DECEL_BASELINE)  # estimator labels, in bar order
COLOURS = {
    "6-input": "tab:grey",
    "7-input": "tab:blue",
    "model-based": "tab:orange",
    DECEL_BASELINE: "tab:green",
}


def plot_transfer(result: TransferResult) -> Figure:
    """The outlier share [%] of every scored run per estimator, as horizontal bars."""
    labels = [label for label in PLOTTED if label in result.scores]
    # by vehicle; the sort is stable, so each vehicle's runs keep the suite's order
    names = sorted((s.name for s in result.evaluation.scenarios), key=result.suite.vehicle.__getitem__)
    fig, ax = plt.subplots(figsize=(9, 1.5 + 0.42 * len(names)))
    height = 0.8 / max(1, len(labels))
    rows = np.arange(len(names))
    for k, label in enumerate(labels):
        shares = [100 * result.scores[label][name].overall.outlier_share for name in names]
        offset = (k - (len(labels) - 1) / 2) * height
        ax.barh(rows + offset, shares, height, label=label, color=COLOURS[label])
    ax.axvline(100 * TARGET_EXTREME_EACH, color="k", ls="--", lw=1, label="target: 10 % on every run")
    tyres = [TYRE_LABELS.get(result.suite.tyre_model[name], "?") for name in names]
    ax.set_yticks(rows, [f"{name} ({tyre})" for name, tyre in zip(names, tyres, strict=True)], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel("outliers [%]: estimates outside the true road's band, four wheels pooled")
    ax.set_title("Vehicles not seen in training: outliers per run")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)  # right of the bars
    fig.tight_layout()
    return fig


def save_transfer_plot(result: TransferResult, path: str | Path) -> Path:
    """Plot the suite's outliers (see ``plot_transfer``) into a PNG at ``path`` and close the figure."""
    fig = plot_transfer(result)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
