"""How many starts an evader can escape from whatever the pursuers do.

    python benchmarks/escape_bound.py open --seeds 0:100
    python benchmarks/escape_bound.py fig5 --param obstacles=16 --seeds 0:100 --db strongest.sqlite

A start is *escapable* when a straight run of the evader at full speed leaves the escape
window before any pursuer, whatever it does, can be within r_c of it
(:func:`encircle.experiments.bounds.escape_run`; the certificate is sufficient, not
necessary). No pursuer strategy can promise a capture from such a start: the count bounds
every strategy's capture rate against an evader that plays well. It does *not* bound the
rate against a given evader policy, which may not find the run. With ``--db`` it splits
each stored single-integrator series' losses (trials that ended without capture) into
those from escapable starts and the rest, which a better pursuer could still win, one
row per series and per setting of the other scenario parameters (a sensing range, say;
a parameter a row does not give is the built-in's default).

    python benchmarks/escape_bound.py fig5 --seeds 0:200 --db sensing.sqlite   # the recipe paper/sensing
"""

from __future__ import annotations

import argparse
import json
import sqlite3
from collections import defaultdict

from encircle.experiments.bounds import escape_run
from encircle.experiments.compare import parse_seeds
from encircle.settings import parse_items
from encircle.world import load_scenario
from encircle.world.catalogue import BUILTIN_SCENARIOS


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="scenario parameter")
    ap.add_argument("--seeds", default="0:100")
    ap.add_argument("--db", help="a results database whose losses to split (trials of this scenario)")
    args = ap.parse_args()
    params = parse_items(args.param, "--param")
    seeds = parse_seeds(args.seeds)
    flags = {seed: escape_run(load_scenario(args.scenario, seed=seed, **params)) is not None for seed in seeds}
    n_esc = sum(flags.values())
    label = args.scenario + "".join(f" {k}={v}" for k, v in params.items())
    print(f"{label}: {n_esc}/{len(seeds)} starts escapable (a straight run beats every pursuer)")
    print(f"  so no pursuer strategy can promise more than {len(seeds) - n_esc}/{len(seeds)} captures")
    if not args.db:
        return
    con = sqlite3.connect(f"file:{args.db}?mode=ro", uri=True)
    con.row_factory = sqlite3.Row
    rows = con.execute(
        "SELECT * FROM trials WHERE status = 'ok' AND scenario = ? AND coalesce(dynamics, 'single') = 'single'",
        (args.scenario,),  # no dynamics stored: the scenario's own, the built-ins' single integrator
    ).fetchall()
    builtin = BUILTIN_SCENARIOS.get(args.scenario)
    defaults = {k: default for k, (default, _) in builtin.params.items()} if builtin else {}
    cells: dict[tuple, list] = defaultdict(list)
    for r in rows:
        sp = defaults | json.loads(r["scenario_params"] or "{}")
        if any(str(sp.get(k)) != str(v) for k, v in params.items()) or r["seed"] not in flags:
            continue
        setting = " ".join(f"{k}={v}" for k, v in sorted(sp.items()) if k not in params and v != defaults.get(k))
        cells[(setting or "—", r["evader"], r["pursuers"], r["pursuer_params"] or "")].append(r)
    print("\n| setting | evader | pursuers | trials | not captured | of them from escapable starts | from the other starts |")
    print("|---|---|---|---|---|---|---|")
    for (setting, evader, pursuers, pp), group in sorted(cells.items()):
        lost = [r for r in group if not r["captured"]]
        certified = sum(flags[r["seed"]] for r in lost)
        name = pursuers + ("" if pp in ("", "{}") else f" {pp}")
        print(f"| {setting} | {evader} | {name} | {len(group)} | {len(lost)} | {certified} | {len(lost) - certified} |")


if __name__ == "__main__":
    main()
