"""The paper's Tables 3-7 as data (paper_results.toml), and which catalogue run stands for which figure."""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from roadmu.estimator.inputs import WHEELS

PAPER_RESULTS_PATH = Path(__file__).with_name("paper_results.toml")

# An outlier entry: one percentage, or percentages of named parts (high/low, left/right).
Outliers = float | dict[str, float]


@dataclass(frozen=True)
class PaperResults:
    """Outlier percentages (Tables 3-5), eq. 6 correlations [%] (Tables 6-7) and the time to band [s]."""

    outliers: dict[int, dict[int, Outliers]]  # figure -> input set -> percentage(s)
    outlier_tables: dict[int, int]  # figure -> table number
    correlation: dict[int, dict[str, float]]  # figure -> wheel -> percentage (6-input)
    correlation_tables: dict[int, int]
    time_to_band: tuple[float, float]  # s, the range the paper reports
    time_to_band_figures: tuple[int, ...]

    def outlier(self, figure: int | None, input_set: int) -> Outliers | None:
        """The paper's outlier percentage(s) of ``figure`` for ``input_set``; None if it gives none."""
        return self.outliers.get(figure, {}).get(input_set) if figure is not None else None


def _figure_number(key: str) -> int:
    match = re.fullmatch(r"fig(\d+)", key)
    if not match:
        raise ValueError(f"{PAPER_RESULTS_PATH.name}: section keys are figN, got {key!r}")
    return int(match.group(1))


def parse_paper_results(data: dict) -> PaperResults:
    """Check and convert the TOML data."""
    outliers, outlier_tables = {}, {}
    for key, entry in data["outliers"].items():
        figure = _figure_number(key)
        outlier_tables[figure] = int(entry["table"])
        outliers[figure] = {}
        for input_set in ("4", "5", "6"):
            if input_set in entry:
                value = entry[input_set]
                outliers[figure][int(input_set)] = (
                    {k: float(v) for k, v in value.items()} if isinstance(value, dict) else float(value)
                )
    correlation, correlation_tables = {}, {}
    for key, entry in data["correlation"].items():
        figure = _figure_number(key)
        correlation_tables[figure] = int(entry["table"])
        correlation[figure] = {w: float(entry[w]) for w in WHEELS}
    band = data["time_to_band"]
    return PaperResults(
        outliers=outliers,
        outlier_tables=outlier_tables,
        correlation=correlation,
        correlation_tables=correlation_tables,
        time_to_band=(float(band["min"]), float(band["max"])),
        time_to_band_figures=tuple(int(f) for f in band["figures"]),
    )


@cache
def load_paper_results(path: str | Path = PAPER_RESULTS_PATH) -> PaperResults:
    """The shipped transcription of the paper's tables."""
    with Path(path).open("rb") as stream:
        return parse_paper_results(tomllib.load(stream))


def figure_of(paper_reference: str) -> int | None:
    """The figure a catalogue scenario stands for, from its ``paper`` field ("Fig. 7; Tables 3, 6")."""
    match = re.search(r"Fig\.\s*(\d+)", paper_reference)
    return int(match.group(1)) if match else None
