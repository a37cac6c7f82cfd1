"""The value types every layer shares: what a planner sees and what it returns.

Neutral ground: this module imports only numpy, the geometry kernels and
:mod:`encircle.names`, so the world, the movers (``control``), the strategies and the
loop (``sim``) all import it and none imports another through it.

- :class:`Observation`: positions at one step, as a side senses them.
- :class:`View`: what one robot knows under limited sensing (``Observation.views``).
- :class:`Plan`: one side's goals and convex safe polygons for one step.
- :func:`observe`: the Observation of positions, with d_e (Eq. 1) computed once;
  :func:`observe_several` for a game of several evaders.
- :data:`DEFAULT_STRATEGIES`: the strategy each side runs when nothing else is named
  (with :data:`SIDES`, from :mod:`encircle.names`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .geometry._kernels import encirclement_distance
from .names import DEFAULT_EVADER, DEFAULT_PURSUERS, DEFAULT_STRATEGIES, SIDES, Side

__all__ = [
    "DEFAULT_EVADER",
    "DEFAULT_PURSUERS",
    "DEFAULT_STRATEGIES",
    "SIDES",
    "Observation",
    "Plan",
    "Side",
    "View",
    "observe",
    "observe_several",
]


@dataclass(frozen=True, eq=False)
class Observation:
    """Positions at time ``t`` [s] that a side plans on (global information, §II).

    pursuers : (n, 2) [m]; evader : (2,) [m]; encirclement_distance : d_e (Eq. 1) [m].

    In a game of several evaders (None otherwise): evaders : (m, 2) [m], every evader;
    free : (m,) bool, those still in the game; evader_radii : (m,) [m], the disc each
    evader is kept clear by (its radius in the game, the disc it holds once out of it).
    ``evader`` and d_e are then evader 0's; planners read ``evaders``.

    Under limited sensing (None otherwise, docs/sensing.md): views, each pursuer's
    :class:`View`; evader_views, each evader's (the loop plans each robot on its own,
    :class:`encircle.sim.side.Side`). members : (n,) int64, the team index of each row
    of ``pursuers`` in a robot's View (None: every pursuer, in team order).
    """

    t: float
    step: int
    pursuers: np.ndarray
    evader: np.ndarray
    encirclement_distance: float
    evaders: np.ndarray | None = None
    free: np.ndarray | None = None
    evader_radii: np.ndarray | None = None
    views: tuple[View, ...] | None = None
    evader_views: tuple[View, ...] | None = None
    members: np.ndarray | None = None

    @property
    def several(self) -> bool:
        """True in a game of several evaders."""
        return self.evaders is not None


@dataclass(frozen=True, eq=False)
class View:
    """What one robot knows at a step under limited sensing (:mod:`encircle.sim.knowledge`).

    obs : the Observation of what it knows — ``pursuers`` the known pursuers, the evader
        (or, with several, ``evaders``) at its estimated position; None when it knows of
        no evader still in the game (a pursuer then searches).
    me : its own row in ``pursuers`` (a pursuer's view) or in ``evader_positions`` (an
        evader's).
    members : (k,) int64, the team index of each known pursuer; pursuers : (k, 2) [m].
    evaders : (j,) int64, the team index of each known evader; evader_positions : (j, 2)
        [m] their estimated positions; current : (j,) bool, sensed now (else
        remembered); evader_radii : (j,) [m], the disc each is kept clear by (−1: an
        evader in the game, cut by the unbuffered bisector of Eq. 12).
    obstacles : the known obstacles, packed (``ObstacleSet.packed``).
    """

    obs: Observation | None
    me: int
    members: np.ndarray
    pursuers: np.ndarray
    evaders: np.ndarray
    evader_positions: np.ndarray
    current: np.ndarray
    evader_radii: np.ndarray
    obstacles: np.ndarray


def observe(t: float, step: int, pursuers: np.ndarray, evader: np.ndarray) -> Observation:
    """The Observation of ``pursuers`` (n, 2) and ``evader`` (2,) [m], with d_e (Eq. 1)."""
    return Observation(t, step, pursuers, evader, encirclement_distance(pursuers, evader[0], evader[1]))


def observe_several(
    t: float, step: int, pursuers: np.ndarray, evaders: np.ndarray, free: np.ndarray, evader_radii: np.ndarray
) -> Observation:
    """The Observation of a game of several evaders: ``evaders`` (m, 2) [m], ``free`` (m,)
    bool and ``evader_radii`` (m,) [m] (see :class:`Observation`)."""
    e = evaders[0]
    d_e = encirclement_distance(pursuers, e[0], e[1])
    return Observation(t, step, pursuers, e, d_e, evaders, free, evader_radii)


@dataclass(frozen=True, eq=False)
class Plan:
    """Where each robot of one side should go this step.

    goals : (k, 2) [m]. safe : (k, 2, K) and safe_k : (k,) — the convex safe polygon
    of each robot (x in ``safe[i, 0, :safe_k[i]]``, y in ``safe[i, 1, ...]``, CCW),
    containing the robot's position and its goal. cell, cell_k : the same layout for
    the cell drawn in figures (the OA-ECBVC V_i for pursuers), or None to draw the safe
    polygon. info : small per-step facts (phase, box) for the trajectory.
    """

    goals: np.ndarray
    safe: np.ndarray
    safe_k: np.ndarray
    cell: np.ndarray | None = None
    cell_k: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def safe_polygon(self, i: int) -> np.ndarray:
        """(k, 2) vertices of robot ``i``'s safe polygon."""
        return self.safe[i, :, : self.safe_k[i]].T.copy()

    def cell_polygon(self, i: int) -> np.ndarray:
        """(k, 2) vertices of robot ``i``'s cell (its safe polygon if no cell is drawn)."""
        if self.cell is None or self.cell_k is None:
            return self.safe_polygon(i)
        return self.cell[i, :, : self.cell_k[i]].T.copy()
