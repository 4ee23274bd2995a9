"""How the report writes a figure in a table cell, and a table of such cells as Markdown.

Shares as percentages [%] with one decimal, times in s with two, eq. 6 coefficients as fractions
with three; a missing figure as the word that says why (a dash, "never", "undef.").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence


def pct(share: float) -> str:
    return "–" if share is None or math.isnan(share) else f"{100 * share:.1f}"


def seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.2f}"


def coefficient(value: float | None) -> str:
    return "undef." if value is None else f"{value:.3f}"


def markdown_table(rows: Sequence[Mapping[str, str]], align_left: int = 1) -> str:
    """A Markdown table of ``rows`` (same keys in each); the first ``align_left`` columns left-aligned."""
    if not rows:
        return "(no rows)\n"
    keys = list(rows[0])
    rule = ["---" if i < align_left else "---:" for i in range(len(keys))]
    lines = ["| " + " | ".join(keys) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(row[k] for k in keys) + " |" for row in rows]
    return "\n".join(lines) + "\n"
