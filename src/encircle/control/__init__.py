"""How to move: movers that turn a Plan into motion while keeping each robot in its safe polygon.

A mover holds one side's dynamic state. Its interface (what the simulator calls):

- ``Mover(positions, max_speed, dt, **limits)``: positions (k, 2) [m] at t = 0;
- ``mover.move(plan) -> positions``: advance one Δt toward ``plan.goals`` inside
  ``plan.safe``; returns the new (k, 2) positions;
- ``mover.positions``, ``mover.velocities``: (k, 2) arrays of the current state.

Movers are registered by name in :data:`MOVERS` (the scenario's ``dynamics`` key and
``--dynamics``).
"""

from .clamp import ClampedSingleIntegrator, clamped_step
from .triple import TripleIntegratorMover
from .unicycle import UnicycleMover

#: Registered movers by dynamics name.
MOVERS = {"single": ClampedSingleIntegrator, "triple": TripleIntegratorMover, "unicycle": UnicycleMover}

__all__ = ["MOVERS", "ClampedSingleIntegrator", "TripleIntegratorMover", "UnicycleMover", "clamped_step"]
