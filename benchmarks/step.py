"""Microseconds per full team step: every pursuer's OA-ECBVC and goal plus the evader's cell.

    python benchmarks/step.py            # the full grid, with the reference where it is affordable
    python benchmarks/step.py --quick    # n ∈ {4, 7, 20}, m ∈ {0, 16, 200}

For each team size n and obstacle count m it builds a random scene at the forest's
obstacle density (16 per 400 m², the arena growing with m, the team in the middle),
times the registered strategies' ``plan`` calls (median over repeats), and — for the
smaller scenes — a straightforward reference of the same step: each obstacle's
separating plane from the QP of Eq. (11) solved by scipy (SLSQP), the cells built by
shapely half-plane intersections. It prints the ratio. Then the public
``encircle.oa_ecbvc_cells`` on the forest's configuration (n = 7, m = 16) with the
obstacles as a list, as a packed set, the compiled kernels alone and the reference, in the
same run; last, the whole simulated step (both teams, metrics, recording) of the forest.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

import encircle
from encircle.core import observe
from encircle.strategies import make_strategy
from encircle.world.builtin import random_convex_polygon
from encircle.world.scenario import Box, Scenario, Team
from encircle.world.scene import Scene

DENSITY = 16 / 400.0  # obstacles per m², as in the forest


def random_scene(n: int, m: int, seed: int = 0) -> Scenario:
    rng = np.random.default_rng(seed)
    side = max(20.0, math.sqrt(m / DENSITY))
    c = np.array([side / 2, side / 2])
    ring = max(4.0, 0.6 * math.sqrt(n) * 1.5)
    P: list[np.ndarray] = []
    while len(P) < n:
        p = c + rng.uniform(-ring, ring, 2)
        if np.hypot(*(p - c)) > 1.5 and all(np.hypot(*(p - q)) > 0.5 for q in P):
            P.append(p)
    robots = np.vstack([*P, c])
    obs = []
    centres: list[np.ndarray] = []
    while len(obs) < m:
        r = rng.uniform(0.4, 1.0)
        o = rng.uniform(r, side - r, 2)
        if np.hypot(*(robots - o).T).min() < r + 0.4:
            continue
        if centres and (np.hypot(*(np.array(centres) - o).T)).min() < 2.0 * r + 0.2:
            continue
        obs.append(random_convex_polygon(rng, o, r))
        centres.append(o)
    world = Box(0.0, 0.0, side, side)
    return Scenario(
        name=f"bench-{n}-{m}",
        dt=0.1,
        max_time=60.0,
        capture_radius=1.0,
        world=world,
        pursuers=Team(np.array(P), np.full(n, 0.15), 1.0),
        evader=Team(c[None, :], np.array([0.15]), 0.9),
        obstacles=tuple(obs),
    )


def time_strategies(sc: Scenario, repeats: int) -> float:
    scene = Scene.from_scenario(sc)
    ps, es = make_strategy("oa-ecbvc", "pursuer"), make_strategy("voronoi-centroid", "evader")
    ps.reset(scene, np.random.default_rng(0))
    es.reset(scene, np.random.default_rng(1))
    obs = observe(0.0, 0, sc.pursuers.positions, sc.evader.positions[0])
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(20):
            ps.plan(obs)
            es.plan(obs)
        samples.append((time.perf_counter() - t0) / 20)
    return statistics.median(samples) * 1e6


def reference_step(sc: Scenario) -> None:
    """The same step, written plainly: scipy QP per obstacle (Eq. 11), shapely cells."""
    from scipy.optimize import minimize
    from shapely import Polygon, box

    P, e = sc.pursuers.positions, sc.evader.positions[0]
    half = np.abs(P - e).max(axis=0)
    E = box(e[0] - half[0], e[1] - half[1], e[0] + half[0], e[1] + half[1])
    big = 1e4

    def halfplane(a: np.ndarray, b: float) -> Polygon:
        a = a / np.linalg.norm(a)
        t = np.array([-a[1], a[0]])
        p0 = a * b
        return Polygon([p0 - big * t, p0 + big * t, p0 + big * t - big * a, p0 - big * t - big * a])

    def obstacle_plane(p: np.ndarray, verts: np.ndarray) -> tuple[np.ndarray, float]:
        cons = {"type": "ineq", "fun": lambda a: (verts - p) @ a - 1.0, "jac": lambda a: verts - p}
        res = minimize(lambda a: a @ a, np.ones(2), jac=lambda a: 2 * a, constraints=[cons], method="SLSQP")
        a = res.x / np.linalg.norm(res.x)
        return a, float(np.min(verts @ a))

    for i, p in enumerate(P):
        cell = E
        for j, q in enumerate([*P, e]):
            if j == i:
                continue
            a = q - p
            buf = sc.pursuers.radii[i] if j < len(P) else 0.0
            cell = cell.intersection(halfplane(a, float(a @ (p + q) / 2 / np.linalg.norm(a)) - buf))
        for verts in sc.obstacles:
            a, b = obstacle_plane(p, verts)
            cell = cell.intersection(halfplane(a, b - sc.pursuers.radii[i]))
        _ = cell.centroid
    world = box(sc.world.xmin, sc.world.ymin, sc.world.xmax, sc.world.ymax)
    cell = world
    for q in P:
        a = q - e
        cell = cell.intersection(halfplane(a, float(a @ (q + e) / 2 / np.linalg.norm(a))))
    for verts in sc.obstacles:
        a, b = obstacle_plane(e, verts)
        cell = cell.intersection(halfplane(a, b - sc.evader.radii[0]))
    _ = cell.centroid


def time_reference(sc: Scenario) -> float:
    reference_step(sc)
    t0 = time.perf_counter()
    reference_step(sc)
    return (time.perf_counter() - t0) * 1e6


def kernel_only(sc: Scenario, repeats: int) -> float:
    """The compiled pursuer-cell kernel alone (Eq. 8 box), best of ``repeats`` × 200 calls [µs]."""
    from encircle.cells import eq8_half, pursuer_cells_kernel

    scene = Scene.from_scenario(sc)
    P, e, r = sc.pursuers.positions, sc.evader.positions[0], np.ascontiguousarray(sc.pursuers.radii)
    hx, hy = eq8_half(P, e)
    box = np.array([e[0] - hx, e[1] - hy, e[0] + hx, e[1] + hy])
    pursuer_cells_kernel(P, r, e, box, scene.packed)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(200):
            pursuer_cells_kernel(P, r, e, box, scene.packed)
        best = min(best, (time.perf_counter() - t0) / 200)
    return best * 1e6


def public_call(sc: Scenario, repeats: int) -> dict[str, float]:
    """``encircle.oa_ecbvc_cells`` on ``sc``'s configuration, best of ``repeats`` × 200
    calls [µs]: with the obstacles as a list of arrays, as a packed set built once, both
    compiled kernels alone on the packed set (the same cells), and the shapely + scipy
    reference of the same cells."""
    from encircle.cells import _cells_of, eq8_half
    from encircle.geometry.obstacles import pack_obstacles

    P, e = sc.pursuers.positions, sc.evader.positions[0]
    radius, r_e = float(sc.pursuers.radii[0]), float(sc.evader.radii[0])
    world = [sc.world.xmin, sc.world.ymin, sc.world.xmax, sc.world.ymax]
    polygons = [np.array(o) for o in sc.obstacles]
    packed = pack_obstacles(polygons)
    radii = np.ascontiguousarray(sc.pursuers.radii)
    hx, hy = eq8_half(P, e)
    box = np.array([e[0] - hx, e[1] - hy, e[0] + hx, e[1] + hy])
    bound = np.array(world, dtype=np.float64)

    def best(call) -> float:
        call()
        out = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(200):
                call()
            out = min(out, (time.perf_counter() - t0) / 200)
        return out * 1e6

    kw = {"pursuer_radius": radius, "evader_radius": r_e, "world": world}
    return {
        "public call, list of arrays": best(lambda: encircle.oa_ecbvc_cells(P, e, polygons, **kw)),
        "public call, packed set": best(lambda: encircle.oa_ecbvc_cells(P, e, packed, **kw)),
        "compiled kernels alone": best(lambda: _cells_of(P, radii, e, r_e, box, bound, packed.packed)),
        "pack_obstacles (once per set)": best(lambda: pack_obstacles(polygons)),
        "shapely + scipy reference": time_reference(sc),
    }


def whole_step(repeats: int) -> float:
    sc = encircle.load_scenario("forest")
    encircle.simulate(sc)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = encircle.simulate(sc)
        samples.append((time.perf_counter() - t0) / r.metrics.steps)
    return statistics.median(samples) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smaller grid")
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    ns = (4, 7, 20) if args.quick else (4, 7, 10, 20, 50)
    ms = (0, 16, 200) if args.quick else (0, 16, 50, 200, 1000)
    time_strategies(random_scene(4, 16), 2)  # compile
    print(f"{'n':>3} {'m':>5} {'encircle µs':>12} {'reference µs':>13} {'ratio':>8}")
    table = {}
    for n in ns:
        for m in ms:
            sc = random_scene(n, m)
            us = time_strategies(sc, args.repeats)
            table[n, m] = us
            ref = time_reference(sc) if n * (m + n) <= 20 * 70 else math.nan
            ratio = f"{ref / us:8.0f}×" if math.isfinite(ref) else "       —"
            reft = f"{ref:13.0f}" if math.isfinite(ref) else "            —"
            print(f"{n:3d} {m:5d} {us:12.1f} {reft} {ratio}")
    for n in ns:
        if (n, 16) in table and (n, ms[-1]) in table:
            print(f"n={n}: m={ms[-1]} costs {table[n, ms[-1]] / table[n, 16]:.2f}× m=16")
    for n, m in ((7, 16), (20, 200)):
        print(f"compiled pursuer-cell kernel alone, n={n}, m={m}: {kernel_only(random_scene(n, m), 10):.1f} µs")
    forest = encircle.load_scenario("forest")
    rows = public_call(forest, args.repeats)
    kernels, ref = rows["compiled kernels alone"], rows["shapely + scipy reference"]
    print("oa_ecbvc_cells, forest (n=7, m=16), every cell and centroid:")
    for label, us in rows.items():
        speedup = f"{ref / us:8.0f}× faster than the reference"
        print(f"  {label:32s} {us:10.1f} µs  {us / kernels:7.2f}× the kernels  {speedup}")
    print(f"whole simulated step, forest (n=7, m=16): {whole_step(max(3, args.repeats // 3)):.1f} µs")


if __name__ == "__main__":
    main()
