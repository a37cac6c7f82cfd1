"""The paper's figures and the tables behind them, from a results database.

=====================  ==================================================================
:func:`fig4b_table`    mean (and std, min) d_mo and d_mp per obstacle count and series
:func:`fig5_table`     capture rate per obstacle count and series, Wilson 95 % interval
:func:`fig6_table`     paired capture times: each strategy against the reference
                       (``oa-ecbvc``) on the seeds both captured, Σ t_c ratio with a
                       bootstrap 95 % interval
:func:`evader_table`   the pursuer × evader matrix: capture rate (Wilson 95 %) and mean
                       t_c per pursuer strategy and evader strategy, in each setting
                       with at least two evaders
:func:`write_report`   fig4b.png, fig5.png, fig6.png, evaders.png, report.md and report.json
=====================  ==================================================================

Only trials stored as ``ok`` count. A *series* is one pursuer strategy (with its
parameters) in one *setting*: scenario, scenario parameters other than ``obstacles``,
evader, dynamics and max_time. Fig. 4b and Fig. 5 use the trials whose scenario has an
``obstacles`` parameter; Fig. 6 compares strategies within each full setting (all
scenario parameters), paired by seed.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from ..core import DEFAULT_EVADER, DEFAULT_PURSUERS
from ..errors import InputError
from ..outputs import check_output_dir, staged_output_dir, write_text
from ..text import markdown_cell, output_json
from .stats import paired_ratio, wilson_interval
from .store import ResultStore, reading

__all__ = [
    "REFERENCE",
    "check_reference",
    "evader_table",
    "fig4b_table",
    "fig5_table",
    "fig6_table",
    "load_rows",
    "write_report",
]

#: The strategy every other is compared with in Fig. 6.
REFERENCE = DEFAULT_PURSUERS


def load_rows(db: str | Path) -> list[dict[str, Any]]:
    """The ``ok`` trials of a results database, as dicts (see :class:`ResultStore.rows`)."""
    with reading(db) as store:
        return store.rows("ok")


def _params_text(params: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in sorted(params.items()))


def strategy_label(row: dict[str, Any]) -> str:
    p = _params_text(row["pursuer_params"])
    return row["pursuers"] + (f" ({p})" if p else "")


def evader_label(row: dict[str, Any]) -> str:
    e = _params_text(row["evader_params"])
    return row["evader"] + (f" ({e})" if e else "")


def setting_label(row: dict[str, Any], drop: tuple[str, ...] = (), evader: bool = True) -> str:
    params = {k: v for k, v in row["scenario_params"].items() if k not in drop}
    parts = [row["scenario"] + (f" {_params_text(params)}" if params else "")]
    if evader and (row["evader"] != DEFAULT_EVADER or row["evader_params"]):
        parts.append(f"evader {evader_label(row)}")
    if row["dynamics"]:
        parts.append(f"dynamics {row['dynamics']}")
    if row["max_time"] is not None:
        parts.append(f"max_time {row['max_time']:g} s")
    return ", ".join(parts)


def _sortable(v: Any) -> tuple:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return (0, float(v), "")
    return (1, 0.0, str(v))


def _setting_order(row: dict[str, Any]) -> tuple:
    params = tuple((k, _sortable(v)) for k, v in sorted(row["scenario_params"].items()))
    return (row["scenario"], params, row["evader"], str(row["evader_params"]), str(row["dynamics"]),
            _sortable(row["max_time"]))


def _series(rows: list[dict[str, Any]]) -> dict[str, dict[int, list[dict[str, Any]]]]:
    """{series label: {obstacle count: rows}} over the rows with an ``obstacles`` parameter."""
    rows = [r for r in rows if "obstacles" in r["scenario_params"]]
    for r in rows:
        count = r["scenario_params"]["obstacles"]
        if not isinstance(count, int) or isinstance(count, bool):
            raise InputError(f"trial {r['key'][:40]!r}: scenario parameter obstacles={str(count)[:40]!r} "
                             "is not an integer")
    settings = {setting_label(r, ("obstacles",)) for r in rows}
    out: dict[str, dict[int, list]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        label = strategy_label(r)
        if len(settings) > 1:
            label += f" — {setting_label(r, ('obstacles',))}"
        out[label][int(r["scenario_params"]["obstacles"])].append(r)
    return {k: dict(sorted(v.items())) for k, v in sorted(out.items())}


def _stats(values: list[float | None]) -> tuple[float | None, float | None, float | None]:
    x = np.array([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return None, None, None
    return float(x.mean()), float(x.std(ddof=1)) if x.size > 1 else 0.0, float(x.min())


def fig4b_table(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One dict per (series, obstacles): ``n``, ``d_mo_mean``, ``d_mo_std``, ``d_mo_min``,
    ``d_mp_mean``, ``d_mp_std``, ``d_mp_min`` [m], ``collisions`` (summed)."""
    out = []
    for label, by_count in _series(rows).items():
        for count, group in by_count.items():
            mo = _stats([r["min_obstacle_distance"] for r in group])
            mp = _stats([r["min_pursuer_distance"] for r in group])
            out.append(
                {
                    "series": label,
                    "obstacles": count,
                    "n": len(group),
                    "d_mo_mean": mo[0],
                    "d_mo_std": mo[1],
                    "d_mo_min": mo[2],
                    "d_mp_mean": mp[0],
                    "d_mp_std": mp[1],
                    "d_mp_min": mp[2],
                    "collisions": int(sum(r["collisions"] for r in group)),
                }
            )
    return out


