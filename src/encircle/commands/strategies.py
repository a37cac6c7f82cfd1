"""``encircle strategies``: the registered strategies with their parameters, one line each."""

from __future__ import annotations

import click

__all__ = ["command"]


@click.command("strategies")
def command():
    """List the registered pursuer and evader strategies, one line each."""
    import dataclasses

    from ..core import SIDES
    from ..strategies.base import STRATEGIES, strategy_names

    for side in SIDES:
        for name in strategy_names(side):
            info = STRATEGIES[name]
            params = ", ".join(f"{f.name}={f.default}" for f in dataclasses.fields(info.params_type))
            click.echo(f"{side:8s} {name:17s} {info.summary}" + (f"  [params: {params}]" if params else ""))
