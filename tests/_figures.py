"""What a figure test asks of a rendered matplotlib figure, whatever draws it."""

from __future__ import annotations


def cut_off(fig, tolerance: float = 1.0) -> list[str]:
    """What of ``fig`` falls outside it once rendered (and so is cut off when saved):
    the texts (titles, axis labels, legend entries, annotations) whose rendered extent
    leaves the figure, and "drawn extent ..." when the tight box of everything drawn
    (tick labels included, by matplotlib's own ``get_tightbbox``) does. [] if nothing."""
    from matplotlib.text import Text

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox

    def outside(e) -> bool:
        return (e.x0 < box.x0 - tolerance or e.y0 < box.y0 - tolerance or e.x1 > box.x1 + tolerance
                or e.y1 > box.y1 + tolerance)  # fmt: skip

    ticks = {id(t) for ax in fig.axes for t in ax.get_xticklabels(which="both") + ax.get_yticklabels(which="both")}
    out = [
        t.get_text()
        for t in fig.findobj(Text)
        if t.get_visible() and t.get_text().strip() and id(t) not in ticks and outside(t.get_window_extent(renderer))
    ]
    tight = fig.get_tightbbox(renderer).transformed(fig.dpi_scale_trans)
    if outside(tight):
        out.append(f"drawn extent {tight.bounds} beyond the figure {box.bounds}")
    return out