def _outcome_counts(group: list[dict[str, Any]]) -> dict[str, Any]:
    """n, captured, capture_rate with its Wilson 95 % interval (ci_lo, ci_hi), escaped and
    timed_out of one group of trials."""
    k = sum(bool(r["captured"]) for r in group)
    lo, hi = wilson_interval(k, len(group))
    return {
        "n": len(group),
        "captured": k,
        "capture_rate": k / len(group),
        "ci_lo": lo,
        "ci_hi": hi,
        "escaped": sum(bool(r["escaped"]) for r in group),
        "timed_out": sum(bool(r["timed_out"]) for r in group),
    }


def fig5_table(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One dict per (series, obstacles): ``n``, ``captured``, ``capture_rate`` and its
    Wilson 95 % interval ``ci_lo``, ``ci_hi``; ``escaped``, ``timed_out``."""
    out = []
    for label, by_count in _series(rows).items():
        for count, group in by_count.items():
            out.append({"series": label, "obstacles": count} | _outcome_counts(group))
    return out


def _reference_label(names: list[str], strategy_name: dict[str, str], reference: str) -> str:
    """The label of ``reference`` among a setting's strategy labels (sorted): the
    strategy as it ran (its first variant by label when it ran with parameters), else
    the first label."""
    candidates = [n for n in names if strategy_name[n] == reference]
    return candidates[0] if candidates else names[0]


def _paired(ref: dict[int, dict], other: dict[int, dict]) -> dict[str, Any]:
    """Two series' trials by seed, paired: ``seeds`` both ran, ``pairs`` (seeds both
    captured), ``reference_captured`` and ``other_captured`` on the common seeds, the mean
    t_c of each over the pairs, and ``tc_ratio`` = Σ t_c(other) / Σ t_c(reference) with
    its bootstrap 95 % interval ``ci_lo``, ``ci_hi``."""
    seeds = sorted(set(ref) & set(other))
    a = [ref[s] for s in seeds]
    b = [other[s] for s in seeds]
    pairs = [(x["capture_time"], y["capture_time"]) for x, y in zip(a, b) if x["captured"] and y["captured"]]
    ta = np.array([p[0] for p in pairs], dtype=float)
    tb = np.array([p[1] for p in pairs], dtype=float)
    ratio = paired_ratio(ta, tb)
    return {
        "seeds": len(seeds),
        "pairs": len(pairs),
        "reference_captured": sum(bool(x["captured"]) for x in a),
        "other_captured": sum(bool(y["captured"]) for y in b),
        "reference_tc_mean": float(ta.mean()) if pairs else None,
        "other_tc_mean": float(tb.mean()) if pairs else None,
        "tc_ratio": _finite(ratio.ratio),
        "ci_lo": _finite(ratio.lo),
        "ci_hi": _finite(ratio.hi),
    }


def check_reference(rows: list[dict[str, Any]], reference: str) -> None:
    """Refuse a reference strategy that ran in none of ``rows``, naming the ones that did."""
    ran = sorted({r["pursuers"] for r in rows})
    if rows and reference not in ran:
        raise InputError(f"reference {reference!r}: no trial of it in the database (pursuers: {', '.join(ran)})")


def fig6_table(rows: list[dict[str, Any]], reference: str = REFERENCE) -> list[dict[str, Any]]:
    """One dict per (setting, strategy ≠ reference) where the setting has the reference
    and another strategy: ``setting``, ``reference``, ``other`` and the fields of
    :func:`_paired` (``tc_ratio`` > 1: the other is slower).

    The reference is ``reference`` as it ran (its first variant by label when it ran
    with parameters); without it in a setting, the setting's first strategy by label.
    """
    settings: dict[str, dict[str, dict[int, dict]]] = defaultdict(lambda: defaultdict(dict))
    order: dict[str, tuple] = {}
    strategy_name: dict[str, str] = {}
    for r in rows:
        label = setting_label(r)
        settings[label][strategy_label(r)][int(r["seed"])] = r
        order.setdefault(label, _setting_order(r))
        strategy_name[strategy_label(r)] = r["pursuers"]
    out = []
    for setting, by_strategy in sorted(settings.items(), key=lambda kv: order[kv[0]]):
        if len(by_strategy) < 2:
            continue
        names = sorted(by_strategy)
        ref = _reference_label(names, strategy_name, reference)
        for other in names:
            if other != ref:
                paired = _paired(by_strategy[ref], by_strategy[other])
                out.append({"setting": setting, "reference": ref, "other": other} | paired)
    return out


def evader_table(rows: list[dict[str, Any]], reference: str = REFERENCE) -> list[dict[str, Any]]:
    """The pursuer × evader matrix: one dict per (setting, pursuer strategy, evader) in
    each setting (scenario with its parameters, dynamics, max_time) where at least two
    evaders ran: ``setting``, ``pursuers``, ``evader`` (labels with their parameters),
    ``n``, ``captured``, ``capture_rate`` with its Wilson 95 % interval ``ci_lo``,
    ``ci_hi``, ``escaped``, ``timed_out``, ``tc_mean`` [s], the mean capture time over
    the captured trials (None without one), and, paired by seed with ``reference`` (as
    in :func:`fig6_table`) against the same evader, ``reference``, ``pairs``,
    ``tc_ratio`` = Σ t_c(this) / Σ t_c(reference) and its bootstrap 95 % interval
    ``ratio_lo``, ``ratio_hi`` (None for the reference itself). Sorted by setting,
    pursuers, evader."""
    cells: dict[str, dict[tuple[str, str], list[dict]]] = defaultdict(lambda: defaultdict(list))
    order: dict[str, tuple] = {}
    strategy_name: dict[str, str] = {}
    for r in rows:
        label = setting_label(r, evader=False)
        cells[label][(strategy_label(r), evader_label(r))].append(r)
        order.setdefault(label, _setting_order(r)[:2] + _setting_order(r)[4:])
        strategy_name[strategy_label(r)] = r["pursuers"]
    out = []
    for setting, by_cell in sorted(cells.items(), key=lambda kv: order[kv[0]]):
        if len({e for _, e in by_cell}) < 2:
            continue
        ref = _reference_label(sorted({p for p, _ in by_cell}), strategy_name, reference)
        for (pursuers, evader), group in sorted(by_cell.items()):
            times = [float(r["capture_time"]) for r in group if r["captured"] and r["capture_time"] is not None]
            cell = {"setting": setting, "pursuers": pursuers, "evader": evader} | _outcome_counts(group)
            cell |= {"tc_mean": float(np.mean(times)) if times else None, "reference": ref}
            versus = by_cell.get((ref, evader))
            if pursuers == ref or versus is None:
                cell |= {"pairs": None, "tc_ratio": None, "ratio_lo": None, "ratio_hi": None}
            else:
                paired = _paired({int(r["seed"]): r for r in versus}, {int(r["seed"]): r for r in group})
                cell |= {"pairs": paired["pairs"], "tc_ratio": paired["tc_ratio"], "ratio_lo": paired["ci_lo"],
                         "ratio_hi": paired["ci_hi"]}  # fmt: skip
            out.append(cell)
    return out


def _matrix_markdown(table: list[dict[str, Any]]) -> str:
    """Per setting, pursuers down and evaders across: "rate % [lo–hi], t_c s" per cell,
    and "×ratio [lo–hi]" against the reference where it ran against the same evader."""
    if not table:
        return "_no setting with two or more evaders in the database_\n"
    parts = []
    settings = list(dict.fromkeys(r["setting"] for r in table))
    for setting in settings:
        rows = [r for r in table if r["setting"] == setting]
        pursuers = list(dict.fromkeys(r["pursuers"] for r in rows))
        evaders = list(dict.fromkeys(r["evader"] for r in rows))
        cell = {(r["pursuers"], r["evader"]): r for r in rows}
        n = sorted({r["n"] for r in rows})
        ref = rows[0]["reference"]
        parts.append(
            f"**{markdown_cell(setting)}** ({'/'.join(map(str, n))} trials a cell; ×: Σ t_c / Σ t_c of "
            f"{markdown_cell(ref)} on the seeds both captured)\n"
        )
        parts.append("| pursuers \\ evader | " + " | ".join(markdown_cell(e) for e in evaders) + " |")
        parts.append("|" + "---|" * (len(evaders) + 1))
        for p in pursuers:
            texts = []
            for e in evaders:
                r = cell.get((p, e))
                if r is None:
                    texts.append("—")
                    continue
                tc = "—" if r["tc_mean"] is None else f"{r['tc_mean']:.1f} s"
                text = f"{r['capture_rate']:.0%} [{r['ci_lo']:.0%}–{r['ci_hi']:.0%}], {tc}"
                if r["tc_ratio"] is not None:
                    text += f"; ×{r['tc_ratio']:.2f} [{r['ratio_lo']:.2f}–{r['ratio_hi']:.2f}]"
                texts.append(text)
            parts.append(f"| {markdown_cell(p)} | " + " | ".join(texts) + " |")
        parts.append("")
    return "\n".join(parts)


def _finite(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


# --- the markdown report -------------------------------------------------------------------


def _fmt(v: Any) -> str:
    """One Markdown table cell: numbers to 3 decimals, text escaped (:func:`markdown_cell`)."""
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.3f}"
    return markdown_cell(v)


def _markdown_table(table: list[dict[str, Any]], columns: list[tuple[str, str]]) -> str:
    if not table:
        return "_no trials for this figure in the database_\n"
    lines = ["| " + " | ".join(h for _, h in columns) + " |", "|" + "---|" * len(columns)]
    for r in table:
        lines.append("| " + " | ".join(_fmt(r[k]) for k, _ in columns) + " |")
    return "\n".join(lines) + "\n"


def _overview(store: ResultStore) -> str:
    counts = store.counts()
    lines = [
        (
            f"Trials: {counts.get('ok', 0)} ok, {counts.get('failed', 0)} failed "
            "(only ok trials enter the figures)."
        ),
        "",
    ]
    exps = store.experiments()
    if exps:
        lines += ["| experiment | hash | trials | package | git commit | first run (UTC) |", "|" + "---|" * 6]
        for e in exps:
            cells = [e["name"], f"`{e['hash']}`", e["trials"], e["package_version"], e["git_commit"] or "—",
                     e["first_run_at"]]
            lines.append("| " + " | ".join(markdown_cell(c) for c in cells) + " |")
        lines.append("")
    failed = store.conn.execute(
        "SELECT scenario, pursuers, seed, error FROM trials WHERE status = 'failed' ORDER BY key LIMIT 20"
    ).fetchall()
    if failed:
        lines += ["Failed trials (first 20):", ""]
        lines += [f"- {markdown_cell(f'{sc} / {p} / seed {s}: {err}')}" for sc, p, s, err in failed]
        lines.append("")
    return "\n".join(lines)


#: The figure formats :func:`write_report` writes (matplotlib's savefig by extension).
FIGURE_FORMATS = ("png", "pdf", "svg")


def write_report(db: str | Path, out_dir: str | Path, fmt: str = "png", reference: str = REFERENCE) -> list[Path]:
    """Write fig4b, fig5, fig6 and the evader matrix (evaders) as ``fmt`` files (png,
    pdf or svg; each only when the database has trials for it), report.md and report.json (the tables) into
    ``out_dir``; returns the paths. Fig. 6 and the matrix's ratios compare every strategy
    with ``reference`` (a pursuer strategy that ran in the database)."""
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"unknown figure format {fmt!r} (one of {', '.join(FIGURE_FORMATS)})")
    from ..viz.report_plots import plot_evader_matrix, plot_fig4b, plot_fig5, plot_fig6, save

    out = check_output_dir(out_dir, "report's files")
    with reading(db) as store:  # the database is read and checked before anything is written
        rows = store.rows("ok")
        overview = _overview(store)
    try:
        check_reference(rows, reference)
        tables = {
            "fig4b": fig4b_table(rows),
            "fig5": fig5_table(rows),
            "fig6": fig6_table(rows, reference),
            "evaders": evader_table(rows, reference),
        }
    except InputError as e:
        raise InputError(f"{db}: {e}") from None
    plots = {"fig4b": plot_fig4b, "fig5": plot_fig5, "fig6": plot_fig6, "evaders": plot_evader_matrix}
    written = []
    with staged_output_dir(out) as stage:  # a full disk leaves no part of the report
        for name, table in tables.items():
            if table:
                written.append(save(plots[name](table), stage / f"{name}.{fmt}"))
        written += _write_markdown(db, stage, fmt, tables, overview)
    return [out / p.name for p in written]


def _write_markdown(db, out: Path, fmt: str, tables: dict[str, list], overview: str) -> list[Path]:
    """report.md and report.json of :func:`write_report`, each written atomically."""

    def image(name: str) -> str:
        return f"![{name}]({name}.{fmt})\n\n" if tables[name] else ""

    md = [
        f"# Results of {markdown_cell(Path(db).name)}\n",
        overview,
        "## Fig. 4b: minimum distances vs obstacle count\n",
        (
            "d_mo: centre-to-obstacle (Eq. 3), d_mp: centre-to-centre between pursuers (Eq. 4); "
            "per trial the minimum over time, then mean, std and min over the trials.\n"
        ),
        image("fig4b"),
        _markdown_table(
            tables["fig4b"],
            [("series", "series"), ("obstacles", "obstacles"), ("n", "n"), ("d_mo_mean", "d_mo mean [m]"),
             ("d_mo_std", "d_mo std"), ("d_mo_min", "d_mo min"), ("d_mp_mean", "d_mp mean [m]"),
             ("d_mp_std", "d_mp std"), ("d_mp_min", "d_mp min"), ("collisions", "collisions")],
        ),
        "\n## Fig. 5: capture rate vs obstacle count\n",
        "Capture rate with its Wilson 95 % interval.\n",
        image("fig5"),
        _markdown_table(
            tables["fig5"],
            [("series", "series"), ("obstacles", "obstacles"), ("n", "n"), ("captured", "captured"),
             ("capture_rate", "rate"), ("ci_lo", "95 % lo"), ("ci_hi", "95 % hi"), ("escaped", "escaped"),
             ("timed_out", "timed out")],
        ),
        "\n## Fig. 6: paired capture times\n",
        (
            "On the seeds both strategies captured: mean t_c of each, and Σ t_c(other) / Σ t_c(reference) "
            "with a paired bootstrap 95 % interval (> 1: the other strategy is slower).\n"
        ),
        image("fig6"),
        _markdown_table(
            tables["fig6"],
            [("setting", "setting"), ("reference", "reference"), ("other", "other"), ("seeds", "seeds"),
             ("reference_captured", "ref captured"), ("other_captured", "other captured"), ("pairs", "pairs"),
             ("reference_tc_mean", "ref t_c [s]"), ("other_tc_mean", "other t_c [s]"), ("tc_ratio", "t_c ratio"),
             ("ci_lo", "95 % lo"), ("ci_hi", "95 % hi")],
        ),
        "\n## Pursuers × evaders\n",
        (
            "In each setting with two or more evaders: the capture rate of every pursuer strategy against every "
            "evader strategy on the same seeds, its Wilson 95 % interval, and the mean t_c over the captured "
            "trials (report.json has the escapes and timeouts too); ×: the paired ratio Σ t_c(this) / "
            "Σ t_c(reference) against the same evader on the seeds both captured, with its bootstrap 95 % "
            "interval (> 1: this strategy is slower).\n"
        ),
        image("evaders"),
        _matrix_markdown(tables["evaders"]),
    ]
    return [
        write_text(out / "report.md", "\n".join(md)),
        write_text(out / "report.json", output_json(tables, indent=1)),  # strict JSON: non-finite as null
    ]
