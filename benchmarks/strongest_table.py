"""The side-by-side table of a sweep of several pursuer series: the strongest-pursuer
evaluation, and the sensing and several-evader tables (docs/sensing.md, docs/multi.md).

    encircle sweep strongest --db strongest.sqlite --jobs 2
    python benchmarks/strongest_table.py strongest.sqlite [--reference blockade]
    python benchmarks/strongest_table.py sensing.sqlite     # the recipe paper/sensing
    python benchmarks/strongest_table.py multi.sqlite       # the recipe paper/multi

One table per group of settings that ran the same pursuer series (the look-ahead of the
projected laws differs per dynamics), one row per setting × evader, one column per
series: the reference's capture rate (Wilson 95 %) and mean t_c; every other series' capture rate and its paired ratio
Σ t_c(series) / Σ t_c(reference) over the seeds both captured, with its bootstrap 95 %
interval (above 1: the reference is faster). The numbers are
:func:`encircle.experiments.report.evader_table`'s, the matrix ``encircle report
--reference`` draws, laid out with the settings down.
"""

from __future__ import annotations

import argparse

from encircle.experiments.report import evader_table, load_rows
from encircle.viz.report_plots import short_numbers as _short


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("db")
    ap.add_argument("--reference", default="blockade")
    args = ap.parse_args()
    table = evader_table(load_rows(args.db), reference=args.reference)
    # one table per group of settings that ran the same series (e.g. per dynamics)
    groups: dict[tuple, list] = {}
    for setting in dict.fromkeys(r["setting"] for r in table):
        rows = [r for r in table if r["setting"] == setting]
        ref = rows[0]["reference"]
        series = [ref] + [s for s in dict.fromkeys(r["pursuers"] for r in rows) if s != ref]
        groups.setdefault(tuple(series), []).extend(rows)
    for series, rows in groups.items():
        cells = {(r["setting"], r["evader"], r["pursuers"]): r for r in rows}
        print("| setting, evader | " + " | ".join(_short(s) for s in series) + " |")
        print("|---" * (len(series) + 1) + "|")
        for setting, evader in dict.fromkeys((r["setting"], r["evader"]) for r in rows):
            texts = [_cell(cells.get((setting, evader, s)), s == series[0]) for s in series]
            print(f"| {setting}, {evader} | " + " | ".join(texts) + " |")
        print()


def _cell(r, reference: bool) -> str:
    if r is None:
        return "—"
    if reference:
        tc = "—" if r["tc_mean"] is None else f"{r['tc_mean']:.2f} s"
        return f"{r['capture_rate']:.0%} [{r['ci_lo']:.0%}–{r['ci_hi']:.0%}], {tc}"
    if r["tc_ratio"] is None:
        return f"{r['capture_rate']:.0%}"
    return f"{r['capture_rate']:.0%}; {r['tc_ratio']:.2f} [{r['ratio_lo']:.2f}–{r['ratio_hi']:.2f}]"


if __name__ == "__main__":
    main()
