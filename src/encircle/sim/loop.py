"""One step of the world, in one place: sense → (the front end plans) → move → record → events.

Every front end advances the world through :class:`World`: :func:`encircle.simulate`
(both sides planned by their strategies), :class:`encircle.envs.PursuitGame` (some robots
commanded by learners) and the ROS 2 world process (plans received over DDS from one
process per robot). One step, from sample k to k + 1::

    obs = world.observe()                  # what the robots sense at sample k (shared)
    p_plan, e_plan = ...                   # the front end: strategies, learners, nodes
    outcome = world.advance(p_plan, e_plan)   # move, actuation noise, record, events

The rules live here once each:

==========================  ==================================================================
rule                        where
==========================  ==================================================================
seeding                     :func:`trial_rngs`: ``SeedSequence(seed).spawn(3)``: pursuers'
                            strategy, evader's strategy, sensing and actuation noise
the steps a trial may take  :func:`~encircle.world.scenario.steps_for` (``max_time / Δt``
                            rounded up)
what the planners see       :func:`planner_scene`: the scene, radii inflated by the declared
                            error bound (:class:`~encircle.errors.ErrorBoundWarning` when it
                            is less than the noise and delay can add)
which strategy a side runs  :func:`team_strategy`
capture, escape, timeout    :func:`events`; a non-finite position stops the trial with
                            :class:`~encircle.errors.NonFiniteStateError`
the recorded trajectory     :class:`Recorder`
limited sensing             :class:`World` with :class:`~encircle.sim.knowledge.Knowledge`:
                            the Observation carries each robot's View (docs/sensing.md);
                            :func:`check_capable`
several evaders             :class:`World`: an evader captured (or, with ``end: count``,
                            escaped) stops and leaves the game, keeping the disc it holds
                            (:func:`held_radius`) in every cell; the movers get the held
                            discs and the stopped robots; :func:`several_outcome`
what a mover may use        ``World._known``: under a sensing range, the teammates within
                            R_s (whose committed plans a triple integrator uses)
==========================  ==================================================================

State: the movers (each side's dynamic state, :class:`~encircle.control.base.Mover`), the
sample index ``step`` (time ``step·Δt``), the pursuers' phase and box of the last plan,
the sensing model with its generator, and the outcome.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from ..control.base import Mover, SolverStats, make_mover
from ..core import DEFAULT_STRATEGIES, Observation, Plan, Side, observe, observe_several
from ..errors import ErrorBoundWarning, InputError, NonFiniteStateError
from ..strategies.base import STRATEGIES, Strategy, make_strategy
from ..world.scenario import Scenario, Team, check_scale, error_bound_shortfall, steps_for
from ..world.scene import Scene
from ..world.uncertainty import Uncertainty, uncertainty_from_dict
from .knowledge import Knowledge
from .sensing import Sensing
from .trajectory import Trajectory

__all__ = [
    "NON_FINITE",
    "OUTCOMES",
    "Recorder",
    "TrialRngs",
    "World",
    "check_capable",
    "event_code",
    "events",
    "held_radius",
    "non_finite_error",
    "planner_scene",
    "planning_observation",
    "several_outcome",
    "team_strategy",
    "trial_rngs",
]

#: What :func:`events` can say: the trial goes on, or how it ended.
OUTCOMES = ("running", "captured", "escaped", "timeout")

#: :func:`event_code` of a sample with a non-finite position (not an outcome: an error).
NON_FINITE = len(OUTCOMES)


@dataclass(frozen=True, eq=False)
class TrialRngs:
    """The independent random streams of one trial (one per consumer)."""

    pursuer: np.random.Generator
    evader: np.random.Generator
    sensing: np.random.Generator

    def side(self, side: Side) -> np.random.Generator:
        return self.pursuer if side == "pursuer" else self.evader


def trial_rngs(seed: int) -> TrialRngs:
    """The generators of trial ``seed``: children 0, 1, 2 of ``SeedSequence(seed)``."""
    p, e, s = (np.random.default_rng(c) for c in np.random.SeedSequence(seed).spawn(3))
    return TrialRngs(p, e, s)


def planner_scene(scenario: Scenario) -> Scene:
    """The scene the planners and movers use: under a declared error bound β every robot's
    radius is inflated by β (ALGORITHM.md §8), so the gaps absorb sensing and actuation
    error; otherwise the scenario's own."""
    u = scenario.uncertainty
    if u is not None and u.active and u.inflation > 0:
        by = u.inflation
        scenario = dataclasses.replace(
            scenario,
            pursuers=dataclasses.replace(scenario.pursuers, radii=scenario.pursuers.radii + by),
            evader=dataclasses.replace(scenario.evader, radii=scenario.evader.radii + by),
        )
    return Scene.from_scenario(scenario)


