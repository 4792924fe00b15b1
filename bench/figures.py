"""What the benchmarks' tables are made of: medians of runs that may lack a figure, and
seconds as a table writes them."""

from __future__ import annotations

import statistics


def median_of_all(values: list[float | None]) -> float | None:
    """The median, when every run has the figure (None: some run lacks it)."""
    known = [v for v in values if v is not None]
    return statistics.median(known) if len(known) == len(values) and known else None


def seconds(value: float | None) -> str:
    """``1.23 s``, or a dash for a figure not in every run."""
    return "—" if value is None else f"{value:.2f} s"
