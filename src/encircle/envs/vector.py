"""Vector environments: ``num_envs`` games stepped together, with autoreset.

Three front ends over one driver (:class:`VectorGame`) and one backend:

- :class:`EvaderVectorEnv` — ``gymnasium.vector.VectorEnv`` of
  :class:`~encircle.envs.gym_evader.EvaderEnv` (``gymnasium.make_vec("encircle/Evader-v0",
  num_envs=B)``): observations (B, size), actions (B, 2), rewards (B,);
- :class:`PursuitVectorEnv` — the same for the team task
  :class:`~encircle.envs.gym_pursuit.PursuitEnv` (``encircle/Pursuit-v0``): observations
  (B, n, size), actions (B, n, 2), rewards (B,) (the team's);
- :class:`BatchedParallelEnv` — PettingZoo's parallel API with batched values: any
  subset of the robots learning; every dictionary maps an agent to an array whose first
  axis is the sub-environment: observations (B, size), actions (B, 2), rewards,
  terminations, truncations (B,); ``infos[agent]`` holds ``outcome`` (B,) and
  ``collision`` (B,) arrays. ``agents`` never shrinks: sub-environments reset themselves.

Each sub-environment i is the single environment, transition for transition:

- seeding: ``reset(seed=s)`` seeds sub-environment i with s + i (a list gives one seed
  each; None keeps each one's generator, fresh entropy before any seed). An episode
  started with seed s is ``simulate(seed=s)``'s; every later episode of sub-environment i
  takes its seed from sub-environment i's generator — ``np.random.default_rng(s + i)``,
  one ``integers(2**31)`` per episode — exactly as the single environments'
  ``reset()`` without a seed does;
- autoreset: Gymnasium's modes (``metadata["autoreset_mode"]``). ``next-step`` (the
  default, as ``SyncVectorEnv``): the step that ends an episode returns its last
  observation; the next ``step`` call resets that sub-environment (its action is
  ignored; reward 0, not terminated, not truncated, no info). ``same-step``: the
  sub-environment resets within the ending step; the returned observation is the new
  episode's first, and ``infos["final_obs"]`` / ``infos["final_info"]`` hold the last
  (masks ``_final_obs``, ``_final_info``), as in ``SyncVectorEnv``;
- infos: Gymnasium's vector layout, ``infos["outcome"]`` (object array) and
  ``infos["collision"]`` with masks ``_outcome``, ``_collision`` for the sub-environments
  that stepped;
- ``EnvConfig(normalize=True)``: actions and observations (and ``state()``) in [-1, 1],
  as in the single environments (:mod:`encircle.envs.spaces`).

Backend
-------
``backend=`` of every front end: ``"auto"`` (the default) is the compiled
:class:`~encircle.envs.batched.BatchBackend` (the batched engine of
:mod:`encircle.batch`, no Python per sub-environment per step) where it covers the
configuration (:func:`~encircle.envs.batched.batch_coverage`: the single integrator
without uncertainty, the batch's strategies, the evader or the whole pursuer team
learning, ``safe_actions`` either way), else :class:`GameBatch`, B
:class:`~encircle.envs.game.PursuitGame` objects stepped one after the other;
``"batch"`` insists on the compiled one (an InputError says why a configuration is not
covered); ``"games"`` is the list of games. Both give the same transitions, bit for
bit. ``threads=`` (every front end, default None) sets the compiled backend's worker
threads: None uses every core numba sees (``NUMBA_NUM_THREADS``), or one while the
machine is busy (a 1-minute load average of at least twice that); either way a step of
fewer than :data:`~encircle.batch.world.STEP_SHARED` sub-environments per thread runs
in the calling thread (:func:`encircle.batch.world.step_threads`). Any object with this
interface can be passed instead:

==============================  ===========================================================
member                          meaning
==============================  ===========================================================
``num_envs``, ``learners``      B; the learning robots' names, in robot order (L of them)
``template``                    a :class:`PursuitGame` of the family (spaces and bounds)
``reset(index, seeds)``         start episode ``seeds[j]`` in sub-environment ``index[j]``
``step(velocities, index)``     one Δt of the sub-environments ``index``, learners
                                commanding ``velocities`` (B, L, 2) [m/s]
``positions``                   (B, R, 2) true positions [m] of the R = n + m robots
                                (pursuers, then the evaders)
``outcomes``                    (B,) int, index into ``encircle.sim.loop.OUTCOMES``; done
                                is ``outcomes != 0``
``observations``                (B, L, size) float32, raw (layout of :mod:`.game`)
``rewards``, ``rejected``       (B, L) of the last step (float64; bool)
``states()``                    (B, state size) float32, raw global states
==============================  ===========================================================
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..errors import InputError
from ..sim.loop import OUTCOMES
from .game import CAPTURED, ESCAPED, EVADER, EnvConfig, PursuitGame, pursuer_names
from .gym_pursuit import team_reward, team_spaces
from .spaces import Scaling

__all__ = ["BatchedParallelEnv", "EvaderVectorEnv", "GameBatch", "PursuitVectorEnv", "Transition", "VectorGame"]

TIMEOUT = OUTCOMES.index("timeout")
MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


BACKENDS = ("auto", "batch", "games")


def make_backend(backend, num_envs: int, scenario, learners, config: EnvConfig | None = None, threads=None):
    """The backend named by ``backend`` (module docstring): ``"auto"`` the compiled
    :class:`~encircle.envs.batched.BatchBackend` where it covers the configuration, else
    :class:`GameBatch`; ``"batch"`` the compiled one or an InputError saying why not;
    ``"games"`` :class:`GameBatch`; any other object is taken as a backend itself.
    ``threads``: the compiled backend's worker threads (module docstring)."""
    if not isinstance(backend, str):
        return backend
    if backend not in BACKENDS:
        raise InputError(f"backend: expected one of {', '.join(BACKENDS)} or a backend object, got {backend!r}")
    if backend == "games":
        return GameBatch(num_envs, scenario, learners, config)
    from .batched import BatchBackend, batch_coverage

    if backend == "auto":
        if isinstance(num_envs, bool) or not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise InputError(f"num_envs: expected a positive integer, got {num_envs!r}")
        if batch_coverage(PursuitGame(scenario, learners, config)) is not None:
            return GameBatch(num_envs, scenario, learners, config)
    return BatchBackend(num_envs, scenario, learners, config, threads=threads)


