"""``greedy``: every pursuer heads straight at the evader (ALGORITHM.md §6).

v_i = v_p,max (p_e − p_i)/‖p_e − p_i‖ — the naive baseline, made safe by projecting the
step into S_i (:mod:`encircle.strategies.safety`; ``safe=false`` runs it raw). With several
evaders each pursuer heads at the evader the assignment rule gives it: by default the
nearest one still in the game (``assignment="nearest"``, the greedy nearest-evader chase:
no coordination); ``assignment="balanced"`` chases by the balanced assignment.
"""

from __future__ import annotations

from ..core import Observation
from .base import builtin
from .safety import ProjectedPursuer, step_toward

__all__ = ["Greedy"]


@builtin("greedy")
class Greedy(ProjectedPursuer):
    """Straight at the evader at full speed, projected into S_i."""

    def desired(self, obs: Observation):
        return step_toward(obs.pursuers, obs.evader[None, :], self._reach)
