"""How many starts an evader can escape from whatever the pursuers do.

    python benchmarks/escape_bound.py open --seeds 0:100
    python benchmarks/escape_bound.py fig5 --param obstacles=16 --seeds 0:100 --db strongest.sqlite

A start is *escapable* when some straight run of the evader at its full speed v_e reaches
the outside of the escape window such that, at every point y of the run,

    ‖p_i − y‖ − r_c  >  v_p · ‖y − p_e‖ / v_e      for every pursuer i,

and the run keeps r_e clear of every obstacle. A pursuer then cannot be within r_c of the
evader at any moment (it would have to cover ‖p_i − y‖ − r_c by the time the evader is at
y), whatever it does, obstacles only slowing it further; every point of the run also stays
in the evader's own Voronoi cell, so an evader confined to that cell (all of ours) can take
it. The certificate is sufficient, not necessary: a start it misses may still be escapable
along a bent path.

It bounds every pursuer strategy's capture rate against an evader that plays well: no
strategy can capture from an escapable start against such an evader. It does *not* bound
the rate against a given evader policy, which may not find the run. With ``--db`` it also
splits each stored series' escapes (trials that ended without capture) into those from
escapable starts and the rest, which are the ones a better pursuer could still win.

Directions are sampled every 0.25°, points along each run every 0.01 m.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
from collections import defaultdict

import numpy as np

from encircle.experiments.compare import parse_seeds
from encircle.world import load_scenario


def _clear_of_obstacles(start: np.ndarray, ends: np.ndarray, obstacles, radius: float) -> np.ndarray:
    """(k,) True where the segment start→ends[j] keeps more than ``radius`` from every obstacle."""
    if not obstacles:
        return np.ones(len(ends), bool)
    from shapely import LineString, Polygon

    polys = [Polygon(o) for o in obstacles]
    return np.array([all(LineString([start, end]).distance(q) > radius for q in polys) for end in ends])


def escapable(scenario, directions: int = 1440, spacing: float = 0.01) -> tuple[bool, float]:
    """(whether the start is escapable, the evader's run length [m] along the best direction
    found, or nan). One evader only; the escape window must be set."""
    if scenario.escape is None or scenario.evader.size != 1:
        raise SystemExit(f"{scenario.name}: needs one evader and an escape window")
    P = scenario.pursuers.positions
    e = scenario.evader.positions[0]
    k = scenario.pursuers.max_speed / scenario.evader.max_speed
    rc = scenario.capture_radius
    w = scenario.escape
    theta = np.arange(directions) * (2 * np.pi / directions)
    u = np.column_stack([np.cos(theta), np.sin(theta)])
    # distance along each direction to just outside the window (one evader step beyond)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(u[:, 0] > 0, (w.xmax - e[0]) / u[:, 0], np.where(u[:, 0] < 0, (w.xmin - e[0]) / u[:, 0], np.inf))
        ty = np.where(u[:, 1] > 0, (w.ymax - e[1]) / u[:, 1], np.where(u[:, 1] < 0, (w.ymin - e[1]) / u[:, 1], np.inf))
    length = np.minimum(tx, ty) + scenario.evader.max_speed * scenario.dt
    s = np.arange(0.0, float(length.max()) + spacing, spacing)
    ok = np.ones(directions, bool)
    for j in range(directions):
        y = e[None, :] + s[s <= length[j], None] * u[j][None, :]
        d = np.hypot(y[:, None, 0] - P[None, :, 0], y[:, None, 1] - P[None, :, 1]).min(axis=1)
        ok[j] = bool(np.all(d - rc > k * np.hypot(*(y - e).T)))
    if ok.any():
        idx = np.flatnonzero(ok)
        ends = e[None, :] + length[idx, None] * u[idx]
        clear = _clear_of_obstacles(e, ends, scenario.obstacles, float(scenario.evader.radii[0]))
        idx = idx[clear]
        if len(idx):
            return True, float(length[idx].min())
    return False, float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="scenario parameter")
    ap.add_argument("--seeds", default="0:100")
    ap.add_argument("--db", help="a results database whose escapes to split (trials of this scenario)")
    args = ap.parse_args()
    params = {}
    for item in args.param:
        key, value = item.split("=", 1)
        params[key] = int(value) if value.lstrip("-").isdigit() else value
    seeds = parse_seeds(args.seeds)
    flags = {}
    for seed in seeds:
        flags[seed], _ = escapable(load_scenario(args.scenario, seed=seed, **params))
    n_esc = sum(flags.values())
    label = args.scenario + "".join(f" {k}={v}" for k, v in params.items())
    print(f"{label}: {n_esc}/{len(seeds)} starts escapable (a straight run beats every pursuer)")
    print(f"  so no pursuer strategy can promise more than {len(seeds) - n_esc}/{len(seeds)} captures")
    if not args.db:
        return
    con = sqlite3.connect(f"file:{args.db}?mode=ro", uri=True)
    con.row_factory = sqlite3.Row
    rows = con.execute(
        "SELECT * FROM trials WHERE status = 'ok' AND scenario = ? AND dynamics = 'single'", (args.scenario,)
    ).fetchall()
    cells: dict[tuple, list] = defaultdict(list)
    for r in rows:
        sp = json.loads(r["scenario_params"] or "{}")
        if any(str(sp.get(k)) != str(v) for k, v in params.items()) or r["seed"] not in flags:
            continue
        cells[(r["evader"], r["pursuers"], r["pursuer_params"] or "")].append(r)
    print("\n| evader | pursuers | trials | not captured | of them from escapable starts | from the other starts |")
    print("|---|---|---|---|---|---|")
    for (evader, pursuers, pp), group in sorted(cells.items()):
        lost = [r for r in group if not r["captured"]]
        certified = sum(flags[r["seed"]] for r in lost)
        name = pursuers + ("" if pp in ("", "{}") else f" {pp}")
        print(f"| {evader} | {name} | {len(group)} | {len(lost)} | {certified} | {len(lost) - certified} |")


if __name__ == "__main__":
    main()