def team_strategy(
    spec: str | Strategy | None, team: Team, side: Side, params: dict[str, Any] | None = None
) -> Strategy:
    """The strategy one side runs: ``spec`` (a name or an instance), else the scenario
    team's ``strategy``, else :data:`~encircle.core.DEFAULT_STRATEGIES`. The team's
    ``params`` belong to the team's own strategy (or the default one): they are merged
    under ``params`` only when that one runs."""
    if isinstance(spec, Strategy):
        if params:
            raise ValueError("pass params to the Strategy's constructor, not to simulate")
        return spec
    own = team.strategy or DEFAULT_STRATEGIES[side]
    name = spec or own
    merged = (dict(team.params) if name == own else {}) | dict(params or {})
    return make_strategy(name, side, merged)


def events(scenario: Scenario, pursuers: np.ndarray, evader: np.ndarray, step: int, max_steps: int) -> str:
    """The outcome at sample ``step`` with positions ``pursuers`` (n, 2), ``evader`` (2,) [m]:

    ``captured`` when d_c = min_i ‖p_i − p_e‖ ≤ r_c (Eq. 2), else ``escaped`` when the
    evader is outside the escape window, else ``timeout`` when ``step ≥ max_steps``,
    else ``running`` (:func:`event_code`, compiled). A non-finite position raises
    :class:`~encircle.errors.NonFiniteStateError`.
    """
    window = _NO_WINDOW if scenario.escape is None else scenario.escape.as_array()
    code = event_code(pursuers, evader, scenario.capture_radius**2, window, step, max_steps)
    return _outcome(code, pursuers, evader, step, scenario.dt)


def _outcome(code: int, pursuers: np.ndarray, evader: np.ndarray, step: int, dt: float) -> str:
    """The outcome :func:`event_code` returned as ``code``; NON_FINITE raises."""
    if code == NON_FINITE:
        raise non_finite_error(pursuers, evader, step, dt)
    return OUTCOMES[code]


def non_finite_error(pursuers: np.ndarray, evader: np.ndarray, step: int, dt: float) -> NonFiniteStateError:
    """The error naming the first non-finite position of ``pursuers`` (n, 2), ``evader`` (2,)."""
    for i in range(pursuers.shape[0]):
        if not np.isfinite(pursuers[i]).all():
            return NonFiniteStateError(f"pursuers.positions[{i}]", step, step * dt, pursuers[i].tolist())
    return NonFiniteStateError("evader.position", step, step * dt, np.asarray(evader).tolist())


_NO_WINDOW = np.array([-np.inf, -np.inf, np.inf, np.inf])


