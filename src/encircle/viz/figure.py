"""Figures as files: a figure without pyplot's global state, written atomically in the
format its extension names (vector text as :data:`~encircle.viz.style.VECTOR_TEXT`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..outputs import atomic_write, check_output
from .style import VECTOR_TEXT

__all__ = ["FIGURE_SUFFIXES", "check_figure_path", "new_figure", "save_figure"]

#: The figure formats :func:`save_figure` writes (matplotlib's, chosen by extension).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff")


def check_figure_path(path: str | Path) -> Path:
    """``path`` if a figure can be written there (a :data:`FIGURE_SUFFIXES` extension,
    a writable directory; :func:`encircle.outputs.check_output`), else an InputError."""
    return check_output(path, FIGURE_SUFFIXES, "figure")


def new_figure(ncols: int = 1, size: float = 6.4, extra_width: float = 0.0):
    """A (figure, axes) pair without pyplot's global state, laid out by matplotlib's
    constrained layout (nothing cut off); axes is one Axes or a list. size : the height
    [in] and each panel's width; extra_width [in] : room for a legend beside the panels."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size * ncols + extra_width, size), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]
    return fig, axes[0] if ncols == 1 else axes


def save_figure(ax, path: str | Path, dpi: int = 150) -> Path:
    """Save the figure holding ``ax`` (an Axes or a sequence of them) to ``path``
    (atomically, its format by extension, :data:`FIGURE_SUFFIXES`: ``.svg``, ``.pdf``
    and ``.eps`` are vector formats, their text as :data:`~encircle.viz.style.VECTOR_TEXT`)
    and close it."""
    import matplotlib

    path = check_figure_path(path)
    first = ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax
    fig = first.figure
    if fig.get_layout_engine() is None:  # a figure of the caller's: ours are laid out already
        fig.tight_layout()
    with atomic_write(path) as tmp, matplotlib.rc_context(VECTOR_TEXT):
        fig.savefig(tmp, dpi=dpi)
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)  # a figure made by pyplot; a no-op for ours
    except Exception:  # pragma: no cover - no GUI backend available
        pass
    return Path(path)
