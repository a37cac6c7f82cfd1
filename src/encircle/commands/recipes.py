"""``encircle recipes``: the experiments, scenarios, model and launch file the package
ships; ``recipes copy NAME DIR`` writes one out to edit, ``recipes path NAME`` prints
where it is installed."""

from __future__ import annotations

import json
from pathlib import Path

import click

from .shell import examples

__all__ = ["command"]


def _recipe(name: str):
    from ..errors import InputError, suggest
    from ..recipes import find_recipe, recipes

    found = find_recipe(name)
    if found is None:
        raise InputError(f"unknown recipe {name!r}{suggest(name, recipes())} (see encircle recipes)")
    return found


@click.group(
    "recipes",
    invoke_without_command=True,
    epilog=examples("encircle recipes", "encircle recipes copy scenarios/arena ."),
)
@click.option("--json", "as_json", is_flag=True, help="print a JSON list: name, kind, description, files")
@click.pass_context
def command(ctx, as_json):
    """List the recipes the package ships: name, kind, what it is.

    Every command that reads a scenario, experiment or model file also takes a recipe's
    name (a file at that path wins): `encircle sweep paper/fig5 --db fig5.sqlite`,
    `encircle run scenarios/arena`, `--param path=models/evader-open`; and
    `ros2 launch $(encircle recipes path ros/encircle.launch) scenario:=arena.yaml`.
    """
    if ctx.invoked_subcommand is not None:
        return
    from ..recipes import recipes

    listed = list(recipes().values())
    if as_json:
        out = [
            {"name": r.name, "kind": r.kind, "description": r.description, "files": [f.name for f in r.files]}
            for r in listed
        ]
        click.echo(json.dumps(out))
        return
    name_width = max(len(r.name) for r in listed)
    kind_width = max(len(r.kind) for r in listed)
    for r in listed:
        click.echo(f"{r.name:{name_width}s}  {r.kind:{kind_width}s}  {r.description}")


@command.command(
    "copy", epilog=examples("encircle recipes copy paper/fig5 .", "encircle recipes copy models/evader-open models")
)
@click.argument("name")
@click.argument("directory", type=click.Path(file_okay=False))
def copy(name, directory):
    """Write recipe NAME into DIRECTORY (created if new) to edit; never overwrites a file.

    A model is written with its .json metadata beside it.
    """
    from ..errors import InputError
    from ..outputs import atomic_write, check_output_dir, output_dir
    from ..text import printable

    recipe = _recipe(name)
    check_output_dir(directory, "recipe")
    targets = [(source, Path(directory) / source.name) for source in recipe.files]
    for _, target in targets:
        if target.exists():
            raise InputError(f"{target}: already exists; not overwritten (remove it or copy to another directory)")
    with output_dir(directory):
        for source, target in targets:
            with atomic_write(target) as tmp:
                tmp.write_bytes(source.read_bytes())
    for _, target in targets:
        click.echo(f"wrote {printable(str(target))}")


@command.command("path", epilog=examples("encircle recipes path paper/fig5"))
@click.argument("name")
def path(name):
    """Print where recipe NAME is installed (to read it, or hand it to a program that needs a path)."""
    click.echo(str(_recipe(name).path))
