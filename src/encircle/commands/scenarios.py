"""``encircle scenarios``: the built-in scenarios, one line each (or one JSON list)."""

from __future__ import annotations

import json

import click

from .shell import examples

__all__ = ["command"]


@click.command("scenarios", epilog=examples("encircle scenarios", "encircle scenarios --json"))
@click.option(
    "--json", "as_json", is_flag=True, help="print a JSON list: name, summary, seeded, params {name: {default, help}}"
)
def command(as_json):
    """List the built-in scenarios, one line each."""
    from ..world.catalogue import BUILTIN_SCENARIOS

    specs = sorted(BUILTIN_SCENARIOS.items())
    if as_json:
        out = [
            {
                "name": name,
                "summary": spec.summary,
                "seeded": spec.seeded,
                "params": {k: {"default": v[0], "help": v[1]} for k, v in spec.params.items()},
            }
            for name, spec in specs
        ]
        click.echo(json.dumps(out))
        return
    # Parameters every built-in takes with the same default are listed once, at the end.
    shared = {k: v for k, v in specs[0][1].params.items() if all(s.params.get(k) == v for _, s in specs)}
    width = max(len(name) for name, _ in specs)  # the summaries in one column
    for name, spec in specs:
        params = ", ".join(f"{k}={v[0]}" for k, v in spec.params.items() if k not in shared)
        click.echo(f"{name:{width}s} {spec.summary}" + (f"  [params: {params}]" if params else ""))
    if shared:
        click.echo("every scenario also takes: " + "; ".join(f"{k} ({v[1]})" for k, v in shared.items()))
