"""The pursuit–evasion game behind the PettingZoo and Gymnasium adapters.

:class:`PursuitGame` holds the rules of a learning game: who learns, their actions,
rewards and observations. The world itself — seeding, sensing, movers, recording and
the events — is :class:`encircle.sim.loop.World`, the loop :func:`encircle.simulate`
steps too, so an episode whose learning agents command
:meth:`PursuitGame.default_velocity` reproduces ``simulate`` (same capture step,
same positions), and an episode without learners *is* ``simulate``. The API adapters
(:mod:`.parallel`, :mod:`.gym_evader`) only translate dictionaries and spaces.

Robots are named ``pursuer_0`` … ``pursuer_{n-1}`` and ``evader_0``. Any subset of them
can be *learners*: each step a learner commands a velocity; every other robot follows
its side's strategy.

Action of a learner: ``(vx, vy)`` [m/s] in the world frame, the desired velocity,
float32. Its norm is clipped to the robot's top speed, and the robot moves
``v·Δt`` (the world box is no wall: as in ``simulate``, pursuers may leave it). With
``safe_actions=True`` the target is projected into the robot's safe polygon from the
OA-ECBVC plan (pursuers) or the evader's own cell (evader), which makes every learner
collision-free by construction (ALGORITHM.md §3). Default ``False``: a learner's move
that would end inside an obstacle, or overlapping a pursuer, is rejected (the robot
stays put) and costs it the ``collision`` penalty. With dynamics other than ``single``
the learner's target is the mover's goal, and the mover (which keeps every robot in
its safe polygon) decides the motion.

A scenario's ``uncertainty`` applies as in ``simulate``: the strategies of the
non-learning robots plan on the sensed positions; learners observe the true ones.

Observation of robot a (float32, world axes, metres and seconds), in this order:

======================  =====  ========================================================
entries                 size   meaning
======================  =====  ========================================================
own position            2      (x, y) of a in the world frame [m]
own velocity            2      (vx, vy) of a's last step [m/s]
others                  2n     (Δx, Δy) = p_b − p_a of every other robot b [m]: the
                               other pursuers in index order, then the evader; for the
                               evader, the n pursuers
nearest obstacles       3s     for the s = ``obstacle_slots`` nearest obstacles, the
                               closest point q − p_a (Δx, Δy) [m] and a flag 1 (0 and
                               zeros for an empty slot, fewer than s obstacles)
walls                   4      x − x_min, x_max − x, y − y_min, y_max − y of the world
                               box [m]
encirclement distance   1      d_e (Eq. 1) [m], negative when the evader is encircled
time left               1      fraction of ``max_time`` left, in [0, 1]
======================  =====  ========================================================

Every entry is clipped to the observation space's finite bounds (±2 world diagonals).

Rewards (:class:`Rewards`, per step, per learner; defaults in brackets): capture —
``+capture`` [10] to each pursuer, ``−capture`` to the evader; escape — ``+escape`` [10]
to the evader, ``−escape`` to each pursuer; ``−collision`` [1] to a learner whose move
was rejected; time — ``−step`` [0.01] to each pursuer and ``+step`` to the evader every
step. Capture and escape terminate the episode; reaching ``max_time`` truncates it.

Shaping by progress (off by default: both weights 0), for the step from sample k to
k + 1, with d_c = min_i ‖p_i − p_e‖ (Eq. 2) and d_e the encirclement distance (Eq. 1),
both of the true positions::

    shaping = capture_progress · (d_c,k − d_c,k+1) + encircle_progress · (d_e,k − d_e,k+1)

``+shaping`` to each pursuer and ``−shaping`` to the evader (:func:`step_rewards`).
It is potential-based (Φ = −capture_progress·d_c − encircle_progress·d_e, undiscounted),
so over an episode it adds Φ(end) − Φ(start) and leaves the game's optimal play alone.

Global state (:meth:`PursuitGame.state`, float32, for centralised critics), in order:
every robot's position (pursuers, then the evader) 2(n + 1) [m]; their velocities
2(n + 1) [m/s]; d_e [m]; the fraction of time left; then M = ``state_obstacles`` slots of
(flag, K vertices (x, y) [m]) with K = ``state_vertices``: flag 1 and the obstacle's
vertices in CCW order, padded by repeating the last vertex (the same polygon); flag 0 and
zeros for an empty slot. Clipped to :meth:`PursuitGame.state_bounds`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..cells import project_into
from ..control.clamp import SingleIntegratorMover, clamped_step
from ..core import Plan
from ..dynamics import single
from ..errors import InputError, unknown_name
from ..sim.loop import OUTCOMES, World, team_strategy
from ..sim.trajectory import Trajectory
from ..strategies.base import Strategy
from ..world.builtin import MAX_GENERATED_VERTICES
from ..world.loader import load_scenario
from ..world.scenario import Scenario
from ..world.scene import Scene
from .kernels import observation_table, overlaps

__all__ = [
    "EVADER",
    "EnvConfig",
    "PursuitGame",
    "Rewards",
    "checked_config",
    "episode_scenario",
    "global_state",
    "observations",
    "obstacle_state",
    "pursuer_names",
    "robot_names",
    "step_rewards",
    "time_left",
]

EVADER = "evader_0"

#: Indices into :data:`encircle.sim.loop.OUTCOMES`.
CAPTURED, ESCAPED = OUTCOMES.index("captured"), OUTCOMES.index("escaped")


@dataclass(frozen=True)
class Rewards:
    """Reward terms (see the module docstring for who gets what)."""

    capture: float = 10.0  # [-] pursuers +, evader −
    escape: float = 10.0  # [-] evader +, pursuers −
    collision: float = 1.0  # [-] penalty for a rejected (colliding) move
    step: float = 0.01  # [-] per step: pursuers −, evader +
    capture_progress: float = 0.0  # [1/m] weight of the progress in d_c (module docstring)
    encircle_progress: float = 0.0  # [1/m] weight of the progress in d_e

    def __post_init__(self):
        for name in ("capture", "escape", "collision", "step", "capture_progress", "encircle_progress"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"rewards.{name}: expected a finite number, got {value!r}")

    @property
    def shaped(self) -> bool:
        return self.capture_progress != 0.0 or self.encircle_progress != 0.0


def step_rewards(rewards: Rewards, evader, outcome, rejected, d_c, d_e) -> np.ndarray:
    """The rewards of one step (module docstring), for any batch shape.

    evader : bool, whether the learner is the evader; outcome : index into
    :data:`~encircle.sim.loop.OUTCOMES` after the step; rejected : bool, the learner's
    move was rejected; d_c, d_e : pairs (before, after) [m] of the true d_c and d_e.
    All broadcast together; returns float64.
    """
    sign = np.where(evader, -1.0, 1.0)
    outcome = np.asarray(outcome)
    r = -sign * rewards.step
    r = r + np.where(outcome == CAPTURED, sign * rewards.capture, 0.0)
    r = r - np.where(outcome == ESCAPED, sign * rewards.escape, 0.0)
    r = r - np.where(rejected, rewards.collision, 0.0)
    if rewards.shaped:
        (c0, c1), (e0, e1) = d_c, d_e
        shaping = rewards.capture_progress * (np.asarray(c0) - c1) + rewards.encircle_progress * (np.asarray(e0) - e1)
        r = r + sign * shaping
    return np.asarray(r, dtype=np.float64)


def obstacle_state(obstacles, M: int, K: int, seed: int) -> np.ndarray:
    """The obstacle part of the global state (module docstring): (M, 1 + 2K) float64, M
    slots of (flag, K vertices); too many obstacles or vertices is an InputError naming
    ``state_obstacles`` / ``state_vertices`` and the seed."""
    if len(obstacles) > M:
        raise InputError(
            f"state_obstacles: the scenario at seed {seed} has {len(obstacles)} obstacles, more than the "
            f"state's {M} slots (set EnvConfig(state_obstacles=...))"
        )
    out = np.zeros((M, 1 + 2 * K))
    for o, polygon in enumerate(obstacles):
        v = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
        if v.shape[0] > K:
            raise InputError(
                f"state_vertices: obstacle {o} at seed {seed} has {v.shape[0]} vertices, more than the "
                f"state's {K} (set EnvConfig(state_vertices=...))"
            )
        padded = np.vstack([v, np.repeat(v[-1:], K - v.shape[0], axis=0)])
        out[o, 0] = 1.0
        out[o, 1:] = padded.reshape(-1)
    return out


def global_state(positions, velocities, d_e, left, obstacles, low, high) -> np.ndarray:
    """The global state (module docstring) as float32, for any leading batch shape.

    positions, velocities : (..., n + 1, 2), pursuers then the evader [m], [m/s]; d_e,
    left : (...) [m] and the fraction of time left; obstacles : (..., M, 1 + 2K) of
    :func:`obstacle_state`; low, high : float64 bounds (:meth:`PursuitGame.state_bounds`).
    """
    positions = np.asarray(positions)
    lead = positions.shape[:-2]
    raw = np.concatenate(
        [
            positions.reshape(*lead, -1),
            np.asarray(velocities).reshape(*lead, -1),
            np.stack(np.broadcast_arrays(np.asarray(d_e, dtype=np.float64), np.asarray(left, dtype=np.float64)), -1),
            np.asarray(obstacles).reshape(*lead, -1),
        ],
        axis=-1,
    )
    return np.clip(raw, low, high).astype(np.float32)


@dataclass(frozen=True)
class EnvConfig:
    """Everything about an environment but the scenario and the learners.

    pursuers, evader : strategy names of the non-learning robots (default the
    scenario's, else ``oa-ecbvc`` / ``voronoi-centroid``); pursuer_params,
    evader_params : their parameters; scenario_params : parameters of a built-in
    scenario (``obstacles`` of ``fig5``); max_time : episode length [s] (default the
    scenario's); dynamics : a name in ``encircle.control.MOVERS`` (default the
    scenario's); safe_actions : project learners' moves into their safe sets;
    obstacle_slots : how many nearest obstacles each observation lists; normalize :
    actions and observations in [-1, 1] (an action a means the velocity a·v_max; an
    observation entry x becomes (2x − high − low) / (high − low) for its space's
    bounds); state_obstacles, state_vertices : the obstacle slots M and vertices per
    slot K of :meth:`PursuitGame.state` (defaults: the scenario's obstacle count at
    seed 0; the built-in generator's largest polygon, 6, or more if the scenario has more).
    """

    pursuers: str | None = None
    evader: str | None = None
    pursuer_params: dict[str, Any] = field(default_factory=dict)
    evader_params: dict[str, Any] = field(default_factory=dict)
    scenario_params: dict[str, Any] = field(default_factory=dict)
    max_time: float | None = None
    dynamics: str | None = None
    safe_actions: bool = False
    obstacle_slots: int = 4
    rewards: Rewards = Rewards()
    normalize: bool = False
    state_obstacles: int | None = None
    state_vertices: int | None = None

    def __post_init__(self):
        for name in ("obstacle_slots", "state_obstacles", "state_vertices"):
            value = getattr(self, name)
            if value is None and name != "obstacle_slots":
                continue
            if isinstance(value, bool) or not (isinstance(value, int) and value >= 0):
                raise InputError(f"{name}: expected a non-negative integer, got {value!r}")
        if not isinstance(self.normalize, bool):
            raise InputError(f"normalize: expected true or false, got {self.normalize!r}")
        if not isinstance(self.rewards, Rewards):
            raise InputError(f"rewards: expected encircle.envs.Rewards, got {type(self.rewards).__name__}")
        if self.max_time is not None and not self.max_time > 0:
            raise InputError(f"max_time: must be positive, got {self.max_time}")


def time_left(step: int, max_steps: int) -> float:
    """The observation's and state's "time left": the fraction of ``max_steps`` not yet taken."""
    return 1.0 - step / max_steps


def observations(scene: Scene, slots: int, bounds, positions, velocities, d_e: float, left: float) -> np.ndarray:
    """Every robot's observation (R, size) float32 (layout in the module docstring).

    scene : the planners' :class:`~encircle.world.scene.Scene` (its obstacles and world
    box); slots : ``obstacle_slots``; bounds : (low, high) of
    :meth:`PursuitGame.observation_bounds`; positions, velocities : (R, 2), pursuers then
    the evader [m], [m/s]; d_e : Eq. (1) [m]; left : :func:`time_left`. The one
    assembly of an observation: the environments and the ``policy`` evader
    (:mod:`encircle.learned`) both call it.
    """
    low, high = bounds
    return observation_table(
        positions,
        velocities,
        scene.packed,
        slots,
        scene.scenario.world.as_array(),
        d_e,
        left,
        np.asarray(low, dtype=np.float64),
        np.asarray(high, dtype=np.float64),
        np.arange(len(positions)),
    )


def robot_names(n_pursuers: int) -> list[str]:
    """``pursuer_0`` … ``pursuer_{n-1}``, then ``evader_0``."""
    return [f"pursuer_{i}" for i in range(n_pursuers)] + [EVADER]


def episode_scenario(spec: Scenario | str, config: EnvConfig, seed: int) -> Scenario:
    """The scenario of the episode seeded ``seed``: ``spec`` itself, or the built-in name
    or file ``spec`` loaded with ``seed`` and ``config.scenario_params``."""
    if isinstance(spec, Scenario):
        return spec
    return load_scenario(spec, seed=seed, **config.scenario_params)


def checked_config(config: EnvConfig | None) -> EnvConfig:
    """``config``, or the defaults for None; anything else is an :class:`InputError`."""
    if config is None:
        return EnvConfig()
    if not isinstance(config, EnvConfig):
        raise InputError(f"config: expected an EnvConfig or None, got {type(config).__name__} {config!r}")
    return config


def pursuer_names(scenario: Scenario | str = "forest", config: EnvConfig | None = None) -> list[str]:
    """``pursuer_0`` … ``pursuer_{n-1}`` of ``scenario`` (its episode of seed 0)."""
    return robot_names(episode_scenario(scenario, checked_config(config), 0).pursuers.size)[:-1]


class PursuitGame:
    """One team of pursuers, one evader, some of them learners; the rules of a step.

    Parameters
    ----------
    scenario : a Scenario, or a built-in name / scenario file (loaded per seed).
    learners : names of the learning robots (see :func:`robot_names`).
    config : :class:`EnvConfig`.
    """

    def __init__(self, scenario: Scenario | str = "forest", learners=(EVADER,), config: EnvConfig | None = None):
        self.spec = scenario
        self.config = checked_config(config)
        self.scenario = self._load(0)
        self.names = robot_names(self.scenario.pursuers.size)
        learners = list(learners)
        for name in learners:
            if name not in self.names:
                raise unknown_name("robot", name, self.names)
        if len(set(learners)) != len(learners):
            raise InputError(f"learners: repeated names in {learners}")
        self.learners = [n for n in self.names if n in learners]
        w = self.scenario.world
        self._span = 2.0 * math.hypot(w.xmax - w.xmin, w.ymax - w.ymin)
        self._world: World | None = None
        obstacles = self.scenario.obstacles
        cfg = self.config
        self.state_obstacles = len(obstacles) if cfg.state_obstacles is None else cfg.state_obstacles
        most = max((len(o) for o in obstacles), default=0)
        self.state_vertices = max(MAX_GENERATED_VERTICES, most) if cfg.state_vertices is None else cfg.state_vertices

    # -- set-up -------------------------------------------------------------------------
    def _load(self, seed: int) -> Scenario:
        return episode_scenario(self.spec, self.config, seed)

    def _strategy(self, side: str) -> Strategy:
        cfg = self.config
        if side == "pursuer":
            return team_strategy(cfg.pursuers, self.scenario.pursuers, side, dict(cfg.pursuer_params))
        return team_strategy(cfg.evader, self.scenario.evader, side, dict(cfg.evader_params))

    def reset(self, seed: int) -> None:
        """Start an episode: the scenario's layout and every generator from ``seed``
        (exactly as :func:`encircle.simulate` does)."""
        sc = self.scenario = self._load(seed)
        if sc.pursuers.size + 1 != len(self.names):
            raise InputError("scenario: the number of pursuers changed between seeds")
        if sc.sensing is not None:
            raise InputError("sensing: limited sensing runs in simulate (run, compare, sweep), not in the environments")
        self.seed = seed
        self._world = world = World(sc, seed=seed, dynamics=self.config.dynamics, max_time=self.config.max_time)
        self.scene = world.scene
        self.p_strategy = self._strategy("pursuer")
        self.e_strategy = self._strategy("evader")
        self.p_strategy.reset(world.scene, world.rngs.pursuer)
        self.e_strategy.reset(world.scene, world.rngs.evader)
        self.max_steps = world.max_steps
        self.done = False
        self.outcome = "running"
        self.rejected = dict.fromkeys(self.learners, False)
        self._plans: tuple[Plan, Plan] | None = None
        self._velocity = np.zeros((len(self.names), 2))
        self._obs_cache: tuple[int, np.ndarray] | None = None
        self._obstacle_state = self._pack_obstacles(seed)

    # -- state --------------------------------------------------------------------------
    @property
    def world(self) -> World:
        """The episode's :class:`~encircle.sim.loop.World` (after :meth:`reset`)."""
        if self._world is None:
            raise RuntimeError("no episode yet; call reset() first")
        return self._world

    @property
    def k(self) -> int:
        """The current step (sample index); −1 before the first :meth:`reset`."""
        return -1 if self._world is None else self._world.step

    @property
    def pursuers(self) -> np.ndarray:
        """(n, 2) pursuer positions [m]."""
        return self.world.pursuers

    @property
    def evader(self) -> np.ndarray:
        """(2,) evader position [m]."""
        return self.world.evader

    @property
    def capture_distance(self) -> float:
        """d_c = min_i ‖p_i − p_e‖ (Eq. 2) of the true positions [m]."""
        d = self.pursuers - self.evader
        return float(np.sqrt((d * d).sum(axis=1)).min())

    @property
    def encirclement_distance(self) -> float:
        """d_e (Eq. 1) of the true positions [m], negative when the evader is encircled."""
        return float(self.world.truth.encirclement_distance)

    @property
    def outcome_code(self) -> int:
        """:attr:`outcome` as an index into :data:`~encircle.sim.loop.OUTCOMES`."""
        return OUTCOMES.index(self.outcome)

    def position(self, name: str) -> np.ndarray:
        """(2,) position [m] of robot ``name`` (a copy)."""
        return self.evader if name == EVADER else self.pursuers[self.names.index(name)]

    def plans(self) -> tuple[Plan, Plan]:
        """Both sides' plans for the current step (planned once per step, as in simulate)."""
        if self._plans is None:
            obs = self.world.observe()
            self._plans = (self.p_strategy.plan(obs), self.e_strategy.plan(obs))
        return self._plans

    def default_velocity(self, name: str) -> np.ndarray:
        """(2,) the velocity [m/s] the robot's own strategy commands now (an expert action).

        Its step lands exactly where the strategy's mover would put the robot
        (:func:`encircle.dynamics.single.landing_velocity`), so expert actions replay
        :func:`encircle.simulate` (to round-off under sensing uncertainty, where the
        command is computed from the sensed position).
        """
        p_plan, e_plan = self.plans()
        goal = e_plan.goals[0] if name == EVADER else p_plan.goals[self.names.index(name)]
        team = self.scenario.evader if name == EVADER else self.scenario.pursuers
        p = self.position(name)
        if self.world.sensing is not None:
            seen = self.world.observe()
            p = seen.evader if name == EVADER else seen.pursuers[self.names.index(name)]
        target = clamped_step(p[None, :], goal[None, :], team.max_speed, self.scenario.dt)[0]
        return single.landing_velocity(p, target, self.scenario.dt)

    # -- the step -----------------------------------------------------------------------
    def step(self, velocities: dict[str, np.ndarray]) -> dict[str, float]:
        """Advance one Δt with the learners' velocities [m/s]; return each learner's reward."""
        if self.done or self.k < 0:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        sc, dt, world = self.scenario, self.scenario.dt, self.world
        p_plan, e_plan = self.plans()
        p_goals, e_goals = p_plan.goals.copy(), e_plan.goals.copy()
        before = {name: self.position(name) for name in self.learners}
        targets: dict[str, np.ndarray] = {}
        for name in self.learners:
            if name not in velocities:
                raise InputError(f"actions: no action for learner {name!r}")
            v = np.asarray(velocities[name], dtype=np.float64).reshape(2)
            if not (math.isfinite(v[0]) and math.isfinite(v[1])):
                raise InputError(f"actions[{name!r}]: not finite: {v.tolist()}")
            team, plan, goals, i = (
                (sc.evader, e_plan, e_goals, 0)
                if name == EVADER
                else (sc.pursuers, p_plan, p_goals, self.names.index(name))
            )
            p = before[name]
            target = single.step(p, single.saturate(v, team.max_speed), dt)
            if self.config.safe_actions:
                target = project_into(plan.safe[i], plan.safe_k[i], p, target)
            goals[i] = target
            targets[name] = target
        P0, e0 = self.pursuers, self.evader
        shaped = self.config.rewards.shaped
        before_d = (self.capture_distance, self.encirclement_distance) if shaped else (0.0, 0.0)
        world.move(
            Plan(p_goals, p_plan.safe, p_plan.safe_k, info=p_plan.info), Plan(e_goals, e_plan.safe, e_plan.safe_k)
        )
        self.rejected = dict.fromkeys(self.learners, False)
        # A learner of a single integrator commands its robot's velocity itself; other movers
        # keep every robot in its safe polygon themselves (and own their state).
        for name in self.learners:
            mover = world.movers[1 if name == EVADER else 0]
            if not isinstance(mover, SingleIntegratorMover):
                continue
            i = 0 if name == EVADER else self.names.index(name)
            # A full-speed target can sit an ulp beyond the mover's reach: land on it.
            if math.hypot(*(self.position(name) - targets[name])) <= 1e-12:
                mover.place(i, targets[name])
            if self._collides(name):
                self.rejected[name] = True
                mover.place(i, before[name])
        self.outcome = world.close_step()
        P, e = self.pursuers, self.evader
        self._velocity[:-1] = (P - P0) / dt
        self._velocity[-1] = (e - e0) / dt
        self._plans = None
        self.done = self.outcome != "running"
        after_d = (self.capture_distance, self.encirclement_distance) if shaped else (0.0, 0.0)
        r = step_rewards(
            self.config.rewards,
            np.array([name == EVADER for name in self.learners]),
            self.outcome_code,
            np.array([self.rejected[name] for name in self.learners]),
            (before_d[0], after_d[0]),
            (before_d[1], after_d[1]),
        )
        return {name: float(r[j]) for j, name in enumerate(self.learners)}

    def _collides(self, name: str) -> bool:
        """Whether robot ``name`` overlaps an obstacle or (a pursuer) another pursuer,
        beyond round-off (the metrics' ``COLLISION_TOLERANCE``)."""
        sc = self.scenario
        i = self.names.index(name)
        if name == EVADER:
            return overlaps(
                self.pursuers, self.evader, -1, sc.pursuers.radii, float(sc.evader.radii[0]), self.scene.packed
            )
        return overlaps(
            self.pursuers, self.pursuers[i], i, sc.pursuers.radii, float(sc.pursuers.radii[i]), self.scene.packed
        )

    # -- observations -------------------------------------------------------------------
    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) float32 arrays of the observation space."""
        n, s, L = self.scenario.pursuers.size, self.config.obstacle_slots, self._span
        w = self.scenario.world
        vmax = max(self.scenario.pursuers.max_speed, self.scenario.evader.max_speed)
        low = np.concatenate(
            [
                [w.xmin - L, w.ymin - L],
                [-vmax, -vmax],
                np.full(2 * n, -L),
                np.tile([-L, -L, 0.0], s),
                np.full(4, -L),
                [-L, 0.0],
            ]
        )
        high = np.concatenate(
            [
                [w.xmax + L, w.ymax + L],
                [vmax, vmax],
                np.full(2 * n, L),
                np.tile([L, L, 1.0], s),
                np.full(4, L),
                [L, 1.0],
            ]
        )
        return low.astype(np.float32), high.astype(np.float32)

    def observation(self, name: str) -> np.ndarray:
        """(4 + 2n + 3s + 6,) float32 observation of robot ``name`` (layout in the module docstring)."""
        if self._obs_cache is None or self._obs_cache[0] != self.k:
            table = observations(
                self.scene,
                self.config.obstacle_slots,
                self._bounds,
                np.vstack([self.pursuers, self.evader[None, :]]),
                self._velocity,
                self.world.truth.encirclement_distance,
                time_left(self.k, self.max_steps),
            )
            self._obs_cache = (self.k, table)
        return self._obs_cache[1][self.names.index(name)].copy()

    @functools.cached_property
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.observation_bounds()

    # -- global state -------------------------------------------------------------------
    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) float32 arrays of the global state's space (module docstring)."""
        R, L, w = len(self.names), self._span, self.scenario.world
        vmax = max(self.scenario.pursuers.max_speed, self.scenario.evader.max_speed)
        corner_lo, corner_hi = [w.xmin - L, w.ymin - L], [w.xmax + L, w.ymax + L]
        slot_lo = np.concatenate([[0.0], np.tile(corner_lo, self.state_vertices)])
        slot_hi = np.concatenate([[1.0], np.tile(corner_hi, self.state_vertices)])
        low = np.concatenate(
            [np.tile(corner_lo, R), np.full(2 * R, -vmax), [-L, 0.0], np.tile(slot_lo, self.state_obstacles)]
        )
        high = np.concatenate(
            [np.tile(corner_hi, R), np.full(2 * R, vmax), [L, 1.0], np.tile(slot_hi, self.state_obstacles)]
        )
        return low.astype(np.float32), high.astype(np.float32)

    def _pack_obstacles(self, seed: int) -> np.ndarray:
        """The obstacle part of the state: (M, 1 + 2K) float64."""
        return obstacle_state(self.scenario.obstacles, self.state_obstacles, self.state_vertices, seed)

    def state(self) -> np.ndarray:
        """The global state (float32, layout in the module docstring): every position and
        velocity, d_e, the time left and the obstacles."""
        positions = np.vstack([self.pursuers, self.evader[None, :]])
        low, high = self._state_bounds
        d_e = self.encirclement_distance
        left = time_left(self.k, self.max_steps)
        return global_state(positions, self._velocity, d_e, left, self._obstacle_state, low, high)

    @functools.cached_property
    def _state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        low, high = self.state_bounds()
        return low.astype(np.float64), high.astype(np.float64)

    # -- records ------------------------------------------------------------------------
    def trajectory(self) -> Trajectory:
        """The episode so far as a :class:`~encircle.Trajectory` (for ``compute_metrics``)."""
        meta = {"pursuers": self.p_strategy.name, "evader": self.e_strategy.name, "learners": self.learners}
        return self.world.trajectory(meta)

    def drivers(self) -> tuple[str, str]:
        """Who drives each side, (pursuers, evader), as titles name them: the side's
        strategy, ``learned pursuers`` / ``learned evader``, or for some learning pursuers
        ``oa-ecbvc + learned pursuer_0, pursuer_3`` (after :meth:`reset`)."""
        learning = [n for n in self.learners if n != EVADER]
        if not learning:
            pursuers = self.p_strategy.name
        elif len(learning) == len(self.names) - 1:
            pursuers = "learned pursuers"
        else:
            pursuers = f"{self.p_strategy.name} + learned {', '.join(learning)}"
        evader = "learned evader" if EVADER in self.learners else self.e_strategy.name
        return pursuers, evader

    def cells(self) -> tuple[np.ndarray, ...]:
        """The current plans' cells (n + 1 arrays (k, 2)), for drawing."""
        p_plan, e_plan = self.plans()
        n = self.scenario.pursuers.size
        return (*(p_plan.cell_polygon(i) for i in range(n)), e_plan.cell_polygon(0))
