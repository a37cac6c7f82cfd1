"""``encircle scenarios``: the built-in scenarios, one line each (or one JSON list)."""

from __future__ import annotations

import json

import click

from .shell import complete_scenario, examples

__all__ = ["command"]


@click.command(
    "scenarios",
    epilog=examples("encircle scenarios", "encircle scenarios --yaml fig5 --seed 3 --out my-fig5.yaml"),
)
@click.option(
    "--json", "as_json", is_flag=True, help="print a JSON list: name, summary, seeded, params {name: {default, help}}"
)
@click.option(
    "--yaml",
    "yaml_name",
    default=None,
    metavar="NAME",
    shell_complete=complete_scenario,
    help="write built-in NAME out as a scenario file to edit (YAML; `encircle run FILE` runs the same trial)",
)
@click.option("--seed", default=0, show_default=True, type=int, help="with --yaml: the seed of a random layout")
@click.option(
    "--param", "params", multiple=True, metavar="KEY=VALUE", help="with --yaml: a scenario parameter, e.g. obstacles=8"
)
@click.option(
    "--out", "-o", type=click.Path(dir_okay=False), default=None, help="with --yaml: write FILE.yaml instead of stdout"
)
def command(as_json, yaml_name, seed, params, out):
    """List the built-in scenarios, one line each; or write one out as a file (--yaml)."""
    if yaml_name is not None:
        _write_yaml(yaml_name, seed, params, out)
        return
    if seed or params or out:
        from ..errors import InputError

        raise InputError("--seed, --param and --out go with --yaml NAME")
    from ..world import BUILTIN_SCENARIOS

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


def _write_yaml(name: str, seed: int, params, out: str | None) -> None:
    """Built-in ``name`` (with ``--seed``, ``--param``) as the YAML of :meth:`Scenario.to_dict`,
    opened by a comment saying where it came from; to ``out`` or stdout."""
    import yaml

    from ..errors import InputError
    from ..outputs import check_output, write_text
    from ..settings import parse_items
    from ..world import BUILTIN_SCENARIOS, builtin_scenario

    if out is not None:
        check_output(out, (".yaml", ".yml"), "scenario file")
    if seed < 0:
        raise InputError(f"--seed: must be non-negative, got {seed}")
    given = parse_items(params, "--param")
    sc = builtin_scenario(name, seed, **given)
    made = " ".join(
        ([f"--seed {seed}"] if BUILTIN_SCENARIOS[name].seeded else []) + [f"--param {k}={v}" for k, v in given.items()]
    )
    header = (
        f"# The built-in scenario {name}{f' ({made})' if made else ''}, written by `encircle scenarios --yaml`.\n"
        "# `encircle run FILE --seed N` runs the same trial as the built-in with that seed\n"
        "# (the seed then seeds the strategies only). Keys: see the README's 'Scenario files'.\n"
    )
    data = sc.to_dict()
    data["obstacles"] = [_Flow(o) for o in data["obstacles"]]  # one obstacle a line

    class Dumper(yaml.SafeDumper):
        pass

    Dumper.add_representer(_Flow, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True))
    text = header + yaml.dump(data, Dumper=Dumper, sort_keys=False, default_flow_style=None, width=120)
    if out is None:
        click.echo(text, nl=False)
    else:
        write_text(out, text)
        click.echo(f"scenario file written to {out}", err=True)


class _Flow(list):
    """A list written on one line (``[x, y]`` pairs, ``[[x, y], ...]`` polygons)."""