class GameBatch:
    """The reference backend: B :class:`PursuitGame` objects (module docstring)."""

    def __init__(self, num_envs: int, scenario, learners, config: EnvConfig | None = None):
        if isinstance(num_envs, bool) or not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise InputError(f"num_envs: expected a positive integer, got {num_envs!r}")
        self.games = [PursuitGame(scenario, learners, config) for _ in range(int(num_envs))]
        self.template = self.games[0]
        self.num_envs = B = len(self.games)
        self.learners = list(self.template.learners)
        L, R = len(self.learners), len(self.template.names)
        size = self.template.observation_bounds()[0].shape[0]
        self.positions = np.zeros((B, R, 2))
        self.outcomes = np.zeros(B, dtype=np.int64)
        self.observations = np.zeros((B, L, size), dtype=np.float32)
        self.rewards = np.zeros((B, L))
        self.rejected = np.zeros((B, L), dtype=bool)

    def _record(self, i: int) -> None:
        g = self.games[i]
        self.positions[i, : g.n] = g.pursuers
        self.positions[i, g.n :] = g.evaders
        self.outcomes[i] = g.outcome_code
        for j, name in enumerate(self.learners):
            self.observations[i, j] = g.observation(name)
            self.rejected[i, j] = g.rejected[name]

    def reset(self, index: np.ndarray, seeds: Sequence[int]) -> None:
        for i, seed in zip(index, seeds):
            self.games[i].reset(int(seed))
            self.rewards[i] = 0.0
            self._record(i)

    def step(self, velocities: np.ndarray, index: np.ndarray) -> None:
        for i in index:
            rewards = self.games[i].step({name: velocities[i, j] for j, name in enumerate(self.learners)})
            self.rewards[i] = [rewards[name] for name in self.learners]
            self._record(i)

    def states(self) -> np.ndarray:
        return np.stack([g.state() for g in self.games])


