"""How to move: controllers that keep each robot inside its safe polygon."""

from .clamp import ClampedSingleIntegrator, clamped_step

__all__ = ["ClampedSingleIntegrator", "clamped_step"]
