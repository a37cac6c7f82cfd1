"""Figures of trials (matplotlib imported lazily)."""

from .static import plot_scene, plot_trajectory, save_figure

__all__ = ["plot_scene", "plot_trajectory", "save_figure"]
