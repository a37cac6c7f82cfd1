"""How to move: movers that turn a Plan into motion while keeping each robot in its safe polygon.

A mover holds one side's dynamic state. Its interface (what the simulator calls):

- ``Mover(positions, max_speed, dt, **limits)``: positions (k, 2) [m] at t = 0;
- ``mover.move(plan) -> positions``: advance one Δt toward ``plan.goals`` inside
  ``plan.safe``; returns the new (k, 2) positions;
- ``mover.positions``, ``mover.velocities``: (k, 2) arrays of the current state.

Movers are registered by name in :data:`MOVERS` (the scenario's ``dynamics`` key and
``--dynamics``).
"""

import importlib
from collections.abc import Iterator, Mapping
from typing import Any

from .clamp import ClampedSingleIntegrator, clamped_step


class _Movers(Mapping):
    """Movers by name, each module imported on first use (the MPC pulls in scipy and OSQP)."""

    _where = {
        "single": (".clamp", "ClampedSingleIntegrator"),
        "triple": (".triple", "TripleIntegratorMover"),
        "unicycle": (".unicycle", "UnicycleMover"),
    }

    def __getitem__(self, name: str) -> Any:
        module, attr = self._where[name]
        return getattr(importlib.import_module(module, __name__), attr)

    def __iter__(self) -> Iterator[str]:
        return iter(self._where)

    def __len__(self) -> int:
        return len(self._where)


#: Registered movers by dynamics name.
MOVERS: Mapping[str, Any] = _Movers()


def __getattr__(name: str) -> Any:
    if name in ("TripleIntegratorMover", "UnicycleMover"):
        return MOVERS["triple" if name.startswith("Triple") else "unicycle"]
    raise AttributeError(name)


__all__ = ["MOVERS", "ClampedSingleIntegrator", "TripleIntegratorMover", "UnicycleMover", "clamped_step"]
