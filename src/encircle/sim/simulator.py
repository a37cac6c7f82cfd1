"""The closed loop: observe → plan (where to go) → move (how to move) → record → events.

>>> from encircle import simulate
>>> result = simulate("forest")          # doctest: +SKIP
>>> result.metrics.captured, result.metrics.capture_time  # doctest: +SKIP

Fixed step Δt; the trial ends on capture (d_c ≤ r_c), escape (the evader leaves the
escape window) or timeout (max_time). Both sides plan on the same observation, then
move simultaneously. Randomness comes only from ``seed`` (one child generator per
side), so a scenario and seed give a bit-identical trajectory.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control import MOVERS
from ..errors import unknown_name
from ..geometry._kernels import encirclement_distance
from ..metrics import Metrics, compute_metrics
from ..strategies.base import Observation, Plan, Scene, Strategy, make_strategy
from ..world.scenario import Scenario
from .trajectory import Trajectory

__all__ = ["simulate", "Result", "observe", "DEFAULT_PURSUERS", "DEFAULT_EVADER"]

DEFAULT_PURSUERS = "oa-ecbvc"
DEFAULT_EVADER = "voronoi-centroid"


@dataclass(frozen=True, eq=False)
class Result:
    """A finished trial: its trajectory and its metrics."""

    trajectory: Trajectory
    metrics: Metrics
    pursuer_plan: Plan | None = None
    evader_plan: Plan | None = None


def observe(t: float, step: int, pursuers: np.ndarray, evader: np.ndarray) -> Observation:
    """The Observation every planner sees, with d_e (Eq. 1) computed once."""
    return Observation(t, step, pursuers, evader, encirclement_distance(pursuers, evader[0], evader[1]))


def _strategy(spec: str | Strategy | None, side: str, default: str, params: dict[str, Any] | None) -> Strategy:
    if isinstance(spec, Strategy):
        if params:
            raise ValueError("pass params to the Strategy's constructor, not to simulate")
        return spec
    return make_strategy(spec or default, side, params)  # type: ignore[arg-type]


def simulate(
    scenario: Scenario | str,
    pursuers: str | Strategy | None = None,
    evader: str | Strategy | None = None,
    *,
    seed: int = 0,
    pursuer_params: dict[str, Any] | None = None,
    evader_params: dict[str, Any] | None = None,
    max_time: float | None = None,
    dynamics: str | None = None,
) -> Result:
    """Run one trial and return its trajectory and metrics.

    Parameters
    ----------
    scenario : a Scenario, or a built-in name / scenario file (loaded with ``seed``).
    pursuers, evader : strategy names (or instances); default the scenario's own
        ``strategy`` keys, else ``oa-ecbvc`` and ``voronoi-centroid``.
    seed : int, seeds the random layout of built-ins and every strategy's generator.
    pursuer_params, evader_params : strategy parameters by name (merged over the
        scenario's ``params``).
    max_time : overrides the scenario's ``max_time`` [s].
    dynamics : robot model of both sides (a name in ``encircle.control.MOVERS``);
        default the scenario's ``dynamics`` (``single``).
    """
    if not isinstance(scenario, Scenario):
        from ..world.loader import load_scenario

        scenario = load_scenario(scenario, seed=seed)
    sc = scenario
    p_params = dict(sc.pursuers.params) | dict(pursuer_params or {}) if not isinstance(pursuers, Strategy) else None
    e_params = dict(sc.evader.params) | dict(evader_params or {}) if not isinstance(evader, Strategy) else None
    p_strategy = _strategy(pursuers or sc.pursuers.strategy, "pursuer", DEFAULT_PURSUERS, p_params)
    e_strategy = _strategy(evader or sc.evader.strategy, "evader", DEFAULT_EVADER, e_params)
    scene = Scene.from_scenario(sc)
    p_rng, e_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    p_strategy.reset(scene, p_rng)
    e_strategy.reset(scene, e_rng)

    dt = sc.dt
    steps = sc.max_steps if max_time is None else int(np.ceil(max_time / dt - 1e-9))
    n = sc.pursuers.size
    P_hist = np.empty((steps + 1, n, 2))
    E_hist = np.empty((steps + 1, 2))
    d_e_hist = np.empty(steps + 1)
    phase = np.full(steps + 1, -1, dtype=np.int8)
    box = np.full((steps + 1, 4), np.nan)
    dyn = dynamics or sc.dynamics
    if dyn not in MOVERS:
        raise unknown_name("dynamics", dyn, MOVERS)
    p_mover = MOVERS[dyn](sc.pursuers.positions, sc.pursuers.max_speed, dt)
    e_mover = MOVERS[dyn](sc.evader.positions, sc.evader.max_speed, dt)
    P_hist[0] = p_mover.positions
    E_hist[0] = e_mover.positions[0]
    r_c2 = sc.capture_radius**2
    escape = sc.escape.as_array() if sc.escape is not None else None
    planning = 0.0
    p_plan = e_plan = None
    k = 0
    while True:
        obs = observe(k * dt, k, p_mover.positions, e_mover.positions[0])
        d_e_hist[k] = obs.encirclement_distance
        if k == steps:
            break
        t0 = time.perf_counter()
        p_plan = p_strategy.plan(obs)
        e_plan = e_strategy.plan(obs)
        planning += time.perf_counter() - t0
        phase[k] = p_plan.info.get("phase", -1)
        if "box" in p_plan.info:
            box[k] = p_plan.info["box"]
        P = p_mover.move(p_plan)
        e = e_mover.move(e_plan)[0]
        k += 1
        P_hist[k] = P
        E_hist[k] = e
        dc2 = np.min((P[:, 0] - e[0]) ** 2 + (P[:, 1] - e[1]) ** 2)
        if dc2 <= r_c2:
            d_e_hist[k] = observe(k * dt, k, P, e).encirclement_distance
            break
        if escape is not None and not (escape[0] <= e[0] <= escape[2] and escape[1] <= e[1] <= escape[3]):
            d_e_hist[k] = observe(k * dt, k, P, e).encirclement_distance
            break
    T = k + 1
    cells: tuple[np.ndarray, ...] = ()
    if p_plan is not None and e_plan is not None:
        cells = tuple(p_plan.cell_polygon(i) for i in range(n)) + (e_plan.cell_polygon(0),)
    traj = Trajectory(
        scenario=sc,
        t=np.round(np.arange(T) * dt, 9),
        pursuers=P_hist[:T],
        evader=E_hist[:T],
        encirclement_distance=d_e_hist[:T],
        phase=phase[:T],
        box=box[:T],
        cells=cells,
        meta={"pursuers": p_strategy.name, "evader": e_strategy.name, "seed": seed, "dynamics": dyn},
    )
    metrics = compute_metrics(traj, scene.obstacles, 1e3 * planning / max(k, 1))
    return Result(traj, metrics, p_plan, e_plan)
