"""A comparison's summary as a table to paste: Markdown, CSV or LaTeX.

One row per strategy, one column per number of the summary (``encircle compare
--json``'s ``summary``). CSV, data to read back, writes every number exactly (Python's
shortest round-trip form); Markdown and LaTeX, tables to read, round each column as
:data:`ROUNDING` says (rates and distances to 3 decimals, times in seconds to 2, the
planner's milliseconds to 3 significant digits). A missing number (no capture, no pair)
is an empty CSV field, ``—`` in Markdown and ``--`` in LaTeX.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from typing import Any

from ..text import markdown_cell

__all__ = ["COLUMNS", "FORMATS", "ROUNDING", "format_summary", "summary_records"]

#: (column, how to read it from one summary dict).
COLUMNS: list[tuple[str, Callable[[dict[str, Any]], Any]]] = [
    ("strategy", lambda s: s["strategy"]),
    ("trials", lambda s: s["trials"]),
    ("captured", lambda s: s["captured"]),
    ("capture_rate", lambda s: s["capture_rate"]),
    ("capture_ci_lo", lambda s: s["capture_ci"][0]),
    ("capture_ci_hi", lambda s: s["capture_ci"][1]),
    ("tc_mean_s", lambda s: s["tc_mean"]),
    ("tc_median_s", lambda s: s["tc_median"]),
    ("tc_km_median_s", lambda s: s["tc_km_median"]),
    ("tc_ratio", lambda s: s["tc_ratio"]["ratio"]),
    ("tc_ratio_lo", lambda s: s["tc_ratio"]["lo"]),
    ("tc_ratio_hi", lambda s: s["tc_ratio"]["hi"]),
    ("tc_pairs", lambda s: s["tc_ratio"]["n"]),
    ("encircled", lambda s: s["encircled"]),
    ("te_mean_s", lambda s: s["te_mean"]),
    ("escapes", lambda s: s["escapes"]),
    ("timeouts", lambda s: s["timeouts"]),
    ("collisions", lambda s: s["collisions"]),
    ("d_mo_min_m", lambda s: s["d_mo_min"]),
    ("d_mo_mean_m", lambda s: s["d_mo_mean"]),
    ("d_mp_min_m", lambda s: s["d_mp_min"]),
    ("d_mp_mean_m", lambda s: s["d_mp_mean"]),
    ("planner_ms", lambda s: s["planner_ms"]),
]

FORMATS = ("md", "csv", "latex")

#: How Markdown and LaTeX write each column's floats (a format spec); CSV writes them exactly.
ROUNDING: dict[str, str] = {
    **dict.fromkeys(("capture_rate", "capture_ci_lo", "capture_ci_hi"), ".3f"),
    **dict.fromkeys(("tc_mean_s", "tc_median_s", "tc_km_median_s", "te_mean_s"), ".2f"),
    **dict.fromkeys(("tc_ratio", "tc_ratio_lo", "tc_ratio_hi"), ".3f"),
    **dict.fromkeys(("d_mo_min_m", "d_mo_mean_m", "d_mp_min_m", "d_mp_mean_m"), ".3f"),
    "planner_ms": ".3g",
}


def summary_records(summary: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The summary dicts flattened to the :data:`COLUMNS`, one record per strategy."""
    return [{name: get(s) for name, get in COLUMNS} for s in summary]


def _text(v: Any, missing: str, rounding: str = "") -> str:
    """``v`` as a cell: ``missing`` for None, a float in format ``rounding`` (exact when empty)."""
    if v is None:
        return missing
    if isinstance(v, float):
        return format(v, rounding) if rounding else repr(v)
    return str(v)


def _latex_escape(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("_", r"\_"), ("%", r"\%"), ("&", r"\&"), ("#", r"\#")):
        text = text.replace(a, b)
    return text


def format_summary(summary: list[dict[str, Any]], fmt: str, caption: str = "") -> str:
    """The table of ``summary`` in ``fmt`` (``md``, ``csv`` or ``latex``), ending in a newline."""
    records = summary_records(summary)
    names = [name for name, _ in COLUMNS]
    if fmt == "csv":
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(names)
        for r in records:
            writer.writerow([_text(r[n], "") for n in names])
        return buf.getvalue()
    if fmt == "md":
        lines = ["| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
        for r in records:
            lines.append("| " + " | ".join(markdown_cell(_text(r[n], "—", ROUNDING.get(n, ""))) for n in names) + " |")
        return "\n".join(lines) + "\n"
    if fmt == "latex":
        lines = [r"\begin{table}", r"\centering"]
        if caption:
            lines.append(r"\caption{" + _latex_escape(caption) + "}")
        lines += [
            r"\begin{tabular}{l" + "r" * (len(names) - 1) + "}",
            r"\hline",
            " & ".join(_latex_escape(n) for n in names) + r" \\",
            r"\hline",
        ]
        for r in records:
            lines.append(" & ".join(_latex_escape(_text(r[n], "--", ROUNDING.get(n, ""))) for n in names) + r" \\")
        lines += [r"\hline", r"\end{tabular}", r"\end{table}"]
        return "\n".join(lines) + "\n"
    raise ValueError(f"unknown table format {fmt!r} (one of {', '.join(FORMATS)})")
