"""Receding-horizon planner timing: QP solve time per robot per step, horizons 10 and 20.

Runs OA-ECBVC pursuers and the Voronoi evader as triple integrators on ``forest`` and
``fig5`` (16 obstacles) and times every QP (the solver's own time — DAQP: set-up +
solve, OSQP: update + solve — and the whole :meth:`TripleMPC.solve` call with the
condensing, the exact check and the repair). The reference, in the same process, is
the time of one strategy ``plan`` call per step (the cells).

    python benchmarks/mpc.py [--seeds 3] [--steps 150] [--solver daqp,osqp]

Targets at horizon 10: median ≤ 0.3 ms, p95 ≤ 1 ms (solver time).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from encircle.control.mpc import MPCSettings, TripleMPC
from encircle.control.triple import TripleIntegratorMover
from encircle.core import observe
from encircle.strategies import make_strategy
from encircle.world import load_scenario
from encircle.world.scene import Scene


def run(scenario: str, seed: int, horizon: int, steps: int, solver: str = "daqp") -> dict:
    sc = load_scenario(scenario, seed=seed, **({"obstacles": 16} if scenario == "fig5" else {}))
    scene = Scene.from_scenario(sc)
    ps, es = make_strategy("oa-ecbvc", "pursuer"), make_strategy("voronoi-centroid", "evader")
    rng = np.random.default_rng(seed)
    ps.reset(scene, rng)
    es.reset(scene, rng)
    settings = MPCSettings(horizon_steps=horizon, solver=solver)
    kw = {"obstacles": scene.obstacles, "settings": settings}
    pm = TripleIntegratorMover(sc.pursuers.positions, sc.pursuers.max_speed, sc.dt, radii=sc.pursuers.radii, **kw)
    em = TripleIntegratorMover(sc.evader.positions, sc.evader.max_speed, sc.dt, radii=sc.evader.radii, **kw)
    wall: list[float] = []
    original = TripleMPC.solve

    def timed(self, *a, **k):
        t0 = time.perf_counter()
        out = original(self, *a, **k)
        wall.append(1e3 * (time.perf_counter() - t0))
        return out

    TripleMPC.solve = timed
    plan_ms = []
    try:
        for k in range(steps):
            obs = observe(k * sc.dt, k, pm.positions, em.positions[0])
            t0 = time.perf_counter()
            pp, ep = ps.plan(obs), es.plan(obs)
            plan_ms.append(1e3 * (time.perf_counter() - t0))
            pm.move(pp)
            em.move(ep)
            if np.min(np.hypot(*(pm.positions - em.positions[0]).T)) <= sc.capture_radius:
                break
    finally:
        TripleMPC.solve = original
    solver_ms = np.array(pm.solve_ms + em.solve_ms)
    fallbacks = pm.statuses["fallback"] + em.statuses["fallback"]
    repairs = pm.statuses["repaired"] + em.statuses["repaired"]
    return {"solver": solver_ms, "wall": np.array(wall), "plan": np.array(plan_ms), "fallbacks": fallbacks, "repairs": repairs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--solver", default="daqp", help="comma-separated: daqp, osqp")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'solver':>6} {'horizon':>7} {'scenario':>8} {'solves':>7} {'QP med':>9} {'QP p95':>9} {'call med':>9} "
          f"{'call p95':>9} {'plan/step':>9} {'ratio':>6} {'repairs':>7} {'fallbacks':>9}")
    for solver in args.solver.split(","):
        run("forest", 0, 10, 5, solver)  # compile the kernels, warm the caches
        for horizon in (10, 20):
            for scenario in ("forest", "fig5"):
                row(solver, horizon, scenario, args)
    print("QP = the solver's own time per robot per step [ms] (DAQP: set-up + solve; OSQP: update + solve);")
    print("call = the whole TripleMPC.solve (wall clock), with the condensing, the exact check and the repair;")
    print("plan/step = one strategy plan call (all cells of a side); ratio = QP median / plan median.")


def row(solver: str, horizon: int, scenario: str, args: argparse.Namespace) -> None:
        rs = [run(scenario, s, horizon, args.steps, solver) for s in range(args.seeds)]
        solver_ms = np.concatenate([r["solver"] for r in rs])
        wall = np.concatenate([r["wall"] for r in rs])
        plan = np.concatenate([r["plan"] for r in rs])
        med = float(np.median(solver_ms))
        print(
            f"{solver:>6} {horizon:>7} {scenario:>8} {solver_ms.size:>7} {med:>8.3f}m {np.percentile(solver_ms, 95):>8.3f}m "
            f"{np.median(wall):>8.3f}m {np.percentile(wall, 95):>8.3f}m "
            f"{np.median(plan):>8.3f}m "
            f"{med / np.median(plan):>6.2f} {sum(r['repairs'] for r in rs):>7} {sum(r['fallbacks'] for r in rs):>9}"
        )


if __name__ == "__main__":
    main()
