"""``encircle strategies``: the registered strategies with their parameters, one line each
(or one JSON list)."""

from __future__ import annotations

import json

import click

from .shell import examples

__all__ = ["command"]


@click.command("strategies", epilog=examples("encircle strategies", "encircle strategies --json"))
@click.option("--json", "as_json", is_flag=True, help="print a JSON list: name, side, summary, params {name: default}")
def command(as_json):
    """List the registered pursuer and evader strategies, one line each."""
    import dataclasses

    from ..names import SIDES
    from ..strategies.base import STRATEGIES, strategy_names

    rows = []
    for side in SIDES:
        for name in strategy_names(side):
            info = STRATEGIES[name]
            params = {f.name: f.default for f in dataclasses.fields(info.params_type)}
            rows.append({"name": name, "side": side, "summary": info.summary, "params": params})
    if as_json:
        click.echo(json.dumps(rows, default=str))
        return
    width = max(len(row["name"]) for row in rows) + 1  # the summaries in one column
    for row in rows:
        params = ", ".join(f"{k}={v}" for k, v in row["params"].items())
        click.echo(
            f"{row['side']:8s} {row['name']:{width}s} {row['summary']}" + (f"  [params: {params}]" if params else "")
        )
