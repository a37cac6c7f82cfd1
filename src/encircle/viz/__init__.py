"""Figures, animations and the HTML replay of trials (matplotlib imported lazily).

:mod:`.static` paper-style figures, :mod:`.animate` MP4 / GIF (drawn on
:mod:`.canvas`), :mod:`.replay` the self-contained HTML replay, :mod:`.frames` the
per-sample cells and distances they draw, :mod:`.report_plots` the report's sweep
figures, :mod:`.style` the colour-blind-safe palette and scale bar they share,
:mod:`.figure` figures as files (PNG, SVG, PDF).
"""

from .static import plot_distances, plot_scene, plot_snapshots, plot_trajectory, save_figure

__all__ = [
    "animate",
    "plot_distances",
    "plot_scene",
    "plot_snapshots",
    "plot_trajectory",
    "save_figure",
    "write_replay",
]


def animate(traj, path, **kwargs):
    """Render an MP4 or GIF of ``traj`` (see :func:`encircle.viz.animate.animate`)."""
    from .animate import animate as _animate

    return _animate(traj, path, **kwargs)


def write_replay(traj, path, metrics=None):
    """Write the HTML replay of ``traj`` (see :func:`encircle.viz.replay.write_replay`)."""
    from .replay import write_replay as _write

    return _write(traj, path, metrics)
