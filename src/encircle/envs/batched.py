"""The compiled backend of the vector environments: B games stepped by the batched engine.

:class:`BatchBackend` implements the backend interface of :mod:`encircle.envs.vector`
over :class:`encircle.batch.BatchWorld`. A step of the sub-environments is one compiled
call, :func:`encircle.envs.fused.step_envs`: both sides' plans and moves, the game's
rejection of a learner's colliding move, the events, every learner's observation and
reward, in parallel over the sub-environments. A reset of k sub-environments rewrites
their rows in place (:mod:`encircle.batch.slots`): for a seeded built-in family
(``fig5``, ``forest-random``, ``large-world``, ``open``) in compiled code, one call per
sub-environment, the layout drawn by the builder's own sampler from the episode's seed;
then one compiled call (:func:`~encircle.envs.fused.start_envs`) gives their first
observations. The global states are :func:`~encircle.envs.game.global_state`. No
Python runs per sub-environment per step.

What it covers (:func:`batch_coverage`; anything else is the list of games,
:class:`~encircle.envs.vector.GameBatch`):

- the single integrator, perfect sensing and actuation (no ``uncertainty``), one evader;
- the strategies :func:`encircle.batch.coverage` covers (every built-in pursuer but
  ``blockade``, every built-in evader but a trained ``policy``);
- as learners the evader alone, or the whole pursuer team (with ``safe_actions=True``
  not a raw projected law — ``greedy``, ``sh`` or ``am`` with ``safe: false`` — which
  has no safe polygon to project into), or nobody;
- ``safe_actions`` either way: with True the learners' targets are projected into their
  safe polygons; either way a learner's move that ends overlapping an obstacle or a
  pursuer is put back, with the collision penalty, as the game does.

Every sub-environment is then the game, transition for transition: the same
observations (float32, bit for bit), rewards, outcomes and states for the same seeds
(``tests/test_envs_vector.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..batch import BatchTrial, BatchWorld, coverage
from ..batch import kernels as BK
from ..batch.world import LEARNERS, step_threads
from ..errors import InputError
from ..settings import number
from ..sim.loop import NON_FINITE, team_strategy
from ..strategies.safety import ProjectedPursuer
from .fused import start_envs, step_envs, step_envs_serial
from .game import EVADER, EnvConfig, PursuitGame, global_state, obstacle_state

__all__ = ["BatchBackend", "batch_coverage"]


def _side(game: PursuitGame) -> str | None:
    """The BatchWorld's ``learners`` for the game's learners, or None."""
    learners, names = game.learners, game.names
    if not learners:
        return "none"
    if learners == [EVADER]:
        return "evader"
    if learners == names[: game.n]:
        return "pursuers"
    return None


def batch_coverage(game: PursuitGame) -> str | None:
    """None when :class:`BatchBackend` runs ``game``'s configuration exactly as the game
    does, else a one-line reason it does not (module docstring)."""
    cfg = game.config
    side = _side(game)
    if side is None:
        return f"learners {', '.join(game.learners)}: the batch runs the evader or the whole pursuer team learning"
    sc = game.scenario
    trial = BatchTrial(
        sc, 0, cfg.pursuers, cfg.evader, dict(cfg.pursuer_params), dict(cfg.evader_params), cfg.max_time, cfg.dynamics
    )
    why = coverage(trial)
    if why is not None:
        return why
    if side == "pursuers" and cfg.safe_actions:
        p = team_strategy(cfg.pursuers, sc.pursuers, "pursuer", dict(cfg.pursuer_params))
        if isinstance(p, ProjectedPursuer) and not p.params.safe:
            return f"pursuers {p.name!r} with safe: false learning: the raw law has no safe polygon to project into"
    return None


class BatchBackend:
    """B games in the batched engine (module docstring); the backend interface of
    :mod:`encircle.envs.vector`.

    threads : worker threads of the compiled step (None: every core numba sees, one on a
    busy machine; :func:`encircle.batch.world.step_threads` chooses per step from the
    number stepping and the load). A step of fewer than
    :data:`~encircle.batch.world.STEP_SHARED` sub-environments per thread runs in the
    calling thread (waking threads costs more than it saves there).
    A configuration :func:`batch_coverage` refuses is an InputError naming the reason.
    """

    def __init__(self, num_envs: int, scenario, learners, config: EnvConfig | None = None, threads: int | None = None):
        if isinstance(num_envs, bool) or not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise InputError(f"num_envs: expected a positive integer, got {num_envs!r}")
        self.template = game = PursuitGame(scenario, learners, config)
        why = batch_coverage(game)
        if why is not None:
            raise InputError(f"backend 'batch': not covered: {why}")
        cfg = self.config = game.config
        side = _side(game)
        assert side is not None
        if threads is not None:
            threads = number(threads, "threads", integer=True, positive=True)
        self.threads = threads
        self.world = BatchWorld(
            scenario,
            learners=side,
            pursuers=cfg.pursuers,
            evader=cfg.evader,
            pursuer_params=dict(cfg.pursuer_params),
            evader_params=dict(cfg.evader_params),
            scenario_params=dict(cfg.scenario_params),
            max_time=cfg.max_time,
            threads=threads,
        )
        self._learner = LEARNERS[side]
        self.num_envs = B = int(num_envs)
        self.learners = list(game.learners)
        L, R = len(self.learners), len(game.names)
        n = R - 1
        rows = [n if name == EVADER else game.names.index(name) for name in self.learners]
        self._rows = np.array(rows, dtype=np.int64)
        low, high = game.observation_bounds()
        self._low, self._high = low.astype(np.float64), high.astype(np.float64)
        self._state_low, self._state_high = (b.astype(np.float64) for b in game.state_bounds())
        self._terms = cfg.rewards.terms
        size = low.shape[0]
        self.positions = np.zeros((B, R, 2))
        self.outcomes = np.zeros(B, dtype=np.int64)
        self.observations = np.zeros((B, L, size), dtype=np.float32)
        self.rewards = np.zeros((B, L))
        self.rejected = np.zeros((B, L), dtype=bool)
        self._velocity = np.zeros((B, R, 2))
        self._actions = np.zeros((B, max(L, 1), 2))
        self._obstacle_state = np.zeros((B, game.state_obstacles, 1 + 2 * game.state_vertices))

    # -- the interface ------------------------------------------------------------------
    def reset(self, index: np.ndarray, seeds: Sequence[int]) -> None:
        index = np.asarray(index, dtype=np.int64)
        seeds = [int(s) for s in seeds]
        world = self.world
        if world.size == 0 or (index.size == self.num_envs and np.array_equal(index, np.arange(self.num_envs))):
            if index.size != self.num_envs:
                raise RuntimeError("the first reset starts every sub-environment")
            world.reset(seeds)
        else:
            world.reset(seeds, which=index)
        p = world.packed
        assert p is not None
        bad = start_envs(
            index, p.pursuers, p.evader, p.fstate, p.istate, p.ints, p.world, p.packed, p.obstacle_start, self._rows,
            self.config.obstacle_slots, self._low, self._high, self._velocity, self.observations, self.rejected,
            self.rewards, self.positions, self.outcomes, self._obstacle_state,
        )  # fmt: skip
        if bad >= 0:
            g, i = self.template, int(index[bad])
            obstacle_state(world.scenario(i).obstacles, g.state_obstacles, g.state_vertices, seeds[bad])  # raises
            raise AssertionError(f"sub-environment {i}: its obstacles do not fit the global state")

    def step(self, velocities: np.ndarray, index: np.ndarray) -> None:
        index = np.asarray(index, dtype=np.int64)
        world, p = self.world, self.world.packed
        assert p is not None
        running = p.istate[:, BK.CODE] == 0
        stepped = np.zeros(self.num_envs, dtype=bool)
        stepped[index] = True
        if (running & ~stepped).any():
            i = int(np.flatnonzero(running & ~stepped)[0])
            raise RuntimeError(f"sub-environment {i} is running but not stepped; the batch steps every running one")
        index = index[running[index]]
        if self._rows.size:
            self._actions[:] = velocities
        step = step_envs if step_threads(index.size, self.threads) > 1 else step_envs_serial
        step(
            index, *p.args(), self._learner, self._actions, self.config.safe_actions, self._rows,
            self.config.obstacle_slots, self._low, self._high, self._terms, self.config.rewards.shaped,
            self._velocity, self.observations, self.rejected, self.rewards, self.positions, self.outcomes,
        )  # fmt: skip
        codes = self.outcomes[index]
        if (codes == NON_FINITE).any():
            i = int(index[np.flatnonzero(codes == NON_FINITE)[0]])
            raise RuntimeError(f"sub-environment {i} (seed {world.seeds[i]}): a position became non-finite")

    def states(self) -> np.ndarray:
        p = self.world.packed
        assert p is not None
        left = 1.0 - p.istate[:, BK.STEP] / p.ints[:, BK.MAX_STEPS]
        return global_state(
            self.positions, self._velocity, p.fstate[:, BK.D_E], left, self._obstacle_state,
            self._state_low, self._state_high,
        )  # fmt: skip
