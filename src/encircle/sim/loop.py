"""One step of the world, in one place: sense → (the front end plans) → move → record → events.

Every front end advances the world through :class:`World`: :func:`encircle.simulate`
(both sides planned by their strategies), :class:`encircle.envs.PursuitGame` (some robots
commanded by learners) and the ROS 2 world process (plans received over DDS from one
process per robot). One step, from sample k to k + 1::

    obs = world.observe()                  # what the robots sense at sample k (shared)
    p_plan, e_plan = ...                   # the front end: strategies, learners, nodes
    outcome = world.advance(p_plan, e_plan)   # move, actuation noise, record, events

The rules live once each, here and in the modules beside it:

==========================  ==================================================================
rule                        where
==========================  ==================================================================
seeding                     :func:`~encircle.sim.planning.trial_rngs`:
                            ``SeedSequence(seed).spawn(3)``: pursuers' strategy, evader's
                            strategy, sensing and actuation noise
the steps a trial may take  :func:`~encircle.world.scenario.steps_for` (``max_time / Δt``
                            rounded up)
what the planners see       :func:`~encircle.sim.planning.planner_scene`: the scene, radii
                            inflated by the declared error bound
                            (:class:`~encircle.errors.ErrorBoundWarning` when it is less
                            than the noise and delay can add)
which strategy a side runs  :func:`~encircle.sim.planning.team_strategy`
capture, escape, timeout    :func:`~encircle.sim.outcomes.events`; a non-finite position
                            stops the trial with
                            :class:`~encircle.errors.NonFiniteStateError`
the recorded trajectory     :class:`~encircle.sim.recorder.Recorder`
limited sensing             :class:`World` with :class:`~encircle.sim.knowledge.Knowledge`:
                            the Observation carries each robot's View (docs/sensing.md);
                            :func:`~encircle.sim.planning.check_capable`
several evaders             :class:`World`: an evader captured (or, with ``end: count``,
                            escaped) stops and leaves the game, keeping the disc it holds
                            (:func:`~encircle.sim.outcomes.held_radius`) in every cell; the
                            movers get the held discs and the stopped robots;
                            :func:`~encircle.sim.outcomes.several_outcome`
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
from typing import Any

import numpy as np

from ..control.base import Mover, SolverStats, make_mover
from ..core import Observation, Plan, observe, observe_several
from ..errors import ErrorBoundWarning
from ..world.scenario import Scenario, check_scale, error_bound_shortfall, steps_for
from ..world.uncertainty import Uncertainty, uncertainty_from_dict
from .knowledge import Knowledge
from .outcomes import (
    _NO_WINDOW,
    CAPTURED,
    ESCAPED,
    IN_GAME,
    NON_FINITE,
    OUTCOMES,
    _outcome,
    event_code,
    events,
    held_radius,
    non_finite_error,
    several_outcome,
)
from .planning import TrialRngs, check_capable, planner_scene, planning_observation, team_strategy, trial_rngs
from .recorder import Recorder
from .sensing import Sensing
from .trajectory import Trajectory

#: The events (:mod:`.outcomes`), the planners' inputs (:mod:`.planning`) and the recorder
#: (:mod:`.recorder`) have their own modules; their names stay importable from here.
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
