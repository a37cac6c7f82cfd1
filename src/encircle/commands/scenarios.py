"""``encircle scenarios``: the built-in scenarios, one line each."""

from __future__ import annotations

import click

__all__ = ["command"]


@click.command("scenarios")
def command():
    """List the built-in scenarios, one line each."""
    from ..world import BUILTIN_SCENARIOS

    for name, spec in sorted(BUILTIN_SCENARIOS.items()):
        params = ", ".join(f"{k}={v[0]}" for k, v in spec.params.items())
        click.echo(f"{name:10s} {spec.summary}" + (f"  [params: {params}]" if params else ""))
