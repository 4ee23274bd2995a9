"""What ``roadmu evaluate`` writes for a reader: the Markdown report and its figures.

Modules, one concern each:

- :mod:`.markdown`      the report: our tables beside the paper's, the targets, the figures
- :mod:`.plots`         a braking run in the paper's figure layout (matplotlib, headless)
- :mod:`.transfer_plot` the foreign suite's outliers per run and estimator as a bar chart
"""

__all__ = ["markdown", "plots", "transfer_plot"]