@njit(cache=True, error_model="numpy")
def event_code(pursuers, evader, capture_radius_sq, window, step, max_steps):
    """:func:`events` as an index into :data:`OUTCOMES`, or :data:`NON_FINITE` when a
    position is NaN or infinite; ``window`` (4,) is the escape box [x_lo, y_lo, x_hi,
    y_hi] (±inf: none). A tenth of the numpy version's time per step."""
    if not (np.isfinite(evader[0]) and np.isfinite(evader[1])):
        return NON_FINITE
    nearest = np.inf
    for i in range(pursuers.shape[0]):
        if not (np.isfinite(pursuers[i, 0]) and np.isfinite(pursuers[i, 1])):
            return NON_FINITE
        dx = pursuers[i, 0] - evader[0]
        dy = pursuers[i, 1] - evader[1]
        nearest = min(nearest, dx * dx + dy * dy)
    if nearest <= capture_radius_sq:
        return 1
    if not (window[0] <= evader[0] <= window[2] and window[1] <= evader[1] <= window[3]):
        return 2
    if step >= max_steps:
        return 3
    return 0


#: The state of each evader in a game of several (``World.status``).
IN_GAME, CAPTURED, ESCAPED = 0, 1, 2


def held_radius(
    pursuers: np.ndarray,
    radii: np.ndarray,
    evader: np.ndarray,
    radius: float,
    committed: np.ndarray | None = None,
) -> float:
    """The disc [m] an evader keeps once it leaves the game: its radius, shrunk to the gap
    the nearest pursuer leaves (min_i ‖p_i − p_e‖ − r_i, at least 0), so every pursuer
    starts clear of it; the Eq. (10) lines with it then keep every pursuer clear, since
    the held evader does not move.

    ``committed`` (n, M, 2): each pursuer's :meth:`~encircle.control.base.Mover.committed_points`;
    with M > 1 (the triple integrator) the gap is to the convex hull of each pursuer's
    committed plan instead, which holds the path it is still bound to fly."""
    if committed is not None and committed.shape[1] > 1:
        from ..control.tails import hull_distances

        gap = float((hull_distances(committed, float(evader[0]), float(evader[1])) - radii).min())
    else:
        gap = float((np.hypot(*(pursuers - evader).T) - radii).min())
    return min(radius, max(0.0, gap))


def several_outcome(status: np.ndarray, end: str, step: int, max_steps: int) -> str:
    """The outcome of a game of several evaders from each evader's ``status`` (m,)
    (IN_GAME, CAPTURED, ESCAPED) under the ``end`` rule (``Scenario.end``): ``captured``
    once every evader is caught; ``escaped`` at the first escape (``all-captured``), or
    once none is left in the game and some escaped (``count``); else ``timeout`` at
    ``max_steps``, else ``running``."""
    if (status == CAPTURED).all():
        return "captured"
    if (status == ESCAPED).any() and (end == "all-captured" or not (status == IN_GAME).any()):
        return "escaped"
    return "timeout" if step >= max_steps else "running"


def planning_observation(
    t: float,
    step: int,
    pursuers: np.ndarray,
    evaders: np.ndarray,
    free: np.ndarray,
    evader_radii: np.ndarray,
    knowledge: Knowledge | None = None,
) -> Observation:
    """The Observation the robots plan on at sample ``step`` (time ``t`` [s]) from the
    sensed positions ``pursuers`` (n, 2) and ``evaders`` (m, 2) [m]: the shared one, with
    each robot's View under limited sensing (``knowledge``, whose memory it updates).

    free : (m,) bool, the evaders in the game; evader_radii : (m,) [m], the disc each is
    kept clear by (:func:`held_radius` once out of it); both are read only with m > 1 or
    a ``knowledge``. :meth:`World.observe` and each robot's node of the ROS 2 runtime
    (:class:`encircle.ros.planner.RobotPlanner`) build it here.
    """
    if evaders.shape[0] > 1:
        base = observe_several(t, step, pursuers, evaders, free, evader_radii.copy())
    else:
        base = observe(t, step, pursuers, evaders[0])
    if knowledge is None:
        return base
    views = knowledge.views(t, step, pursuers, evaders, free, evader_radii)
    return dataclasses.replace(base, views=views[0], evader_views=views[1])


