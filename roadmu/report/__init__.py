"""What ``roadmu evaluate`` writes for a reader: the Markdown report and its figures.

Modules, one concern each:

- :mod:`.markdown`         the report: header, sections and method, written to a file
- :mod:`.tables`           the paper's Tables 3-7 beside ours, every estimator side by side
- :mod:`.targets`          roadmu's acceptance targets, each judged beside the paper's figure
- :mod:`.cells`            how a figure is written in a table cell; a Markdown table
- :mod:`.transfer_section` the section on vehicles not seen in training (the foreign suite)
- :mod:`.plots`            a braking run in the paper's figure layout (matplotlib, headless)
- :mod:`.transfer_plot`    the foreign suite's outliers per run and estimator as a bar chart
"""

__all__ = ["cells", "markdown", "plots", "tables", "targets", "transfer_plot", "transfer_section"]
