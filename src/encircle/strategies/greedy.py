"""``greedy``: every pursuer heads straight at the evader (ALGORITHM.md §6).

v_i = v_p,max (p_e − p_i)/‖p_e − p_i‖ — the naive baseline, made safe by projecting the
step into S_i (:mod:`encircle.strategies.safety`; ``safe=false`` runs it raw). With several
evaders each pursuer heads at the nearest evader still in the game (the greedy
nearest-evader chase: no coordination).
"""

from __future__ import annotations

from ..core import Observation
from .assignment import nearest_evader
from .base import builtin
from .safety import ProjectedPursuer, step_toward

__all__ = ["Greedy"]


@builtin("greedy")
class Greedy(ProjectedPursuer):
    """Straight at the evader at full speed, projected into S_i."""

    several_evaders = True

    def desired(self, obs: Observation):
        if obs.several:
            assert obs.evaders is not None and obs.free is not None
            self.assignment = nearest_evader(obs.pursuers, obs.evaders, obs.free)
            return step_toward(obs.pursuers, obs.evaders[self.assignment], self._reach)
        return step_toward(obs.pursuers, obs.evader[None, :], self._reach)
