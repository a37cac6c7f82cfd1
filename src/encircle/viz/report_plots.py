"""The paper's sweep figures from the tables of :mod:`encircle.experiments.report`.

matplotlib is imported lazily; each function takes a table (a list of dicts) and
``ax=None`` and returns the Figure. Lines carry their series as ``label``, so the plotted
numbers can be read back (``line.get_ydata()``).

- :func:`plot_fig4b`: mean d_mo (solid) and d_mp (dashed) vs obstacle count (Fig. 4b);
- :func:`plot_fig5`: capture rate vs obstacle count, Wilson 95 % bars, one line per series (Fig. 5);
- :func:`plot_fig6`: paired mean capture times and the t_c ratio with its 95 % interval (Fig. 6);
- :func:`plot_evader_matrix`: capture rate of every pursuer against every evader, one
  heat map per setting, each cell annotated with the rate and the mean t_c.

Where every series ran at one obstacle count only (a sweep over other parameters, such
as the recipe ``paper/sensing``), Fig. 4b and Fig. 5 become dot plots with one row
per series instead of lines of one point. Colours are the colour-blind-safe
:mod:`encircle.viz.style` palette (with a marker per series too), the heat maps
``cividis``; long labels are wrapped, never cut, and the figures use constrained layout
so no text falls outside them.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

from .style import HEATMAP, OKABE_ITO, VECTOR_TEXT, series_colour

__all__ = ["plot_evader_matrix", "plot_fig4b", "plot_fig5", "plot_fig6", "save", "wrap_label"]

#: A marker per series, with its colour (two cues, for print in grey too).
SERIES_MARKERS = ("o", "s", "D", "^", "v", "P", "X", "h")


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _axes(ax, figsize=(6.4, 4.2)):
    if ax is None:
        _, ax = _plt().subplots(figsize=figsize, layout="constrained")
    return ax


def _by_series(table):
    out: dict[str, list[dict]] = {}
    for r in table:
        out.setdefault(r["series"], []).append(r)
    return {k: sorted(v, key=lambda r: r["obstacles"]) for k, v in out.items()}


def wrap_label(text: str, width: int = 28) -> str:
    """``text`` broken into lines of about ``width`` characters at spaces, commas and
    slashes (each kept at the end of its line); nothing is dropped."""
    lines: list[str] = []
    line = ""
    for piece in re.findall(r"[^ ,/]+[ ,/]*|[ ,/]+", text):
        if line and len(line) + len(piece.rstrip()) > width:
            lines.append(line.rstrip())
            line = ""
        line += piece
    if line.strip() or not lines:
        lines.append(line.rstrip())
    return "\n".join(lines)


def short_numbers(label: str) -> str:
    """``label`` with every number of four or more decimals written to 3 significant
    digits (``sh (deviation=0.39269908169872414)`` → ``sh (deviation=0.393)``), for
    tick labels and tables; the stored labels keep every digit."""
    return re.sub(r"\d+\.\d{4,}", lambda m: f"{float(m.group()):.3g}", label)


def _legend(ax, entries: int) -> None:
    """Inside the axes for a few entries, below them for many (labels wrapped)."""
    handles, labels = ax.get_legend_handles_labels()
    labels = [wrap_label(label, 60) for label in labels]
    if entries <= 4:
        ax.legend(handles, labels, fontsize="small", loc="best")
    else:
        w, h = ax.figure.get_size_inches()
        ax.figure.set_size_inches(w, h + 0.22 * sum(label.count("\n") + 1 for label in labels))
        ax.legend(handles, labels, fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.15), ncols=1)


def _single_count(table) -> int | None:
    """The obstacle count when every row has the same one, else None."""
    counts = {r["obstacles"] for r in table}
    return counts.pop() if len(counts) == 1 else None


def _dot_axes(ax, rows: int, width: float = 7.4):
    """Axes for a dot plot of ``rows`` rows (labels at the left)."""
    return _axes(ax, figsize=(width, 1.3 + 0.42 * rows))


def _nan(v):
    return float("nan") if v is None else v


def plot_fig4b(table, ax=None):
    """Mean d_mo and d_mp [m] vs obstacle count; lines labelled ``"d_mo: SERIES"`` and
    ``"d_mp: SERIES"``. One obstacle count only: a dot plot, a row per series (the
    points' ``get_xdata()`` in the table's series order)."""
    groups = _by_series(table)
    count = _single_count(table)
    if count is not None and len(groups) > 1:
        ax = _dot_axes(ax, len(groups))
        y = list(range(len(groups)))[::-1]
        rows = [rows[0] for rows in groups.values()]
        ax.plot([_nan(r["d_mo_mean"]) for r in rows], y, "o", color=OKABE_ITO["bluish green"], label="d_mo: mean")
        ax.plot([_nan(r["d_mp_mean"]) for r in rows], y, "s", color=OKABE_ITO["reddish purple"], label="d_mp: mean")
        ax.set_yticks(y, [wrap_label(s, 44) for s in groups], fontsize="small")
        ax.set_xlabel("mean minimum distance [m]")
        ax.set_xlim(left=0)
        ax.set_title(f"Fig. 4b: minimum collision distances, {count} obstacles")
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize="small", loc="best")
        return ax.figure
    ax = _axes(ax)
    for i, (series, rows) in enumerate(groups.items()):
        x = [r["obstacles"] for r in rows]
        c, mk = series_colour(i), SERIES_MARKERS[i % len(SERIES_MARKERS)]
        ax.plot(x, [_nan(r["d_mo_mean"]) for r in rows], "-", marker=mk, color=c, label=f"d_mo: {series}")
        ax.plot(x, [_nan(r["d_mp_mean"]) for r in rows], "--", marker=mk, mfc="white", color=c,
                label=f"d_mp: {series}")  # fmt: skip
    ax.set_xticks(sorted({r["obstacles"] for r in table}))
    ax.set_xlabel("number of obstacles")
    ax.set_ylabel("mean minimum distance [m]")
    ax.set_title("Fig. 4b: minimum collision distances (d_mo solid, d_mp dashed)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    _legend(ax, 2 * len(groups))
    return ax.figure


def plot_fig5(table, ax=None):
    """Capture rate vs obstacle count with Wilson 95 % error bars; a line per series,
    each shifted sideways by a fraction of an obstacle so the bars do not hide each other.
    One obstacle count only: a dot plot, a row per series, its bars horizontal."""
    groups = _by_series(table)
    count = _single_count(table)
    if count is not None and len(groups) > 1:
        ax = _dot_axes(ax, len(groups))
        y = list(range(len(groups)))[::-1]
        for i, (series, rows) in zip(y, groups.items()):
            r = rows[0]
            err = [[r["capture_rate"] - r["ci_lo"]], [r["ci_hi"] - r["capture_rate"]]]
            ax.errorbar([r["capture_rate"]], [i], xerr=err, fmt="o", capsize=3, color=series_colour(0), label=series)
        ax.set_yticks(y, [wrap_label(s, 44) for s in groups], fontsize="small")
        ax.set_xlabel("capture rate (Wilson 95 % interval)")
        ax.set_xlim(-0.02, 1.02)
        n = sorted({r["n"] for r in table})
        ax.set_title(f"Fig. 5: capture rate, {count} obstacles, {'/'.join(map(str, n))} trials per row")
        ax.grid(alpha=0.3, axis="x")
        return ax.figure
    ax = _axes(ax)
    counts = sorted({r["obstacles"] for r in table})
    spacing = min((b - a for a, b in itertools.pairwise(counts)), default=1)
    for i, (series, rows) in enumerate(groups.items()):
        shift = (i - (len(groups) - 1) / 2) * min(0.06, 0.5 / len(groups)) * spacing
        x = [r["obstacles"] + shift for r in rows]
        y = [r["capture_rate"] for r in rows]
        err = [[r["capture_rate"] - r["ci_lo"] for r in rows], [r["ci_hi"] - r["capture_rate"] for r in rows]]
        ax.errorbar(x, y, yerr=err, fmt="-", marker=SERIES_MARKERS[i % len(SERIES_MARKERS)], capsize=3,
                    color=series_colour(i), label=series)  # fmt: skip
    ax.set_xlabel("number of obstacles")
    ax.set_ylabel("capture rate")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Fig. 5: capture rate (Wilson 95 % interval)")
    ax.set_xticks(counts)
    ax.grid(alpha=0.3)
    _legend(ax, len(groups))
    return ax.figure


def _strategy_colours(table) -> dict[str, str]:
    """A colour per strategy label of a Fig. 6 table, the references' first."""
    names = [r["reference"] for r in table] + [r["other"] for r in table]
    return {name: series_colour(i) for i, name in enumerate(dict.fromkeys(names))}