@dataclass(frozen=True, eq=False)
class Transition:
    """One vector step. observations : (B, L, size), as the learners see them;
    rewards : (B, L); terminated, truncated : (B,); stepped : (B,) the sub-environments
    that stepped (the others were reset, next-step mode); outcomes : (B,) codes after the
    step; rejected : (B, L); final : (B,) sub-environments reset within this step
    (same-step mode), whose last observations are ``final_observations`` (B, L, size)."""

    observations: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    stepped: np.ndarray
    outcomes: np.ndarray
    rejected: np.ndarray
    final: np.ndarray
    final_observations: np.ndarray | None


class VectorGame:
    """Seeding, autoreset and normalisation of B games over a backend (module docstring)."""

    def __init__(self, backend, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP):
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise InputError(
                f"autoreset_mode: expected one of {', '.join(m.value for m in MODES)}, got {autoreset_mode!r}"
            ) from None
        if mode not in MODES:
            raise InputError(f"autoreset_mode: expected one of {', '.join(m.value for m in MODES)}, got {mode.value!r}")
        self.mode = mode
        self.backend = backend
        self.num_envs = backend.num_envs
        self.learners = list(backend.learners)
        self.scaling = Scaling(backend.template)
        self._scale = self.scaling.scale(self.learners)[None, :, None]
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._pending = np.zeros(self.num_envs, dtype=bool)  # next-step: reset these at the next step
        self._started = False

    def _next_seed(self, i: int) -> int:
        rng = self._rngs[i]
        if rng is None:
            rng = self._rngs[i] = seeding.np_random()[0]
        return int(rng.integers(2**31))

    def reset(self, seed: int | Sequence[int | None] | None = None) -> np.ndarray:
        """Start every sub-environment; returns the observations (B, L, size)."""
        B = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * B
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(B)]
        else:
            seeds = list(seed)
            if len(seeds) != B:
                raise InputError(f"seed: expected {B} seeds (one per sub-environment), got {len(seeds)}")
        episodes = []
        for i, s in enumerate(seeds):
            if s is None:
                episodes.append(self._next_seed(i))
            else:
                if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
                    raise InputError(f"seed[{i}]: expected a non-negative integer, got {s!r}")
                self._rngs[i] = seeding.np_random(int(s))[0]
                episodes.append(int(s))
        self.backend.reset(np.arange(B), episodes)
        self._pending[:] = False
        self._started = True
        return self.scaling.observation(self.backend.observations)

    def _reset_some(self, mask: np.ndarray) -> None:
        index = np.flatnonzero(mask)
        if index.size:
            self.backend.reset(index, [self._next_seed(i) for i in index])

    def step(self, actions) -> Transition:
        """One step of every sub-environment; ``actions`` (B, L, 2) as the learners see them."""
        if not self._started:
            raise RuntimeError("step() before reset(); call reset() first")
        B, L = self.num_envs, len(self.learners)
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (B, L, 2):
            raise InputError(f"actions: expected shape {(B, L, 2)} (sub-environments, learners, 2), got {a.shape}")
        velocities = a * self._scale
        if self.mode == AutoresetMode.NEXT_STEP:
            stepped = ~self._pending
        else:
            stepped = np.ones(B, dtype=bool)
        bad = stepped & ~np.isfinite(velocities).all(axis=(1, 2))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            j = int(np.flatnonzero(~np.isfinite(velocities[i]).all(axis=1))[0])
            raise InputError(f"actions[{i}] ({self.learners[j]}): not finite: {a[i, j].tolist()}")
        backend = self.backend
        backend.step(velocities, np.flatnonzero(stepped))
        outcomes = backend.outcomes.copy()
        rewards = np.where(stepped[:, None], backend.rewards, 0.0)
        rejected = backend.rejected & stepped[:, None]
        terminated = stepped & ((outcomes == CAPTURED) | (outcomes == ESCAPED))
        truncated = stepped & (outcomes == TIMEOUT)
        done = terminated | truncated
        final = np.zeros(B, dtype=bool)
        final_obs = None
        if self.mode == AutoresetMode.NEXT_STEP:
            self._reset_some(self._pending)
            self._pending = done
        else:
            final = done
            if final.any():
                final_obs = self.scaling.observation(backend.observations.copy())
                self._reset_some(final)
        return Transition(
            self.scaling.observation(backend.observations.copy()),
            rewards,
            terminated,
            truncated,
            stepped,
            outcomes,
            rejected,
            final,
            final_obs,
        )

    def states(self) -> np.ndarray:
        """(B, state size): every sub-environment's global state, as the learners see it."""
        return self.scaling.state(self.backend.states())