def check_capable(strategy: Strategy, scenario: Scenario) -> Strategy:
    """``strategy``, if it can play ``scenario``. Every built-in plays every game but
    ``policy`` under a ``sensing`` key: a trained network has an input for every robot's
    position and none for a robot it cannot see. A strategy that does not declare
    ``limited_sensing`` is refused there, by name, with the strategies that can."""
    if scenario.sensing is not None and not strategy.limited_sensing:
        able = sorted(
            k for k, v in STRATEGIES.items() if v.side == strategy.side and getattr(v.factory, "limited_sensing", True)
        )
        raise InputError(
            f"{strategy.side} strategy {strategy.name!r}: was trained on every robot's position, the scenario has a "
            f"sensing key (strategies for limited sensing: {', '.join(able)})"
        )
    return strategy


class Recorder:
    """The trajectory of one trial, sample by sample, in arrays sized for ``max_steps``.

    Per sample k: positions, d_e (Eq. 1, from the true positions), the phase and box of
    the pursuers' plan made at k (−1 / NaN at the last sample, which has no plan), and
    each mover's :meth:`~encircle.control.base.Mover.derivatives`.
    """

    def __init__(self, movers: tuple[Mover, Mover], max_steps: int):
        size = max_steps + 1
        n = movers[0].positions.shape[0]
        m = movers[1].positions.shape[0]
        self.movers = movers
        #: Several evaders: every evader, its status, each pursuer's evader and each
        #: evader's group phase and box per sample (None with one evader).
        self.several: dict[str, np.ndarray] | None = None
        if m > 1:
            self.several = {
                "evaders": np.empty((size, m, 2)),
                "evader_status": np.zeros((size, m), dtype=np.int8),
                "assignment": np.full((size, n), -1, dtype=np.int16),
                "group_phase": np.full((size, m), -1, dtype=np.int8),
                "group_box": np.full((size, m, 4), np.nan),
            }
        self.pursuers = np.empty((size, n, 2))
        self.evader = np.empty((size, 2))
        self.encirclement_distance = np.empty(size)
        self.phase = np.full(size, -1, dtype=np.int8)
        self.box = np.full((size, 4), np.nan)
        self.derivatives: dict[str, np.ndarray] = {}
        for side, mover in zip(("pursuer", "evader"), movers):
            for name, value in mover.derivatives().items():
                self.derivatives[f"{side}_{name}"] = np.zeros((size, *np.shape(value)))
        self.samples = 0

    def sample(self, k: int, pursuers: np.ndarray, evader: np.ndarray, encirclement_distance: float) -> None:
        """Record sample ``k`` (after the move into it)."""
        self.pursuers[k] = pursuers
        self.evader[k] = evader
        self.encirclement_distance[k] = encirclement_distance
        if self.derivatives:
            for side, mover in zip(("pursuer", "evader"), self.movers):
                for name, value in mover.derivatives().items():
                    self.derivatives[f"{side}_{name}"][k] = value
        self.samples = k + 1

    def sample_several(self, k: int, evaders: np.ndarray, status: np.ndarray) -> None:
        """Record every evader and its status at sample ``k`` (several evaders)."""
        assert self.several is not None
        self.several["evaders"][k] = evaders
        self.several["evader_status"][k] = status

    def plan(self, k: int, pursuer_plan: Plan) -> None:
        """Record the phase and box of the pursuers' plan made at sample ``k`` (and, with
        several evaders, the assignment and each group's phase and box)."""
        info = pursuer_plan.info
        self.phase[k] = info.get("phase", -1)
        if "box" in info:
            self.box[k] = info["box"]
        if self.several is not None:
            for key, info_key in (("assignment", "assignment"), ("group_phase", "phases"), ("group_box", "boxes")):
                if info_key in info:
                    self.several[key][k] = info[info_key]

    def trajectory(
        self, scenario: Scenario, cells: tuple[np.ndarray, ...] = (), meta: dict | None = None
    ) -> Trajectory:
        T = self.samples
        return Trajectory(
            scenario=scenario,
            t=np.round(np.arange(T) * scenario.dt, 9),
            pursuers=self.pursuers[:T],
            evader=self.evader[:T],
            encirclement_distance=self.encirclement_distance[:T],
            phase=self.phase[:T],
            box=self.box[:T],
            cells=cells,
            meta=dict(meta or {}),
            **{k: (v[:T] if k.startswith("pursuer") else v[:T, 0]) for k, v in self.derivatives.items()},
            **{k: v[:T] for k, v in (self.several or {}).items()},
        )