def plot_fig6(table, axes=None):
    """Left: mean t_c of the reference and the other strategy on their paired seeds;
    right: Σ t_c ratio (other / reference) with its bootstrap 95 % interval. One row
    per comparison, labelled with its setting, the strategies and the pairs; the bars
    are one container per strategy, labelled with its name (``"NAME (reference)"`` for
    the reference), holding a bar for each row (zero width where it did not run); the
    ratio points line is labelled ``"ratio"``."""
    plt = _plt()
    if axes is None:
        height = 2.0 + 0.5 * max(len(table), 1)
        _, axes = plt.subplots(1, 2, figsize=(10.5, height), layout="constrained", sharey=True)
    left, right = axes
    colour = _strategy_colours(table)
    names = [f"{wrap_label(r['setting'], 40)}\n{r['other']} vs {r['reference']} ({r['pairs']} pairs)" for r in table]
    y = list(range(len(table)))[::-1]
    h = 0.38
    for name in dict.fromkeys(r["reference"] for r in table):
        widths = [_nan(r["reference_tc_mean"]) if r["reference"] == name else 0.0 for r in table]
        left.barh([v + h / 2 for v in y], widths, h, color=colour[name], label=f"{name} (reference)")
    for name in dict.fromkeys(r["other"] for r in table):
        widths = [_nan(r["other_tc_mean"]) if r["other"] == name else 0.0 for r in table]
        left.barh([v - h / 2 for v in y], widths, h, color=colour[name], hatch="//", edgecolor="white", label=name)
    left.set_yticks(y, names, fontsize="small")
    left.set_xlabel("mean capture time t_c [s] (paired seeds)")
    left.figure.legend(*left.get_legend_handles_labels(), loc="outside lower center", fontsize="small",
                       ncols=min(len(colour), 4), frameon=False)  # fmt: skip
    ratios = [_nan(r["tc_ratio"]) for r in table]
    err = [
        [_nan(r["tc_ratio"]) - _nan(r["ci_lo"]) for r in table],
        [_nan(r["ci_hi"]) - _nan(r["tc_ratio"]) for r in table],
    ]
    right.plot(ratios, y, ls="none", marker="o", ms=8, color="k", label="ratio")
    right.errorbar(ratios, y, xerr=err, fmt="none", capsize=3, ecolor="0.3")
    for r, v in zip(table, y):  # each point in its strategy's colour
        right.plot([_nan(r["tc_ratio"])], [v], ls="none", marker="o", ms=7, color=colour[r["other"]])
    right.axvline(1.0, color="0.5", linestyle=":")
    references = sorted({r["reference"] for r in table})
    ref = references[0] if len(references) == 1 else "reference"
    right.set_xlabel(f"t_c ratio Σ t_c(strategy) / Σ t_c({ref})\n(bootstrap 95 % interval; < 1: faster)")
    for ax in axes:
        ax.grid(alpha=0.3, axis="x")
    left.figure.suptitle(f"Fig. 6: paired capture times against {ref}")
    return left.figure


