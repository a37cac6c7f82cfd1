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

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control import MOVERS
from ..core import DEFAULT_EVADER, DEFAULT_PURSUERS, Plan, observe
from ..errors import unknown_name
from ..metrics import Metrics, compute_metrics
from ..strategies.base import Strategy, make_strategy
from ..world.scenario import Scenario
from ..world.scene import Scene
from ..world.uncertainty import Uncertainty, uncertainty_from_dict
from .sensing import Sensing
from .trajectory import Trajectory

__all__ = ["DEFAULT_EVADER", "DEFAULT_PURSUERS", "Result", "observe", "simulate", "team_strategy"]

@dataclass(frozen=True, eq=False)
class Result:
    """A finished trial: its trajectory and its metrics."""

    trajectory: Trajectory
    metrics: Metrics
    pursuer_plan: Plan | None = None
    evader_plan: Plan | None = None


def team_strategy(spec: str | Strategy | None, team: Any, side: str, params: dict[str, Any] | None = None) -> Strategy:
    """The strategy one side runs: ``spec`` (a name or an instance), else the scenario
    team's ``strategy``, else the default (oa-ecbvc / voronoi-centroid). The team's
    ``params`` belong to the team's own strategy (or the default one): they are merged
    under ``params`` only when that one runs."""
    if isinstance(spec, Strategy):
        if params:
            raise ValueError("pass params to the Strategy's constructor, not to simulate")
        return spec
    own = team.strategy or (DEFAULT_PURSUERS if side == "pursuer" else DEFAULT_EVADER)
    name = spec or own
    merged = (dict(team.params) if name == own else {}) | dict(params or {})
    return make_strategy(name, side, merged)  # type: ignore[arg-type]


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
    uncertainty: Uncertainty | dict[str, Any] | None = None,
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
    uncertainty : sensing/actuation uncertainty (:class:`~encircle.world.uncertainty.Uncertainty`
        or its mapping); default the scenario's ``uncertainty`` (none).
    """
    if not isinstance(scenario, Scenario):
        from ..world.loader import load_scenario

        scenario = load_scenario(scenario, seed=seed)
    sc = scenario
    p_strategy = team_strategy(pursuers, sc.pursuers, "pursuer", pursuer_params)
    e_strategy = team_strategy(evader, sc.evader, "evader", evader_params)
    scene = Scene.from_scenario(sc)
    if uncertainty is not None:
        sc = scenario = dataclasses.replace(sc, uncertainty=uncertainty_from_dict(uncertainty))
    sensing = None
    if sc.uncertainty is not None and sc.uncertainty.active:
        sensing = Sensing(sc.uncertainty, np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2]))
        if sc.uncertainty.inflation > 0:
            scene = Scene(_inflated(sc, sc.uncertainty.inflation), scene.obstacles, scene.max_vertices)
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
    if dyn != sc.dynamics:
        sc = dataclasses.replace(sc, dynamics=dyn)
    p_mover = _mover(MOVERS[dyn], scene.scenario.pursuers, scene, dt)
    e_mover = _mover(MOVERS[dyn], scene.scenario.evader, scene, dt)
    P_hist[0] = p_mover.positions
    E_hist[0] = e_mover.positions[0]
    derivatives = _DerivativeHistory(p_mover, e_mover, steps + 1) if dyn != "single" else None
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
        p_obs = e_obs = obs
        if sensing is not None:
            sensing.record(obs.pursuers, obs.evader)
            p_obs = observe(k * dt, k, *sensing.observe("pursuer"))
            e_obs = observe(k * dt, k, *sensing.observe("evader"))
        t0 = time.perf_counter()
        p_plan = p_strategy.plan(p_obs)
        e_plan = e_strategy.plan(e_obs)
        planning += time.perf_counter() - t0
        phase[k] = p_plan.info.get("phase", -1)
        if "box" in p_plan.info:
            box[k] = p_plan.info["box"]
        if sensing is None:
            P = p_mover.move(p_plan)
            e = e_mover.move(e_plan)[0]
        else:
            P = _move(p_mover, p_plan, p_obs.pursuers, sensing)
            e = _move(e_mover, e_plan, e_obs.evader[None, :], sensing)[0]
        k += 1
        if derivatives is not None:
            derivatives.record(k)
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
        **(derivatives.fields(T) if derivatives is not None else {}),
    )
    metrics = compute_metrics(traj, scene.obstacles, 1e3 * planning / max(k, 1))
    if derivatives is not None:
        metrics = dataclasses.replace(metrics, **_solver_stats(p_mover, e_mover))
    return Result(traj, metrics, p_plan, e_plan)


def _inflated(sc: Scenario, by: float) -> Scenario:
    """The scenario the planners see under a declared error bound: every radius + ``by``."""
    return dataclasses.replace(
        sc,
        pursuers=dataclasses.replace(sc.pursuers, radii=sc.pursuers.radii + by),
        evader=dataclasses.replace(sc.evader, radii=sc.evader.radii + by),
    )


def _mover(cls: Any, team: Any, scene: Scene, dt: float) -> Any:
    """A side's mover; models that declare ``accepts`` get their limits and the scene."""
    accepts = getattr(cls, "accepts", None)
    if accepts is None:
        return cls(team.positions, team.max_speed, dt)
    extra = {"radii": team.radii, "obstacles": scene.obstacles, "settings": scene.scenario.mpc}
    kwargs = {key: extra[key] if key in extra else getattr(team, key) for key in accepts}
    return cls(team.positions, team.max_speed, dt, **kwargs)


def _move(mover: Any, plan: Plan, observed: np.ndarray, sensing: Sensing) -> np.ndarray:
    """Move under uncertainty: movers that plan from the sensed positions get them; then
    actuation noise displaces every robot."""
    if getattr(mover, "plans_from_observed", False):
        mover.move(plan, observed=observed)
    else:
        mover.move(plan)
    if sensing.u.actuation_noise > 0.0:
        d = sensing.actuation(mover.positions.shape[0])
        if hasattr(mover, "disturb"):
            mover.disturb(d)
        else:
            mover.positions = mover.positions + d
    return mover.positions


class _DerivativeHistory:
    """Velocities (and accelerations, headings when the model has them) per sample."""

    def __init__(self, p_mover: Any, e_mover: Any, size: int):
        self.movers = {"pursuer": p_mover, "evader": e_mover}
        self.arrays: dict[str, np.ndarray] = {}
        for side, m in self.movers.items():
            for name in ("velocities", "accelerations", "headings"):
                value = getattr(m, name, None)
                if value is not None:
                    value = np.asarray(value)
                    self.arrays[f"{side}_{name}"] = np.zeros((size,) + value.shape)
        self.record(0)

    def record(self, k: int) -> None:
        for key, arr in self.arrays.items():
            side, name = key.split("_", 1)
            arr[k] = getattr(self.movers[side], name)

    def fields(self, T: int) -> dict[str, np.ndarray]:
        """Trajectory fields: pursuers (T, n, …), evader (T, …) without the robot axis."""
        return {k: (v[:T] if k.startswith("pursuer") else v[:T, 0]) for k, v in self.arrays.items()}


def _solver_stats(p_mover: Any, e_mover: Any) -> dict[str, Any]:
    times = [t for m in (p_mover, e_mover) for t in getattr(m, "solve_ms", [])]
    fallbacks = sum(getattr(m, "fallbacks", 0) for m in (p_mover, e_mover))
    if not times:
        return {"fallbacks": fallbacks}
    t = np.asarray(times)
    return {"solve_ms_median": float(np.median(t)), "solve_ms_p95": float(np.percentile(t, 95)), "fallbacks": int(fallbacks)}
