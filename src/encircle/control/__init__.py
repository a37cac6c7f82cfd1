"""How to move: movers that turn a Plan into motion while keeping each robot in its safe polygon.

The interface every mover provides is :class:`~encircle.control.base.Mover`; the
registry by model name is :data:`MOVERS`:

===========  ==============================================  ====================================
name         mover                                           model
===========  ==============================================  ====================================
single       :class:`.clamp.SingleIntegratorMover`           :mod:`encircle.dynamics.single`
triple       :class:`.triple.TripleIntegratorMover` (MPC)    :mod:`encircle.dynamics.triple`
unicycle     :class:`.unicycle.UnicycleMover`                :mod:`encircle.dynamics.unicycle`
===========  ==============================================  ====================================
"""

from typing import Any

from .base import MOVERS, Mover, SolverStats, make_mover
from .clamp import SingleIntegratorMover, clamped_step


def __getattr__(name: str) -> Any:
    if name in ("TripleIntegratorMover", "UnicycleMover"):
        return MOVERS["triple" if name.startswith("Triple") else "unicycle"]
    raise AttributeError(name)


__all__ = [
    "MOVERS",
    "Mover",
    "SingleIntegratorMover",
    "SolverStats",
    "TripleIntegratorMover",
    "UnicycleMover",
    "clamped_step",
    "make_mover",
]
