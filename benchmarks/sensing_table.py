"""Capture rate and t_c against the sensing range and the communication mode.

Reads a results store written by ``encircle sweep paper/sensing-modes`` (OA-ECBVC, one
evader) and prints one Markdown row per (R_s, communication): trials, capture rate with
its Wilson 95 % interval, mean and median t_c over the captured trials, timeouts,
collisions. (Every pursuer side by side, the recipe ``paper/sensing``:
``benchmarks/strongest_table.py``.)

    encircle sweep paper/sensing-modes --db sensing-modes.sqlite --jobs 2
    python benchmarks/sensing_table.py sensing-modes.sqlite
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import statistics

from encircle.experiments.stats import wilson_interval

MODES = ("none", "neighbours", "multi-hop", None)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("db")
    args = parser.parse_args()
    rows = sqlite3.connect(args.db).execute(
        "select scenario_params, captured, capture_time, timed_out, collisions from trials where status = 'ok'"
    )
    cells: dict[tuple, list] = {}
    for params, captured, t_c, timed_out, collisions in rows:
        p = json.loads(params)
        cells.setdefault((p.get("sensing_range"), p.get("communication")), []).append(
            (captured, t_c, timed_out, collisions)
        )
    print("| R_s [m] | communication | trials | capture rate (95 % CI) | mean t_c [s] | median t_c [s] | timeouts | collisions |")
    print("|---|---|---|---|---|---|---|---|")
    for key in sorted(cells, key=lambda k: (k[0] is None, k[0] or 0, MODES.index(k[1]))):
        trials = cells[key]
        n = len(trials)
        caught = [t for t in trials if t[0]]
        lo, hi = wilson_interval(len(caught), n)
        times = [t[1] for t in caught]
        r_s = "unlimited" if key[0] is None else f"{key[0]:g}"
        mode = "—" if key[1] is None else key[1]
        print(
            f"| {r_s} | {mode} | {n} | {100 * len(caught) / n:.0f} % ({100 * lo:.0f}–{100 * hi:.0f}) "
            f"| {statistics.mean(times):.2f} | {statistics.median(times):.2f} | {sum(t[2] for t in trials)} "
            f"| {sum(t[3] for t in trials)} |"
        )


if __name__ == "__main__":
    main()
