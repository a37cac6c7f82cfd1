"""The paper's sweep figures from the tables of :mod:`encircle.experiments.report`.

matplotlib is imported lazily; each function takes a table (a list of dicts) and
``ax=None`` and returns the Figure. Lines carry their series as ``label``, so the plotted
numbers can be read back (``line.get_ydata()``).

- :func:`plot_fig4b`: mean d_mo (solid) and d_mp (dashed) vs obstacle count (Fig. 4b);
- :func:`plot_fig5`: capture rate vs obstacle count, Wilson 95 % bars, one line per series (Fig. 5);
- :func:`plot_fig6`: paired mean capture times and the t_c ratio with its 95 % interval (Fig. 6);
- :func:`plot_evader_matrix`: capture rate of every pursuer against every evader, one
  heat map per setting, each cell annotated with the rate and the mean t_c.
"""

from __future__ import annotations

import itertools
from pathlib import Path

__all__ = ["plot_evader_matrix", "plot_fig4b", "plot_fig5", "plot_fig6", "save"]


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


def _legend(ax, entries: int) -> None:
    """Inside the axes for a few entries, below them for many."""
    if entries <= 4:
        ax.legend(fontsize="small", loc="best")
    else:
        w, h = ax.figure.get_size_inches()
        ax.figure.set_size_inches(w, h + 0.2 * entries)
        ax.legend(fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.15), ncols=1)


def _nan(v):
    return float("nan") if v is None else v


def plot_fig4b(table, ax=None):
    """Mean d_mo and d_mp [m] vs obstacle count; lines labelled ``"d_mo: SERIES"`` and
    ``"d_mp: SERIES"``."""
    ax = _axes(ax)
    colours = _plt().rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (series, rows) in enumerate(_by_series(table).items()):
        x = [r["obstacles"] for r in rows]
        c = colours[i % len(colours)]
        ax.plot(x, [_nan(r["d_mo_mean"]) for r in rows], "o-", color=c, label=f"d_mo: {series}")
        ax.plot(x, [_nan(r["d_mp_mean"]) for r in rows], "s--", color=c, label=f"d_mp: {series}")
    ax.set_xticks(sorted({r["obstacles"] for r in table}))
    ax.set_xlabel("number of obstacles")
    ax.set_ylabel("mean minimum distance [m]")
    ax.set_title("Fig. 4b: minimum collision distances")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    _legend(ax, 2 * len(_by_series(table)))
    return ax.figure


def plot_fig5(table, ax=None):
    """Capture rate vs obstacle count with Wilson 95 % error bars; a line per series,
    each shifted sideways by a fraction of an obstacle so the bars do not hide each other."""
    ax = _axes(ax)
    groups = _by_series(table)
    counts = sorted({r["obstacles"] for r in table})
    spacing = min((b - a for a, b in itertools.pairwise(counts)), default=1)
    for i, (series, rows) in enumerate(groups.items()):
        shift = (i - (len(groups) - 1) / 2) * min(0.06, 0.5 / len(groups)) * spacing
        x = [r["obstacles"] + shift for r in rows]
        y = [r["capture_rate"] for r in rows]
        err = [[r["capture_rate"] - r["ci_lo"] for r in rows], [r["ci_hi"] - r["capture_rate"] for r in rows]]
        ax.errorbar(x, y, yerr=err, fmt="o-", capsize=3, label=series)
    ax.set_xlabel("number of obstacles")
    ax.set_ylabel("capture rate")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Fig. 5: capture rate (Wilson 95 % interval)")
    ax.set_xticks(counts)
    ax.grid(alpha=0.3)
    _legend(ax, len(groups))
    return ax.figure


def plot_fig6(table, axes=None):
    """Left: mean t_c of the reference and the other strategy on their paired seeds;
    right: Σ t_c ratio (other / reference) with its bootstrap 95 % interval. One row
    per comparison; bars labelled ``"reference"`` / ``"other"``, the ratio points line
    labelled ``"ratio"``."""
    plt = _plt()
    if axes is None:
        height = 1.2 + 0.45 * max(len(table), 1)
        _, axes = plt.subplots(1, 2, figsize=(10, height), layout="constrained", sharey=True)
    left, right = axes
    names = [f"{r['setting']}\n{r['other']} vs {r['reference']} ({r['pairs']} pairs)" for r in table]
    y = list(range(len(table)))[::-1]
    h = 0.38
    left.barh([v + h / 2 for v in y], [_nan(r["reference_tc_mean"]) for r in table], h, label="reference")
    left.barh([v - h / 2 for v in y], [_nan(r["other_tc_mean"]) for r in table], h, label="other")
    left.set_yticks(y, names, fontsize="small")
    left.set_xlabel("mean capture time t_c [s] (paired seeds)")
    left.legend(fontsize="small", loc="lower right")
    ratios = [_nan(r["tc_ratio"]) for r in table]
    err = [
        [_nan(r["tc_ratio"]) - _nan(r["ci_lo"]) for r in table],
        [_nan(r["ci_hi"]) - _nan(r["tc_ratio"]) for r in table],
    ]
    right.errorbar(ratios, y, xerr=err, fmt="o", capsize=3, color="k", label="ratio")
    right.axvline(1.0, color="0.5", linestyle=":")
    right.set_xlabel("t_c ratio other / reference (95 % interval)")
    for ax in axes:
        ax.grid(alpha=0.3, axis="x")
    left.figure.suptitle("Fig. 6: paired capture times")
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
        heights = [0.9 + 0.5 * len(p) for _, p, _ in grids]
        width = max(6.4, 1.6 + 1.35 * max((len(e) for _, _, e in grids), default=1))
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
        image = ax.imshow(rates, vmin=0.0, vmax=1.0, cmap="RdYlGn", aspect="auto")
        for i, p in enumerate(pursuers):
            for j, e in enumerate(evaders):
                r = cell.get((p, e))
                if r is not None:
                    tc = "—" if r["tc_mean"] is None else f"{r['tc_mean']:.1f} s"
                    ratio = "" if r.get("tc_ratio") is None else f"\n×{r['tc_ratio']:.2f}"
                    ax.text(j, i, f"{r['capture_rate']:.0%}\n{tc}{ratio}", ha="center", va="center", fontsize="x-small")
        ax.set_xticks(range(len(evaders)), [e if len(e) <= 24 else e[:21] + "..." for e in evaders],
                      fontsize="small", rotation=20, ha="right")  # fmt: skip
        ax.set_yticks(range(len(pursuers)), pursuers, fontsize="small")
        ref = next((r.get("reference") for r in table if r["setting"] == setting), None)
        ax.set_title(setting + (f" (×: Σt_c / Σt_c of {ref})" if ref else ""), fontsize="small")
    if image is not None:
        axes[0].figure.colorbar(image, ax=list(axes), label="capture rate", shrink=0.8)
    axes[0].figure.suptitle("Pursuers × evaders: capture rate, mean t_c, paired t_c ratio")
    return axes[0].figure


def save(fig, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` to ``path`` (PNG, PDF or SVG, by its extension; atomically,
    :func:`encircle.outputs.atomic_write`) and close it; returns the path."""
    from ..outputs import atomic_write

    path = Path(path)
    with atomic_write(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    _plt().close(fig)
    return path
