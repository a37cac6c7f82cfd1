"""The pursuit–evasion game behind the PettingZoo and Gymnasium adapters.

:class:`PursuitGame` holds the rules of a learning game: who learns, their actions,
rewards and observations. The world itself — seeding, sensing, movers, recording and
the events — is :class:`encircle.sim.loop.World`, the loop :func:`encircle.simulate`
steps too, and the robots that do not learn plan through their sides
(:class:`encircle.sim.side.Side`) exactly as in ``simulate``, so an episode whose
learning agents command :meth:`PursuitGame.default_velocity` reproduces ``simulate``
(same capture step, same positions), and an episode without learners *is*
``simulate`` — with several evaders and under a ``sensing`` key too. The API adapters
(:mod:`.parallel`, :mod:`.gym_evader`) only translate dictionaries and spaces; the
arrays are assembled in :mod:`.layout`, the rewards in :mod:`.rewards`.

Robots are named ``pursuer_0`` … ``pursuer_{n-1}`` and ``evader_0`` … ``evader_{m-1}``
(m = 1 in the paper's game; ``evaders:`` in a scenario, docs/multi.md). Any subset of
them can be *learners*: each step a learner commands a velocity; every other robot
follows its side's strategy, planning from its own view under a ``sensing`` key.

Action of a learner: ``(vx, vy)`` [m/s] in the world frame, the desired velocity,
float32. Its norm is clipped to the robot's top speed, and the robot moves
``v·Δt`` (the world box is no wall: as in ``simulate``, pursuers may leave it). With
``safe_actions=True`` the target is projected into the robot's safe polygon from its
side's plan (pursuers: S_i, under a sensing key the one of its own view) or the
evader's own cell, which makes every learner collision-free by construction
(ALGORITHM.md §3). Default ``False``: a learner's move that would end inside an
obstacle, overlapping a pursuer, or (an evader) overlapping another evader, is rejected
(the robot stays put) and costs it the ``collision`` penalty. With dynamics other than
``single`` the learner's target is the mover's goal, and the mover (which keeps every
robot in its safe polygon) decides the motion. An evader out of the game (captured or
escaped, several evaders) stands still, whatever it commands.

A scenario's ``uncertainty`` applies as in ``simulate``: the strategies of the
non-learning robots plan on the sensed positions; learners observe the true ones (of
the robots they know, under a ``sensing`` key).

Observation of robot a (float32, world axes, metres and seconds), in this order, R = n +
m robots:

======================  ========  ======================================================
entries                 size      meaning
======================  ========  ======================================================
own position            2         (x, y) of a in the world frame [m]
own velocity            2         (vx, vy) of a's last step [m/s]
others                  2(R − 1)  (Δx, Δy) = p_b − p_a of every other robot b [m], in
                                  robot order (pursuers, then evaders; one evader: for a
                                  pursuer the other pursuers then the evader, for the
                                  evader the n pursuers)
nearest obstacles       3s        for the s = ``obstacle_slots`` nearest obstacles, the
                                  closest point q − p_a (Δx, Δy) [m] and a flag 1 (0 and
                                  zeros for an empty slot, fewer than s obstacles)
walls                   4         x − x_min, x_max − x, y − y_min, y_max − y of the world
                                  box [m]
encirclement distance   1         d_e (Eq. 1) [m], negative when encircled: of the evader
                                  itself for an evader, of ``evader_0`` for a pursuer
time left               1         fraction of ``max_time`` left, in [0, 1]
*several evaders only*
evaders                 2m        per evader in index order: 1 while in the game, 0 once
                                  captured or escaped; its d_e (Eq. 1) [m]
*under a sensing key*
knowledge of others     2(R − 1)  per other robot b, in the order of "others": a flag —
                                  1 known now (sensed, or told of over the pursuers'
                                  communication), 0 remembered, −1 never known — and
                                  the age [s] of what a knows of b (0 when known now or
                                  never known), in [0, T] (T: the episode's steps · Δt)
obstacles known now     s         per obstacle slot: 1 if a knows that obstacle now, 0 if
                                  it only remembers it (or the slot is empty)
======================  ========  ======================================================

Under a ``sensing`` key (docs/sensing.md) robot a is not told what it does not know
(its views, :class:`encircle.sim.knowledge.Knowledge`): "others" holds a robot known now
at its true position, a remembered one where a last knew it, and (0, 0) for one a never
knew (the flag tells which); the obstacle slots list the s nearest of the obstacles a
knows now or knew (obstacles stay where they are); d_e (and each evader's in the
evaders' block) is Eq. (1) of a's beliefs — the pursuers it knows or knew around where it
believes the evader is — or the bound L (below) when a never knew that evader. Whether
an evader is still in the game is known to all: the world holds an evader that left.
Without a sensing key these blocks are absent and the layout is the one of global
information. Every entry is clipped to the observation space's finite bounds (±L,
L = 2 world diagonals, unless stated).

Rewards (:class:`Rewards`, per step, per learner; defaults in brackets): capture —
``+capture`` [10] to each pursuer, ``−capture`` to the evader; escape — ``+escape`` [10]
to the evader, ``−escape`` to each pursuer; ``−collision`` [1] to a learner whose move
was rejected; time — ``−step`` [0.01] to each pursuer and ``+step`` to the evader every
step. With several evaders each evader counts for itself (:func:`~.rewards.several_rewards`):
a capture of evader k pays ``+capture`` to each pursuer and ``−capture`` to evader k, an
escape of k ``+escape`` to k and ``−escape`` to each pursuer, each evader in the game
earns ``+step`` a step, and an evader out of the game earns nothing.

The episode ends when the game does — capture or escape of the one evader; with
several, the scenario's ``end:`` rule (``all-captured``: every evader captured, or the
first escape; ``count``: none left in the game) — which terminates it, or when no
learner is left in the game (learners all evaders, each captured or escaped: the
outcome is ``captured`` when every learner was captured, else ``escaped``), which
terminates it too; reaching ``max_time`` truncates it.

Shaping by progress (off by default: both weights 0), for the step from sample k to
k + 1, with d_c = min_i ‖p_i − p_e‖ (Eq. 2) and d_e the encirclement distance (Eq. 1),
both of the true positions::

    shaping = capture_progress · (d_c,k − d_c,k+1) + encircle_progress · (d_e,k − d_e,k+1)

``+shaping`` to each pursuer and ``−shaping`` to the evader (:func:`step_rewards`);
with several evaders each evader's own to it, and their sum over the evaders in the
game to each pursuer. It is potential-based (Φ = −capture_progress·d_c −
encircle_progress·d_e, undiscounted, per evader while it is in the game), so over an
episode it adds Φ(end) − Φ(start) and leaves the game's optimal play alone.

Global state (:meth:`PursuitGame.state`, float32, for centralised critics; the truth,
under a sensing key too), in order: every robot's position (robot order) 2R [m]; their
velocities 2R [m/s]; d_e of ``evader_0`` [m]; the fraction of time left; then M =
``state_obstacles`` slots of (flag, K vertices (x, y) [m]) with K = ``state_vertices``:
flag 1 and the obstacle's vertices in CCW order, padded by repeating the last vertex
(the same polygon); flag 0 and zeros for an empty slot; with several evaders the
evaders' block of the observation (2m). Clipped to :meth:`PursuitGame.state_bounds`.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..cells import project_into
from ..control.clamp import SingleIntegratorMover, clamped_step
from ..core import Plan
from ..dynamics import single
from ..errors import InputError, unknown_name
from ..geometry.polygon import encirclement_distance
from ..sim.loop import CAPTURED as STATUS_CAPTURED
from ..sim.loop import IN_GAME, OUTCOMES, World
from ..sim.simulator import prepare
from ..sim.trajectory import Trajectory
from ..world.builtin import MAX_GENERATED_VERTICES
from ..world.scenario import Scenario, steps_for
from .config import (
    EVADER,
    EnvConfig,
    checked_config,
    episode_scenario,
    evader_names,
    pursuer_names,
    robot_names,
)
from .kernels import overlaps
from .layout import (
    Beliefs,
    evader_block,
    global_state,
    known_now,
    observation_bounds,
    observations,
    obstacle_state,
    sensed_observation,
    span,
    state_bounds,
    time_left,
    with_evaders,
)
from .rewards import CAPTURED, ESCAPED, Rewards, several_rewards, step_rewards

__all__ = [
    "CAPTURED",
    "ESCAPED",
    "EVADER",
    "EnvConfig",
    "PursuitGame",
    "Rewards",
    "checked_config",
    "episode_scenario",
    "evader_names",
    "global_state",
    "observations",
    "obstacle_state",
    "pursuer_names",
    "robot_names",
    "step_rewards",
    "time_left",
]

class PursuitGame:
    """A team of pursuers, one or several evaders, some of them learners; the rules of a step.

    Parameters
    ----------
    scenario : a Scenario, or a built-in name / scenario file (loaded per seed).
    learners : names of the learning robots (see :func:`robot_names`).
    config : :class:`EnvConfig`.
    """

    def __init__(self, scenario: Scenario | str = "forest", learners=(EVADER,), config: EnvConfig | None = None):
        self.spec = scenario
        self.config = checked_config(config)
        self.scenario = sc = self._load(0)
        self.n, self.m = sc.pursuers.size, sc.evader.size
        self.names = robot_names(self.n, self.m)
        learners = list(learners)
        for name in learners:
            if name not in self.names:
                raise unknown_name("robot", name, self.names)
        if len(set(learners)) != len(learners):
            raise InputError(f"learners: repeated names in {learners}")
        self.learners = [n for n in self.names if n in learners]
        #: Each robot's (side, index): 0 and the pursuer's index, or 1 and the evader's.
        self._robots = {name: (0, i) if i < self.n else (1, i - self.n) for i, name in enumerate(self.names)}
        self._span = span(sc)
        self._world: World | None = None
        obstacles = sc.obstacles
        cfg = self.config
        self.state_obstacles = len(obstacles) if cfg.state_obstacles is None else cfg.state_obstacles
        most = max((len(o) for o in obstacles), default=0)
        self.state_vertices = max(MAX_GENERATED_VERTICES, most) if cfg.state_vertices is None else cfg.state_vertices

    # -- set-up -------------------------------------------------------------------------
    def _load(self, seed: int) -> Scenario:
        return episode_scenario(self.spec, self.config, seed)

    def reset(self, seed: int) -> None:
        """Start an episode: the scenario's layout, every generator and both sides from
        ``seed``, with every check a trial passes (exactly as :func:`encircle.simulate`)."""
        sc = self.scenario = self._load(seed)
        if sc.pursuers.size != self.n:
            raise InputError("scenario: the number of pursuers changed between seeds")
        if sc.evader.size != self.m:
            raise InputError("scenario: the number of evaders changed between seeds")
        cfg = self.config
        self.seed = seed
        self._world, (self.p_side, self.e_side) = prepare(
            sc,
            cfg.pursuers,
            cfg.evader,
            seed=seed,
            pursuer_params=dict(cfg.pursuer_params),
            evader_params=dict(cfg.evader_params),
            max_time=cfg.max_time,
            dynamics=cfg.dynamics,
        )
        world = self._world
        self.scene = world.scene
        self.p_strategy, self.e_strategy = self.p_side.strategy, self.e_side.strategy
        self.max_steps = world.max_steps
        self.done = False
        self.outcome = "running"
        self.rejected = dict.fromkeys(self.learners, False)
        self._plans: tuple[Plan, Plan] | None = None
        self._velocity = np.zeros((len(self.names), 2))
        self._obs_cache: tuple[int, np.ndarray] | None = None
        self._sensed_cache: tuple[int, dict[int, np.ndarray]] = (-1, {})
        self._obstacle_state = self._pack_obstacles(seed)
        self._beliefs = None if world.knowledge is None else Beliefs(len(self.names), len(sc.obstacles))
        if self._beliefs is not None:
            self._believe()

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
        """(2,) position of ``evader_0`` [m]."""
        return self.world.evader

    @property
    def evaders(self) -> np.ndarray:
        """(m, 2) every evader's position [m]."""
        return self.world.evaders

    @property
    def in_game(self) -> np.ndarray:
        """(m,) bool: the evaders still in the game."""
        return self.world.status == IN_GAME

    @property
    def capture_distance(self) -> float:
        """d_c = min_i ‖p_i − p_e‖ (Eq. 2) of the true positions [m] (``evader_0``'s)."""
        d = self.pursuers - self.evader
        return float(np.sqrt((d * d).sum(axis=1)).min())

    @property
    def encirclement_distance(self) -> float:
        """d_e (Eq. 1) of the true positions [m], negative when ``evader_0`` is encircled."""
        return float(self.world.truth.encirclement_distance)

    def _distances(self) -> tuple[np.ndarray, np.ndarray]:
        """(m,) d_c and (m,) d_e of every evader [m], true positions (several evaders)."""
        P, E = self.pursuers, self.evaders
        d = P[None, :, :] - E[:, None, :]
        d_c = np.sqrt((d * d).sum(axis=2)).min(axis=1)
        return d_c, np.array([encirclement_distance(P, e) for e in E])

    @property
    def outcome_code(self) -> int:
        """:attr:`outcome` as an index into :data:`~encircle.sim.loop.OUTCOMES`."""
        return OUTCOMES.index(self.outcome)

    def _robot(self, name: str) -> tuple[int, int]:
        """(side, index): 0 and the pursuer's index, or 1 and the evader's."""
        return self._robots[name]

    def position(self, name: str) -> np.ndarray:
        """(2,) position [m] of robot ``name`` (a copy)."""
        side, i = self._robot(name)
        return self.evaders[i] if side else self.pursuers[i]

    def plans(self) -> tuple[Plan, Plan]:
        """Both sides' plans for the current step (planned once per step, as in simulate)."""
        if self._plans is None:
            obs = self.world.observe()
            self._plans = (self.p_side.plan(obs), self.e_side.plan(obs))
        return self._plans

    def default_velocity(self, name: str) -> np.ndarray:
        """(2,) the velocity [m/s] the robot's own strategy commands now (an expert action).

        Its step lands exactly where the strategy's mover would put the robot
        (:func:`encircle.dynamics.single.landing_velocity`), so expert actions replay
        :func:`encircle.simulate` (to round-off under sensing uncertainty, where the
        command is computed from the sensed position).
        """
        side, i = self._robot(name)
        goal = self.plans()[side].goals[i]
        team = self.scenario.evader if side else self.scenario.pursuers
        p = self.position(name)
        if self.world.sensing is not None:
            seen = self.world.observe()
            p = (seen.evader if seen.evaders is None else seen.evaders[i]) if side else seen.pursuers[i]
        target = clamped_step(p[None, :], goal[None, :], team.max_speed, self.scenario.dt)[0]
        return single.landing_velocity(p, target, self.scenario.dt)

    # -- the step -----------------------------------------------------------------------
    def step(self, velocities: dict[str, np.ndarray]) -> dict[str, float]:
        """Advance one Δt with the learners' velocities [m/s]; return each learner's reward."""
        if self.done or self.k < 0:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        sc, dt, world = self.scenario, self.scenario.dt, self.world
        plans = self.plans()
        goals = (plans[0].goals.copy(), plans[1].goals.copy())
        in_game = self.in_game  # a new array: the world's status before the step
        before = {name: self.position(name) for name in self.learners}
        targets: dict[str, np.ndarray] = {}
        for name in self.learners:
            if name not in velocities:
                raise InputError(f"actions: no action for learner {name!r}")
            v = np.asarray(velocities[name], dtype=np.float64).reshape(2)
            if not (math.isfinite(v[0]) and math.isfinite(v[1])):
                raise InputError(f"actions[{name!r}]: not finite: {v.tolist()}")
            side, i = self._robot(name)
            if side and not in_game[i]:
                continue  # out of the game: the world holds it
            team = sc.evader if side else sc.pursuers
            p = before[name]
            target = single.step(p, single.saturate(v, team.max_speed), dt)
            if self.config.safe_actions:
                target = project_into(plans[side].safe[i], plans[side].safe_k[i], p, target)
            goals[side][i] = target
            targets[name] = target
        P0, E0 = self.pursuers, self.evaders
        shaped = self.config.rewards.shaped
        several = self.m > 1
        if several:
            before_d = self._distances() if shaped else (np.zeros(self.m), np.zeros(self.m))
        else:
            before_d = (self.capture_distance, self.encirclement_distance) if shaped else (0.0, 0.0)
        p_plan, e_plan = plans
        world.move(
            Plan(goals[0], p_plan.safe, p_plan.safe_k, info=p_plan.info), Plan(goals[1], e_plan.safe, e_plan.safe_k)
        )
        self.rejected = dict.fromkeys(self.learners, False)
        # A learner of a single integrator commands its robot's velocity itself; other movers
        # keep every robot in its safe polygon themselves (and own their state).
        for name in targets:
            side, i = self._robot(name)
            mover = world.movers[side]
            if not isinstance(mover, SingleIntegratorMover):
                continue
            # A full-speed target can sit an ulp beyond the mover's reach: land on it.
            if math.hypot(*(self.position(name) - targets[name])) <= 1e-12:
                mover.place(i, targets[name])
            if self._collides(name):
                self.rejected[name] = True
                mover.place(i, before[name])
        world_outcome = world.close_step()
        self._velocity[: self.n] = (self.pursuers - P0) / dt
        self._velocity[self.n :] = (self.evaders - E0) / dt
        self._plans = None
        self.outcome = self._episode_outcome(world_outcome)
        self.done = self.outcome != "running"
        if self._beliefs is not None:
            self._believe()
        rejected = np.array([self.rejected[name] for name in self.learners])
        if several:
            status = world.status
            left = np.where(in_game & (status != IN_GAME), np.where(status == STATUS_CAPTURED, CAPTURED, ESCAPED), 0)
            after_d = self._distances() if shaped else (np.zeros(self.m), np.zeros(self.m))
            evader_of = [self._robot(name)[1] if self._robot(name)[0] else -1 for name in self.learners]
            r = several_rewards(
                self.config.rewards, evader_of, in_game, left, rejected,
                (before_d[0], after_d[0]), (before_d[1], after_d[1]),
            )  # fmt: skip
        else:
            after_d = (self.capture_distance, self.encirclement_distance) if shaped else (0.0, 0.0)
            r = step_rewards(
                self.config.rewards,
                np.array([name == EVADER for name in self.learners]),
                self.outcome_code,
                rejected,
                (before_d[0], after_d[0]),
                (before_d[1], after_d[1]),
            )
        return {name: float(r[j]) for j, name in enumerate(self.learners)}

    def _episode_outcome(self, world_outcome: str) -> str:
        """The world's outcome, or, while the game goes on with no learner left in it (the
        learners all evaders, each out of the game), ``captured`` if every one of them was
        captured, else ``escaped`` (module docstring)."""
        if world_outcome != "running" or not self.learners or self.m == 1:
            return world_outcome
        sides = [self._robot(name) for name in self.learners]
        if any(side == 0 for side, _ in sides):
            return world_outcome
        status = self.world.status[[i for _, i in sides]]
        if (status == IN_GAME).any():
            return world_outcome
        return "captured" if (status == STATUS_CAPTURED).all() else "escaped"

    def _collides(self, name: str) -> bool:
        """Whether robot ``name`` overlaps an obstacle, (any robot) a pursuer or (an evader)
        another evader, beyond round-off (the metrics' ``COLLISION_TOLERANCE``)."""
        sc, packed = self.scenario, self.scene.packed
        side, i = self._robot(name)
        P, P_radii = self.pursuers, sc.pursuers.radii
        if side == 0:
            return overlaps(P, P[i], i, P_radii, float(P_radii[i]), packed)
        E, E_radii = self.evaders, sc.evader.radii
        if overlaps(P, E[i], -1, P_radii, float(E_radii[i]), packed):
            return True
        return self.m > 1 and overlaps(E, E[i], i, E_radii, float(E_radii[i]), packed)

    # -- observations -------------------------------------------------------------------
    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) float32 arrays of the observation space (module docstring)."""
        sc = self.scenario
        max_time = self.config.max_time if self.config.max_time is not None else sc.max_time
        return observation_bounds(sc, self.config.obstacle_slots, steps_for(max_time, sc.dt) * sc.dt)

    def observation(self, name: str) -> np.ndarray:
        """(size,) float32 observation of robot ``name`` (layout in the module docstring)."""
        if self._beliefs is not None:
            return self._sensed(self.names.index(name)).copy()
        if self._obs_cache is None or self._obs_cache[0] != self.k:
            self._obs_cache = (self.k, self._observations())
        return self._obs_cache[1][self.names.index(name)].copy()

    def _sensed(self, a: int) -> np.ndarray:
        """Robot ``a``'s observation from its own view (sensing), made once per sample."""
        assert self._beliefs is not None and self.world.knowledge is not None
        if self._beliefs.step != self.k:
            self._believe()
        if self._sensed_cache[0] != self.k:
            self._sensed_cache = (self.k, {})
        cache = self._sensed_cache[1]
        if a not in cache:
            beliefs, knowledge = self._beliefs, self.world.knowledge
            cache[a] = sensed_observation(
                a, beliefs, self.scene, knowledge.obstacles(beliefs.obstacles_ever[a]), self.config.obstacle_slots,
                self._bounds, self._velocity, self.n, self.in_game, time_left(self.k, self.max_steps),
            )  # fmt: skip
        return cache[a]

    def _observations(self) -> np.ndarray:
        """(R, size) every robot's observation of the current sample (global information)."""
        left = time_left(self.k, self.max_steps)
        slots, bounds = self.config.obstacle_slots, self._bounds
        positions = np.vstack([self.pursuers, self.evaders])
        table = observations(
            self.scene, slots, bounds, positions, self._velocity, self.world.truth.encirclement_distance, left
        )
        return table if self.m == 1 else with_evaders(
            table, self.n, self._distances()[1], self.in_game, bounds, self._span
        )

    def _believe(self) -> None:
        """Update what each robot knows from the views of the current sample (sensing)."""
        assert self._beliefs is not None and self.world.knowledge is not None
        known = known_now(self.world.observe(), self.n)
        positions = np.vstack([self.pursuers, self.evaders])
        self._beliefs.update(self.k, positions, known, self.world.knowledge.known_obstacles)

    @functools.cached_property
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.observation_bounds()

    # -- global state -------------------------------------------------------------------
    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) float32 arrays of the global state's space (module docstring)."""
        return state_bounds(self.scenario, self.state_obstacles, self.state_vertices)

    def _pack_obstacles(self, seed: int) -> np.ndarray:
        """The obstacle part of the state: (M, 1 + 2K) float64."""
        return obstacle_state(self.scenario.obstacles, self.state_obstacles, self.state_vertices, seed)

    def state(self) -> np.ndarray:
        """The global state (float32, layout in the module docstring): every position and
        velocity, d_e, the time left and the obstacles (and with several evaders, theirs)."""
        positions = np.vstack([self.pursuers, self.evaders])
        low, high = self._state_bounds
        d_e = self.encirclement_distance
        left = time_left(self.k, self.max_steps)
        block = evader_block(self.in_game, self._distances()[1], self._span) if self.m > 1 else None
        return global_state(positions, self._velocity, d_e, left, self._obstacle_state, low, high, block)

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
        strategy, ``learned pursuers`` / ``learned evader`` (``learned evaders``), or for
        some learning robots of a side ``oa-ecbvc + learned pursuer_0, pursuer_3``
        (after :meth:`reset`)."""
        names = []
        for side, strategy, what in ((0, self.p_strategy, "pursuers"), (1, self.e_strategy, "evader")):
            learning = [name for name in self.learners if self._robot(name)[0] == side]
            size = self.m if side else self.n
            if side and size > 1:
                what = "evaders"
            if not learning:
                names.append(strategy.name)
            elif len(learning) == size:
                names.append(f"learned {what}")
            else:
                names.append(f"{strategy.name} + learned {', '.join(learning)}")
        return names[0], names[1]

    def cells(self) -> tuple[np.ndarray, ...]:
        """The current plans' cells (n + m arrays (k, 2)), for drawing."""
        p_plan, e_plan = self.plans()
        return (*(p_plan.cell_polygon(i) for i in range(self.n)), *(e_plan.cell_polygon(k) for k in range(self.m)))
