"""Formatting shared by the generated tables (benchmark, robustness) and the README sections they rewrite."""

from __future__ import annotations

import math
from pathlib import Path

from rwvtol_gym.statistics import SeedSummary


def fmt(x: float | None, digits: int = 3) -> str:
    """A number with ``digits`` significant digits; ``–`` for a missing or NaN value."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.{digits}g}"


def fmt_interval(s: SeedSummary, percent: bool = False) -> str:
    """``IQM [low, high]`` of a :class:`~rwvtol_gym.statistics.SeedSummary` (as percentages if asked).

    One training seed has no interval: its value alone, so a table never shows a zero-width bracket that
    looks like certainty.
    """
    if len(s.values) == 1:
        return f"{s.iqm:.0%}" if percent else fmt(s.iqm)
    if percent:
        return f"{s.iqm:.0%} [{s.low:.0%}, {s.high:.0%}]"
    return f"{fmt(s.iqm)} [{fmt(s.low)}, {fmt(s.high)}]"


def update_readme(readme: Path, text: str, section: str = "benchmark") -> None:
    """Replace the README's generated section (between ``<!-- SECTION:start -->`` and ``:end``) with ``text``.

    Raises:
        ValueError: If the README lacks the section markers.
    """
    start, end = f"<!-- {section}:start -->", f"<!-- {section}:end -->"
    src = readme.read_text()
    if start not in src or end not in src:
        raise ValueError(f"{readme} has no {start} … {end} section")
    head, rest = src.split(start, 1)
    _, tail = rest.split(end, 1)
    readme.write_text(f"{head}{start}\n{text}{end}{tail}")