def plot_evader_matrix(table, axes=None):
    """One heat map per setting of :func:`~encircle.experiments.report.evader_table`:
    pursuers down, evaders across, the colour the capture rate (0–1), each cell's text
    ``"RATE %\\nT s"`` (mean t_c), then ``"×R"``, the paired t_c ratio against the
    reference, where there is one. Each image's array is the rates (``get_array()``)."""
    plt = _plt()
    settings = list(dict.fromkeys(r["setting"] for r in table))
    grids = []
    for setting in settings:
        rows = [r for r in table if r["setting"] == setting]
        grids.append(
            (setting, list(dict.fromkeys(r["pursuers"] for r in rows)), list(dict.fromkeys(r["evader"] for r in rows)))
        )
    if axes is None:
        heights = [1.5 + 0.5 * len(p) for _, p, _ in grids]
        width = max(6.4, 2.2 + 1.45 * max((len(e) for _, _, e in grids), default=1))
        _, axes = plt.subplots(
            len(grids), 1, figsize=(width, sum(heights) + 0.6), layout="constrained", squeeze=False,
            height_ratios=heights,
        )  # fmt: skip
        axes = axes[:, 0]
    image = None
    for ax, (setting, pursuers, evaders) in zip(axes, grids):
        cell = {(r["pursuers"], r["evader"]): r for r in table if r["setting"] == setting}
        rates = [[_nan(cell[p, e]["capture_rate"]) if (p, e) in cell else float("nan") for e in evaders]
                 for p in pursuers]  # fmt: skip
        image = ax.imshow(rates, vmin=0.0, vmax=1.0, cmap=HEATMAP, aspect="auto")
        for i, p in enumerate(pursuers):
            for j, e in enumerate(evaders):
                r = cell.get((p, e))
                if r is not None:
                    tc = "—" if r["tc_mean"] is None else f"{r['tc_mean']:.1f} s"
                    ratio = "" if r.get("tc_ratio") is None else f"\n×{r['tc_ratio']:.2f}"
                    ink = "white" if r["capture_rate"] < 0.55 else "black"  # legible on cividis' dark blue
                    ax.text(j, i, f"{r['capture_rate']:.0%}\n{tc}{ratio}", ha="center", va="center",
                            fontsize="x-small", color=ink)  # fmt: skip
        ax.set_xticks(range(len(evaders)), [wrap_label(e, 16) for e in evaders], fontsize="small")
        ax.set_xlabel("evader strategy", fontsize="small")
        ax.set_ylabel("pursuer strategy", fontsize="small")
        ax.set_yticks(range(len(pursuers)), [short_numbers(p) for p in pursuers], fontsize="small")
        ref = next((r.get("reference") for r in table if r["setting"] == setting), None)
        title = setting + (f" (×: Σt_c / Σt_c of {ref})" if ref else "")
        ax.set_title(wrap_label(short_numbers(title), 48), fontsize="small")  # never wider than the map
    if image is not None:
        axes[0].figure.colorbar(image, ax=list(axes), label="capture rate", shrink=0.8)
    axes[0].figure.suptitle("Pursuers × evaders: capture rate, mean t_c, paired t_c ratio")
    return axes[0].figure


def save(fig, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` to ``path`` (PNG, PDF or SVG, by its extension; atomically,
    :func:`encircle.outputs.atomic_write`; vector text as :data:`~encircle.viz.style.VECTOR_TEXT`)
    and close it; returns the path."""
    import matplotlib

    from ..outputs import atomic_write

    path = Path(path)
    with atomic_write(path) as tmp, matplotlib.rc_context(VECTOR_TEXT):
        fig.savefig(tmp, dpi=dpi)
    _plt().close(fig)
    return path
