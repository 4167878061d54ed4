"""Render the experiments' sections into ``report.md`` and their numbers into ``results.json``.

An experiment returns a :class:`Section`: its title, the paper's claim, a verdict paragraph
written from the measured numbers, markdown tables, PNG figures and the numbers themselves.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from apprentice.fileio import write_text_atomic

__all__ = ["Section", "fmt", "md_table", "render_report", "write_results"]


@dataclass
class Section:
    """One experiment's part of the report.

    Attributes
    ----------
    key : str
        Key of its numbers in ``results.json``.
    title : str
        Heading.
    claim : str
        What the paper (or the issue) claims, one or two sentences.
    verdict : str
        Whether the measurement supports it, generated from ``numbers``.
    tables : list of str
        Markdown tables.
    figures : list of str
        PNG file names relative to the report.
    numbers : dict
        Every number the section shows (JSON-serialisable).
    notes : list of str
        Further sentences (method details, caveats).
    """

    key: str
    title: str
    claim: str
    verdict: str
    tables: list[str] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def fmt(x, digits: int = 3) -> str:
    """A number for a table: scientific for small or large magnitudes, '-' for None/NaN."""
    if x is None:
        return "-"
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return str(int(x))
    x = float(x)
    if math.isnan(x):
        return "-"
    if x == 0:
        return "0"
    if abs(x) < 1e-2 or abs(x) >= 1e4:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def md_table(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    """A markdown table; numbers are formatted with :func:`fmt`, a ``|`` in a cell escaped."""

    def cell(v):
        return v.replace("|", "\\|") if isinstance(v, str) else fmt(v)

    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_results(path: str | os.PathLike, results: dict) -> None:
    """Write ``results.json`` (NaN and inf become null)."""
    write_text_atomic(path, json.dumps(_jsonable(results), indent=1, sort_keys=False) + "\n")


def render_report(title: str, preamble: Sequence[str], sections: Sequence[Section]) -> str:
    """The whole ``report.md``."""
    out = [f"# {title}", ""]
    out += [p + "\n" for p in preamble]
    for i, s in enumerate(sections, start=1):
        out += [
            f"## {i}. {s.title}",
            "",
            f"**Claim.** {s.claim}",
            "",
            f"**Verdict.** {s.verdict}",
            "",
        ]
        for t in s.tables:
            out += [t, ""]
        for f in s.figures:
            out += [f"![{Path(f).stem}]({f})", ""]
        for n in s.notes:
            out += [n, ""]
    return "\n".join(out)