class World:
    """The true state of one trial and its one-Δt step.

    Parameters
    ----------
    scenario : the trial's Scenario (its ``dynamics`` and ``uncertainty`` apply).
    seed : the trial seed (:func:`trial_rngs`); ``rngs`` holds the strategies' streams
        for the front end to pass to ``Strategy.reset``.
    dynamics : override of the scenario's robot model.
    uncertainty : override of the scenario's sensing/actuation uncertainty.
    max_time : override of the scenario's ``max_time`` [s].

    ``scene`` is what the planners (and movers) see (:func:`planner_scene`);
    ``scenario`` the truth the metrics are computed on; ``outcome`` one of
    :data:`OUTCOMES`, or ``failed`` once a step raised
    :class:`~encircle.errors.NonFiniteStateError`.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        seed: int = 0,
        dynamics: str | None = None,
        uncertainty: Uncertainty | dict[str, Any] | None = None,
        max_time: float | None = None,
    ):
        changes: dict[str, Any] = {}
        if dynamics is not None and dynamics != scenario.dynamics:
            changes["dynamics"] = dynamics
        if uncertainty is not None:
            changes["uncertainty"] = uncertainty_from_dict(uncertainty)
        if (dynamics or scenario.dynamics) != "triple" and scenario.mpc is not None:
            changes["mpc"] = None  # the triple integrator's planner; recorded only where it ran
        self.scenario = sc = dataclasses.replace(scenario, **changes) if changes else scenario
        check_scale(sc)
        shortfall = error_bound_shortfall(sc)
        if shortfall is not None:
            warnings.warn(shortfall, ErrorBoundWarning, stacklevel=2)
        self.seed = seed
        self.rngs = trial_rngs(seed)
        self.scene = planner_scene(sc)
        u = sc.uncertainty
        self.sensing = Sensing(u, self.rngs.sensing) if u is not None and u.active else None
        planned = self.scene.scenario
        self.movers: tuple[Mover, Mover] = (
            make_mover(sc.dynamics, planned.pursuers, self.scene, sc.dt),
            make_mover(sc.dynamics, planned.evader, self.scene, sc.dt),
        )
        self.max_steps = sc.max_steps if max_time is None else steps_for(max_time, sc.dt)
        if u is not None:
            u.check_trial(self.max_steps)
        self._events = (sc.capture_radius**2, _NO_WINDOW if sc.escape is None else sc.escape.as_array())
        #: Several evaders: each one's status (IN_GAME, CAPTURED, ESCAPED) and the disc it
        #: is kept clear by (its planner radius, :func:`held_radius` once out of the game).
        self.several = sc.evader.size > 1
        self.status = np.zeros(sc.evader.size, dtype=np.int8)
        self.evader_radii = np.array(planned.evader.radii, dtype=np.float64)
        #: Limited sensing: what each robot knows (None: every robot knows every position).
        self.knowledge = Knowledge(self.scene, sc.sensing) if sc.sensing is not None else None
        self.recorder = Recorder(self.movers, self.max_steps)
        self.step = 0
        self.outcome = "running"
        self.plans: tuple[Plan, Plan] | None = None  # the last step's, once one was taken
        self.truth: Observation  # the true positions of the current sample, with d_e
        self._observed: Observation | None = None
        self._sample()

    # -- state ----------------------------------------------------------------------------
    @property
    def pursuers(self) -> np.ndarray:
        """(n, 2) true pursuer positions [m]."""
        return self.movers[0].positions

    @property
    def evader(self) -> np.ndarray:
        """(2,) true evader position [m]."""
        return self.movers[1].positions[0]

    @property
    def evaders(self) -> np.ndarray:
        """(m, 2) true positions of every evader [m]."""
        return self.movers[1].positions

    @property
    def time(self) -> float:
        """The current sample's time step·Δt [s]."""
        return self.step * self.scenario.dt

    def observe(self) -> Observation:
        """What every robot senses at the current sample (the truth when sensing is perfect;
        with each robot's View under limited sensing, computed once per sample).

        Under imperfect sensing :meth:`move` calls it (once per sample), since the sensing
        model draws from its generator once per sample. Evaders out of the game are
        observed where they are: they stand still and the world holds them, like an
        obstacle (docs/multi.md). Under limited sensing the views are built from the
        sensed positions."""
        if self._observed is None:
            truth = self.truth
            P, E = truth.pursuers, self.evaders
            if self.sensing is not None:
                P, e = self.sensing.sense(P, E if self.several else truth.evader)
                if self.several:
                    out = self.status != IN_GAME
                    E = np.where(out[:, None], self.evaders, e)
                else:
                    E = e[None, :]
            if self.sensing is None and self.knowledge is None:
                self._observed = truth
            else:
                free = self.status == IN_GAME
                self._observed = planning_observation(
                    truth.t, truth.step, P, E, free, self.evader_radii, self.knowledge
                )
        return self._observed

    def _known(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Whose committed plans each robot may use, per side ((n, n), (m, m) bool): the
        teammates within R_s (true distance, the link they exchange plans over); None
        for both without a sensing range (every robot knows every plan)."""
        if self.knowledge is None or not np.isfinite(self.knowledge.range):
            return None, None
        R = self.knowledge.range
        P, E = self.pursuers, self.evaders
        near = [np.hypot(*(X[:, None, :] - X[None, :, :]).transpose(2, 0, 1)) <= R for X in (P, E)]
        return near[0], near[1]

    def _held_discs(self) -> np.ndarray | None:
        """(h, 3) [x, y, ρ] [m] the discs of the evaders out of the game, or None."""
        if not self.several:
            return None
        out = self.status != IN_GAME
        if not out.any():
            return None
        return np.column_stack([self.evaders[out], self.evader_radii[out]])

    # -- the step ---------------------------------------------------------------------------
    def move(self, pursuer_plan: Plan, evader_plan: Plan) -> None:
        """Both sides move one Δt by their plans, then actuation noise displaces them.

        Movers that steer from the robots' own positions get the sensed ones. Follow it
        with :meth:`close_step` (or call :meth:`advance` for both)."""
        if self.outcome != "running":
            raise RuntimeError(f"the trial has ended ({self.outcome}); start a new World")
        if self.several and (self.status != IN_GAME).any():
            # Out of the game an evader stops, whatever its strategy planned.
            goals = evader_plan.goals.copy()
            out = self.status != IN_GAME
            goals[out] = self.evaders[out]
            evader_plan = dataclasses.replace(evader_plan, goals=goals)
        plans = (pursuer_plan, evader_plan)
        sensing = self.sensing
        stopped = (self.status != IN_GAME) if self.several and (self.status != IN_GAME).any() else None
        known = self._known()
        held = (self._held_discs(), None)
        stops = (None, stopped)
        if sensing is None:
            for s, (mover, plan) in enumerate(zip(self.movers, plans)):
                mover.move(plan, known=known[s], held=held[s], stopped=stops[s])
        else:
            seen = self.observe()
            evaders = seen.evaders if seen.evaders is not None else seen.evader[None, :]
            for s, (mover, plan, sensed) in enumerate(zip(self.movers, plans, (seen.pursuers, evaders))):
                mover.move(plan, sensed, known=known[s], held=held[s], stopped=stops[s])
                if sensing.u.actuation_noise > 0.0:
                    push = sensing.actuation(sensed.shape[0])
                    if stops[s] is not None:
                        push[stops[s]] = 0.0  # out of the game: held where it stopped
                    mover.disturb(push)
        self.plans = plans

    def close_step(self) -> str:
        """Record the new sample and decide the events; returns the outcome."""
        assert self.plans is not None, "close_step() follows move()"
        self.recorder.plan(self.step, self.plans[0])
        self.step += 1
        self._sample()
        return self.outcome

    def advance(self, pursuer_plan: Plan, evader_plan: Plan) -> str:
        """One Δt: :meth:`move`, then :meth:`close_step`; returns the outcome."""
        self.move(pursuer_plan, evader_plan)
        return self.close_step()

    def _sample(self) -> None:
        if self.several:
            self._sample_several()
            return
        P, e = self.pursuers, self.evader
        self.truth = observe(self.time, self.step, P, e)
        self._observed = None
        self.recorder.sample(self.step, P, e, self.truth.encirclement_distance)
        if self.step == 0:  # the trial starts, whatever the start positions (events count after a move)
            self.outcome = "timeout" if self.max_steps == 0 else "running"
        else:  # events(), with the scenario's constants computed once
            code = event_code(P, e, *self._events, self.step, self.max_steps)
            self.outcome = "failed"  # unless the events say otherwise: a non-finite state raises
            self.outcome = _outcome(code, P, e, self.step, self.scenario.dt)

    def _sample_several(self) -> None:
        """:meth:`_sample` with several evaders: each evader still in the game is captured
        (d_c ≤ r_c, Eq. 2) or escapes (leaves the window) by :func:`event_code`; one that
        leaves the game keeps its :func:`held_radius`; the outcome is :func:`several_outcome`."""
        P, E = self.pursuers, self.evaders
        sc = self.scenario
        if self.step > 0:
            self.outcome = "failed"  # unless the events say otherwise: a non-finite state raises
            for k in np.flatnonzero(self.status == IN_GAME):
                code = event_code(P, E[k], *self._events, self.step, self.max_steps)
                _outcome(code, P, E[k], self.step, sc.dt)  # raises on a non-finite position
                if code in (1, 2):
                    self.status[k] = CAPTURED if code == 1 else ESCAPED
                    radii = self.scene.scenario.pursuers.radii
                    plans = self.movers[0].committed_points()
                    self.evader_radii[k] = held_radius(P, radii, E[k], float(self.evader_radii[k]), plans)
            self.outcome = several_outcome(self.status, sc.end, self.step, self.max_steps)
        else:
            self.outcome = "timeout" if self.max_steps == 0 else "running"
        free = self.status == IN_GAME
        self.truth = observe_several(self.time, self.step, P, E, free, self.evader_radii.copy())
        self._observed = None
        self.recorder.sample(self.step, P, E[0], self.truth.encirclement_distance)
        self.recorder.sample_several(self.step, E, self.status)

    # -- results ----------------------------------------------------------------------------
    def trajectory(self, meta: dict | None = None) -> Trajectory:
        """The trial so far; ``meta`` adds to the seed and the model; the cells of the last
        plans (pursuers', then the evader's) are kept for figures."""
        cells: tuple[np.ndarray, ...] = ()
        if self.plans is not None:
            p_plan, e_plan = self.plans
            n, m = self.scenario.pursuers.size, self.scenario.evader.size
            cells = (*(p_plan.cell_polygon(i) for i in range(n)), *(e_plan.cell_polygon(k) for k in range(m)))
        base = {"seed": self.seed, "dynamics": self.scenario.dynamics}
        return self.recorder.trajectory(self.scenario, cells, base | dict(meta or {}))

    def solver_stats(self) -> SolverStats | None:
        """Both movers' :class:`~encircle.control.base.SolverStats`, or None (no solver)."""
        stats = [s for s in (m.solver_stats() for m in self.movers) if s is not None]
        return sum(stats[1:], stats[0]) if stats else None