_OUTCOME_NAMES = np.array(OUTCOMES, dtype=object)


def _outcome_names(codes: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(B,) object: the outcome's name where ``mask``, else None."""
    names = np.full(codes.shape[0], None, dtype=object)
    names[mask] = _OUTCOME_NAMES[codes[mask]]
    return names


def _step_infos(mask: np.ndarray, outcomes: np.ndarray, collision: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector infos of ``{"outcome": ..., "collision": ...}`` for the masked ones."""
    if not mask.any():
        return {}
    collision = np.where(mask.reshape((-1,) + (1,) * (collision.ndim - 1)), collision, False)
    return {
        "outcome": _outcome_names(outcomes, mask),
        "_outcome": mask.copy(),
        "collision": collision,
        "_collision": mask.copy(),
    }


class _GymVector(VectorEnv):
    """The Gymnasium front end; subclasses pick the learners and the shapes."""

    def __init__(self, num_envs, scenario, learners, config, autoreset_mode, render_mode, backend, threads):
        if render_mode is not None:
            raise InputError(f"render_mode: the vector environments do not render, got {render_mode!r}")
        backend = make_backend(backend, num_envs, scenario, learners, config, threads)
        self.vector = VectorGame(backend, autoreset_mode)
        self.num_envs = self.vector.num_envs
        self.render_mode = None
        self.metadata = {"autoreset_mode": self.vector.mode, "render_modes": []}
        self.single_state_space = self.vector.scaling.state_space()
        self.state_space = batch_space(self.single_state_space, self.num_envs)

    def _shape(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _reward(self, rewards: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _collision(self, rejected: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _actions(self, actions) -> np.ndarray:
        raise NotImplementedError

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        obs = self.vector.reset(seed)
        return self._shape(obs), {}

    def step(self, actions):
        t = self.vector.step(self._actions(actions))
        collision = self._collision(t.rejected)
        infos = _step_infos(t.stepped & ~t.final, t.outcomes, collision)
        if t.final.any():
            assert t.final_observations is not None
            final_obs = np.full(self.num_envs, None, dtype=object)
            last = self._shape(t.final_observations)
            for i in np.flatnonzero(t.final):
                final_obs[i] = last[i]
            infos["final_obs"], infos["_final_obs"] = final_obs, t.final.copy()
            infos["final_info"] = _step_infos(t.final, t.outcomes, collision)
            infos["_final_info"] = t.final.copy()
        return self._shape(t.observations), self._reward(t.rewards), t.terminated, t.truncated, infos

    def state(self) -> np.ndarray:
        """(B, state size): every sub-environment's global state (layout in :mod:`.game`)."""
        return self.vector.states()


class EvaderVectorEnv(_GymVector):
    """B :class:`~encircle.envs.gym_evader.EvaderEnv` stepped together (module docstring).

    backend : ``"auto"`` (the compiled backend where it covers the configuration, else
    the list of games), ``"batch"``, ``"games"``, or a backend object (module docstring).
    threads : the compiled backend's worker threads (None: every core; module docstring).
    """

    def __init__(
        self,
        num_envs: int = 1,
        scenario="forest",
        config: EnvConfig | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        backend="auto",
        threads: int | None = None,
    ):
        super().__init__(num_envs, scenario, (EVADER,), config, autoreset_mode, render_mode, backend, threads)
        scaling = self.vector.scaling
        self.single_observation_space = scaling.observation_space()
        self.single_action_space = scaling.action_space(EVADER)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def _shape(self, x):
        return x[:, 0]

    def _reward(self, rewards):
        return rewards[:, 0].copy()

    def _collision(self, rejected):
        return rejected[:, 0]

    def _actions(self, actions):
        a = np.asarray(actions)
        if a.shape != (self.num_envs, 2):
            raise InputError(f"actions: expected shape ({self.num_envs}, 2), got {a.shape}")
        return a[:, None, :]


class PursuitVectorEnv(_GymVector):
    """B :class:`~encircle.envs.gym_pursuit.PursuitEnv` stepped together (module docstring)."""

    def __init__(
        self,
        num_envs: int = 1,
        scenario="forest",
        config: EnvConfig | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        backend="auto",
        threads: int | None = None,
    ):
        pursuers = pursuer_names(scenario, config)
        super().__init__(num_envs, scenario, pursuers, config, autoreset_mode, render_mode, backend, threads)
        self.single_observation_space, self.single_action_space = team_spaces(self.vector.scaling, pursuers)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def _shape(self, x):
        return x

    def _reward(self, rewards):
        return team_reward(rewards)

    def _collision(self, rejected):
        return rejected

    def _actions(self, actions):
        return actions


class BatchedParallelEnv:
    """PettingZoo's parallel API over B sub-environments (module docstring for shapes).

    >>> from encircle.envs.vector import BatchedParallelEnv
    >>> env = BatchedParallelEnv(8, "forest", ["pursuer_0", "evader_0"])   # doctest: +SKIP
    >>> obs, infos = env.reset(seed=0)          # obs["evader_0"].shape == (8, size)  # doctest: +SKIP
    """

    def __init__(
        self,
        num_envs: int = 1,
        scenario="forest",
        learners=(EVADER,),
        config: EnvConfig | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        backend="auto",
        threads: int | None = None,
    ):
        backend = make_backend(backend, num_envs, scenario, learners, config, threads)
        self.vector = VectorGame(backend, autoreset_mode)
        self.num_envs = self.vector.num_envs
        self.metadata: dict[str, Any] = {
            "name": "encircle_batched_v0",
            "is_parallelizable": True,
            "autoreset_mode": self.vector.mode,
        }
        self.possible_agents = list(self.vector.learners)
        self.agents = list(self.possible_agents)
        scaling = self.vector.scaling
        self._observation_space = {a: scaling.observation_space() for a in self.possible_agents}
        self._action_space = {a: scaling.action_space(a) for a in self.possible_agents}
        self.state_space = scaling.state_space()

    def observation_space(self, agent):
        """One sub-environment's observation space of ``agent`` (values carry a leading B axis)."""
        return self._observation_space[agent]

    def action_space(self, agent):
        """One sub-environment's action space of ``agent`` (actions carry a leading B axis)."""
        return self._action_space[agent]

    def _split(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        return {a: obs[:, j] for j, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        obs = self.vector.reset(seed)
        return self._split(obs), {a: {} for a in self.possible_agents}

    def step(self, actions: dict[str, np.ndarray]):
        B = self.num_envs
        stacked = np.zeros((B, len(self.possible_agents), 2))
        for j, a in enumerate(self.possible_agents):
            if a in actions:
                stacked[:, j] = np.asarray(actions[a], dtype=np.float64).reshape(B, 2)
        unknown = sorted(set(actions) - set(self.possible_agents))
        if unknown:
            raise InputError(f"actions: {unknown[0]!r} is not an agent (agents: {', '.join(self.possible_agents)})")
        t = self.vector.step(stacked)
        obs = self._split(t.observations)
        rewards = {a: t.rewards[:, j].copy() for j, a in enumerate(self.possible_agents)}
        terminations = {a: t.terminated.copy() for a in self.possible_agents}
        truncations = {a: t.truncated.copy() for a in self.possible_agents}
        infos = {
            a: _step_infos(t.stepped & ~t.final, t.outcomes, t.rejected[:, j])
            | ({"final_obs": t.final_observations[:, j], "_final_obs": t.final.copy()} if t.final.any() else {})
            for j, a in enumerate(self.possible_agents)
        }
        if t.final.any():
            for j, a in enumerate(self.possible_agents):
                infos[a]["final_info"] = _step_infos(t.final, t.outcomes, t.rejected[:, j])
        return obs, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """(B, state size): every sub-environment's global state."""
        return self.vector.states()

    def close(self) -> None:
        pass
