"""What every mover provides: the interface the closed loop drives (:mod:`encircle.sim.loop`).

A *mover* holds one side's dynamic state and turns that side's :class:`~encircle.core.Plan`
into one step Δt of motion, keeping each robot inside its safe polygon (the
collision-avoidance guarantee of ALGORITHM.md §3). One mover per model, registered by
name in :data:`MOVERS` (the scenario's ``dynamics`` key and ``--dynamics``).

=====================  ====================================================================
member                 meaning (k robots of the side)
=====================  ====================================================================
``from_team(team,      the reset: a mover at the team's start state (at rest), with the
scene, dt)``           team's limits, the scene's obstacles and planner settings
``positions``          (k, 2) current positions [m] (a copy)
``move(plan, sensed,    advance one Δt toward ``plan.goals`` inside ``plan.safe``;
known=, held=,         ``sensed`` (k, 2) [m] are the positions the plan was made from
stopped=)``            when sensing is imperfect (None: the true ones); ``known`` (k, k)
                       bool, whose committed plans robot i may use (None: all);
                       ``held`` (h, 3) [x, y, ρ] [m] static discs to keep clear of
                       (evaders out of the game); ``stopped`` (k,) bool robots out of
                       the game, which stay where they are (None: none)
``committed_points()`` (k, M, 2) points whose convex hull holds each robot's path
                       until it can be at rest [m] (its position when it stops at once)
``disturb(d)``         actuation noise: displace the robots by ``d`` (k, 2) [m]
``derivatives()``      the state beyond positions to record per sample, by trajectory
                       field name (``velocities`` (k, 2) [m/s], ``accelerations`` (k, 2)
                       [m/s²], ``headings`` (k,) [rad]); empty for the single integrator
``solver_stats()``     :class:`SolverStats` of the trial so far, or None (no solver)
=====================  ====================================================================
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from ..core import Plan
from ..world.scenario import DYNAMICS, Team, check_dynamics
from ..world.scene import Scene

__all__ = ["MOVERS", "Mover", "SolverStats", "make_mover"]


@dataclass(frozen=True)
class SolverStats:
    """A mover's planner statistics: each solve's own time per robot per step [ms] and
    the number of fallbacks to the committed (braking) plan."""

    solve_ms: tuple[float, ...] = ()
    fallbacks: int = 0

    def __add__(self, other: SolverStats) -> SolverStats:
        return SolverStats(self.solve_ms + other.solve_ms, self.fallbacks + other.fallbacks)

    def summary(self) -> dict[str, Any]:
        """``fallbacks``, and ``solve_ms_median`` / ``solve_ms_p95`` when anything was solved
        (the :class:`~encircle.metrics.Metrics` fields)."""
        if not self.solve_ms:
            return {"fallbacks": self.fallbacks}
        t = np.asarray(self.solve_ms)
        return {
            "solve_ms_median": float(np.median(t)),
            "solve_ms_p95": float(np.percentile(t, 95)),
            "fallbacks": int(self.fallbacks),
        }


@runtime_checkable
class Mover(Protocol):
    """One side's robots in motion (the table in the module docstring)."""

    name: ClassVar[str]

    @classmethod
    def from_team(cls, team: Team, scene: Scene, dt: float) -> Mover: ...

    @property
    def positions(self) -> np.ndarray: ...

    def move(
        self,
        plan: Plan,
        sensed: np.ndarray | None = None,
        *,
        known: np.ndarray | None = None,
        held: np.ndarray | None = None,
        stopped: np.ndarray | None = None,
    ) -> None: ...

    def committed_points(self) -> np.ndarray: ...

    def disturb(self, displacement: np.ndarray) -> None: ...

    def derivatives(self) -> dict[str, np.ndarray]: ...

    def solver_stats(self) -> SolverStats | None: ...


class _Movers(Mapping[str, "type[Mover]"]):
    """Movers by model name, each module imported on first use (the MPC pulls in its solvers)."""

    _where: ClassVar[dict[str, tuple[str, str]]] = {
        "single": (".clamp", "SingleIntegratorMover"),
        "triple": (".triple", "TripleIntegratorMover"),
        "unicycle": (".unicycle", "UnicycleMover"),
    }
    assert tuple(_where) == DYNAMICS

    def __getitem__(self, name: str) -> type[Mover]:
        module, attr = self._where[name]
        return getattr(importlib.import_module(module, __package__), attr)

    def __iter__(self) -> Iterator[str]:
        return iter(self._where)

    def __len__(self) -> int:
        return len(self._where)


#: The registered movers by dynamics name (the names of :data:`encircle.world.scenario.DYNAMICS`).
MOVERS: Mapping[str, type[Mover]] = _Movers()


def make_mover(dynamics: str, team: Team, scene: Scene, dt: float) -> Mover:
    """The mover of model ``dynamics`` for ``team`` at its start state."""
    return MOVERS[check_dynamics(dynamics)].from_team(team, scene, dt)
