"""The compiled backend of the vector environments: B games stepped by the batched engine.

:class:`BatchBackend` implements the backend interface of :mod:`encircle.envs.vector`
over :class:`encircle.batch.BatchWorld`: each step of every sub-environment is one call
of the compiled loop (:func:`encircle.batch.kernels.step_trials`) and one of
:func:`encircle.envs.kernels.observe_trials` (every learner's observation by
:func:`~encircle.envs.kernels.observation_table`, and the game's rejection test
:func:`~encircle.envs.kernels.overlaps`), in parallel over the sub-environments; the
rewards are :func:`~encircle.envs.game.step_rewards` on (B, L) arrays and the global
states :func:`~encircle.envs.game.global_state`. No Python runs per sub-environment
per step; a reset builds the new episodes' scenarios and strategies in Python, as the
games do.

What it covers (:func:`batch_coverage`; anything else is the list of games,
:class:`~encircle.envs.vector.GameBatch`):

- the single integrator, perfect sensing and actuation (no ``uncertainty``), one evader;
- the strategies :func:`encircle.batch.coverage` covers (every built-in pursuer but
  ``blockade``, every built-in evader but a trained ``policy``);
- as learners the evader alone, or the whole pursuer team (then not a raw projected
  law — ``greedy``, ``sh`` or ``am`` with ``safe: false`` — which has no safe polygon
  to project into), or nobody;
- ``EnvConfig(safe_actions=True)``: learners' moves projected into their safe polygons.
  The projection keeps a learner collision-free, so the game never rejects its move;
  the backend still runs the game's test on every learner after every step and raises
  RuntimeError, naming the sub-environment and its seed, if a move would have been
  rejected (the game would have put the robot back; the batch cannot).

Every sub-environment is then the game, transition for transition: the same
observations (float32, bit for bit), rewards, outcomes and states for the same seeds
(``tests/test_envs_vector.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from ..batch import BatchTrial, BatchWorld, coverage
from ..batch import kernels as BK
from ..batch.world import STEP_SHARED
from ..errors import InputError
from ..sim.loop import NON_FINITE, team_strategy
from ..strategies.safety import ProjectedPursuer
from .game import EVADER, EnvConfig, PursuitGame, global_state, obstacle_state, step_rewards
from .kernels import observe_trials, observe_trials_serial

__all__ = ["BatchBackend", "batch_coverage"]


def _side(game: PursuitGame) -> str | None:
    """The BatchWorld's ``learners`` for the game's learners, or None."""
    learners, names = game.learners, game.names
    if not learners:
        return "none"
    if learners == [EVADER]:
        return "evader"
    if learners == names[:-1]:
        return "pursuers"
    return None


def batch_coverage(game: PursuitGame) -> str | None:
    """None when :class:`BatchBackend` runs ``game``'s configuration exactly as the game
    does, else a one-line reason it does not (module docstring)."""
    cfg = game.config
    side = _side(game)
    if side is None:
        return f"learners {', '.join(game.learners)}: the batch runs the evader or the whole pursuer team learning"
    if side != "none" and not cfg.safe_actions:
        return "safe_actions=False: the batch projects learners' moves (safe_actions=True), it never rejects them"
    sc = game.scenario
    trial = BatchTrial(
        sc, 0, cfg.pursuers, cfg.evader, dict(cfg.pursuer_params), dict(cfg.evader_params), cfg.max_time, cfg.dynamics
    )
    why = coverage(trial)
    if why is not None:
        return why
    if side == "pursuers":
        p = team_strategy(cfg.pursuers, sc.pursuers, "pursuer", dict(cfg.pursuer_params))
        if isinstance(p, ProjectedPursuer) and not p.params.safe:
            return f"pursuers {p.name!r} with safe: false learning: the raw law has no safe polygon to project into"
    return None


class BatchBackend:
    """B games in the batched engine (module docstring); the backend interface of
    :mod:`encircle.envs.vector`.

    threads : worker threads of the compiled loops (None: every core).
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
        self.num_envs = B = int(num_envs)
        self.learners = list(game.learners)
        L, R = len(self.learners), len(game.names)
        n = R - 1
        rows = [n if name == EVADER else game.names.index(name) for name in self.learners]
        self._rows = np.array(rows, dtype=np.int64)
        self._evader = np.array([name == EVADER for name in self.learners])
        low, high = game.observation_bounds()
        self._low, self._high = low.astype(np.float64), high.astype(np.float64)
        self._state_low, self._state_high = (b.astype(np.float64) for b in game.state_bounds())
        size = low.shape[0]
        self.positions = np.zeros((B, R, 2))
        self.outcomes = np.zeros(B, dtype=np.int64)
        self.observations = np.zeros((B, L, size), dtype=np.float32)
        self.rewards = np.zeros((B, L))
        self.rejected = np.zeros((B, L), dtype=bool)
        self._velocity = np.zeros((B, R, 2))
        self._worlds = np.zeros((B, 4))
        self._dt = np.zeros(B)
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
        g = self.template
        for i, seed in zip(index, seeds):
            sc = world.scenario(int(i))
            self._worlds[i] = sc.world.as_array()
            self._dt[i] = sc.dt
            self._obstacle_state[i] = obstacle_state(sc.obstacles, g.state_obstacles, g.state_vertices, seed)
        self._velocity[index] = 0.0
        self.rewards[index] = 0.0
        self._sync(index, check=False)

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
        P0, e0 = p.pursuers[index].copy(), p.evader[index].copy()
        shaped = self.config.rewards.shaped
        before = (self._capture_distance(P0, e0), p.fstate[index, BK.D_E].copy()) if shaped else (0.0, 0.0)
        if world.learners == "none":
            world.step()
        elif world.learners == "evader":
            world.step(velocities[:, :1])
        else:
            world.step(velocities)
        p = world.packed
        assert p is not None
        P, e = p.pursuers[index], p.evader[index]
        dt = self._dt[index, None]
        self._velocity[index, :-1] = (P - P0) / dt[:, :, None]
        self._velocity[index, -1] = (e - e0) / dt
        self._sync(index, check=True)
        codes = self.outcomes[index]
        if (codes == NON_FINITE).any():
            i = int(index[np.flatnonzero(codes == NON_FINITE)[0]])
            raise RuntimeError(f"sub-environment {i} (seed {world.seeds[i]}): a position became non-finite")
        if self.rejected[index].any():
            j = int(np.flatnonzero(self.rejected[index].any(axis=1))[0])
            i = int(index[j])
            raise RuntimeError(
                f"sub-environment {i} (seed {world.seeds[i]}): a projected move of "
                f"{self.learners[int(np.flatnonzero(self.rejected[i])[0])]} overlaps; the game would reject it"
            )
        after = (self._capture_distance(P, e), p.fstate[index, BK.D_E].copy()) if shaped else (0.0, 0.0)
        self.rewards[index] = step_rewards(
            self.config.rewards,
            self._evader[None, :],
            codes[:, None],
            self.rejected[index],
            (np.asarray(before[0])[..., None], np.asarray(after[0])[..., None]),
            (np.asarray(before[1])[..., None], np.asarray(after[1])[..., None]),
        )

    def states(self) -> np.ndarray:
        p = self.world.packed
        assert p is not None
        left = 1.0 - p.istate[:, BK.STEP] / p.ints[:, BK.MAX_STEPS]
        return global_state(
            self.positions, self._velocity, p.fstate[:, BK.D_E], left, self._obstacle_state,
            self._state_low, self._state_high,
        )  # fmt: skip

    # -- helpers ------------------------------------------------------------------------
    @staticmethod
    def _capture_distance(P: np.ndarray, e: np.ndarray) -> np.ndarray:
        """(k,) d_c = min_i ‖p_i − p_e‖ (Eq. 2), as :attr:`PursuitGame.capture_distance`."""
        d = P - e[:, None, :]
        return np.sqrt((d * d).sum(axis=2)).min(axis=1)

    def _sync(self, index: np.ndarray, check: bool) -> None:
        """Positions, outcomes, observations and rejections of the trials ``index``."""
        p = self.world.packed
        assert p is not None
        self.positions[index, :-1] = p.pursuers[index]
        self.positions[index, -1] = p.evader[index]
        self.outcomes[index] = p.istate[index, BK.CODE]
        if index.size == 0:
            return
        threads = numba.get_num_threads()
        observe = observe_trials if threads > 1 and index.size / threads >= STEP_SHARED else observe_trials_serial
        observe(
            index, p.pursuers, p.evader, self._velocity, p.packed, p.obstacle_start, self.config.obstacle_slots,
            self._worlds, p.fstate[:, BK.D_E], p.istate[:, BK.STEP], p.ints[:, BK.MAX_STEPS], self._low, self._high,
            self._rows, p.radii, p.evader_radii, check, self.observations, self.rejected,
        )  # fmt: skip
