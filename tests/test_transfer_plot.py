"""The foreign suite's bar chart (roadmu/report/transfer_plot.py): one bar per run and plotted estimator whose
length is that estimator's outlier share of the run, runs grouped by vehicle, and a PNG on disk."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib.pyplot as plt
import pytest

from roadmu.report.transfer_plot import PLOTTED, plot_transfer, save_transfer_plot

RUNS = {"van_1500_ice_30": "van_1500", "city_850_ice_30": "city_850", "van_1500_snow_50": "van_1500"}


def _result(labels: tuple[str, ...]) -> SimpleNamespace:
    share = {
        label: {name: 0.1 * (k + 1) + 0.01 * i for i, name in enumerate(RUNS)}
        for k, label in enumerate(labels)
    }
    scores = {
        label: {name: SimpleNamespace(overall=SimpleNamespace(outlier_share=v)) for name, v in runs.items()}
        for label, runs in share.items()
    }
    return SimpleNamespace(
        scores=scores,
        evaluation=SimpleNamespace(scenarios=[SimpleNamespace(name=name) for name in RUNS]),
        suite=SimpleNamespace(vehicle=RUNS, tyre_model=dict.fromkeys(RUNS, 2)),
    ), share


@pytest.mark.parametrize("labels", [PLOTTED, ("7-input", "decel/g", "4-input")])
def test_each_bar_is_its_runs_outlier_share(labels):
    result, share = _result(labels)
    fig = plot_transfer(result)
    ax = fig.axes[0]
    plotted = [label for label in PLOTTED if label in labels]  # the 4-input network is not drawn
    assert [c.get_label() for c in ax.containers] == plotted
    names = [t.get_text().split(" ")[0] for t in ax.get_yticklabels()]
    assert names == ["city_850_ice_30", "van_1500_ice_30", "van_1500_snow_50"]  # by vehicle, suite order
    for container in ax.containers:
        widths = [bar.get_width() for bar in container]
        assert widths == pytest.approx([100 * share[container.get_label()][name] for name in names])
    plt.close(fig)


def test_the_chart_is_saved_as_a_png(tmp_path):
    path = save_transfer_plot(_result(PLOTTED)[0], tmp_path / "figures" / "foreign_outliers.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
