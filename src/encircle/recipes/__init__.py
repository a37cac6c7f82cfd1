"""The files encircle ships with the package, each known by a name (``encircle recipes``).

============  ==========================  =============================================
kind          files                       names
============  ==========================  =============================================
experiment    ``paper/*.yaml``,           ``paper/fig5``, ``paper/fig6``, ``strongest``,
              ``*.yaml`` with             ``quick`` … (``encircle sweep NAME --db F``)
              ``scenarios:``
scenario      ``scenarios/*.yaml``        ``scenarios/arena`` (docs/ros.md's lab),
                                          ``scenarios/my-forest`` … (``encircle run NAME``)
model         ``models/*.zip`` and the    ``models/evader-open``: the PPO evader of
              ``.json`` metadata beside   docs/rl.md (``--param path=models/evader-open``)
launch file   ``ros/*.launch.py``         ``ros/encircle.launch`` (``ros2 launch``)
============  ==========================  =============================================

A name is the file's path below this package without its extension; the path with the
extension names it too (``paper/fig5.yaml``). Every reader of such a file — a scenario
(:func:`encircle.load_scenario`, so ``run``, ``compare``, ``ros``), an experiment
(``sweep``), a policy's model — asks :func:`resolve`: a file that exists at the given
path wins, else the shipped recipe of that name, else one line naming the path and the
nearest recipe names. ``encircle recipes copy NAME DIR`` writes a recipe out to edit.
"""

from __future__ import annotations

import ast
import functools
import json
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError, suggest

__all__ = ["KINDS", "RECIPES_DIR", "Recipe", "find_recipe", "near_recipes", "recipes", "resolve"]

#: Where the recipes are: this package's directory, installed or in a checkout.
RECIPES_DIR = Path(__file__).resolve().parent

#: The kinds of recipe, as ``encircle recipes`` names them.
KINDS = ("experiment", "scenario", "model", "launch file")

#: The suffixes that carry a recipe; the model's metadata travels with its ``.zip``.
_SUFFIXES = {".yaml": "yaml", ".zip": "model", ".py": "launch file"}


@dataclass(frozen=True)
class Recipe:
    """One shipped file: its ``name`` (``paper/fig5``), ``kind`` (one of :data:`KINDS`),
    ``path`` and a one-line ``description``."""

    name: str
    kind: str
    path: Path
    description: str

    @property
    def files(self) -> tuple[Path, ...]:
        """Every file the recipe is: the model's ``.zip`` with its ``.json`` metadata, else its one file."""
        if self.kind == "model":
            return (self.path, self.path.with_suffix(".json"))
        return (self.path,)


def _first_line(text: str) -> str:
    return " ".join(text.strip().split("\n\n")[0].split())


def _describe(path: Path) -> tuple[str, str]:
    """``(kind, description)`` of the shipped file ``path``, read without importing or
    unpickling anything."""
    if path.suffix == ".zip":
        meta = json.loads(path.with_suffix(".json").read_text(encoding="utf-8"))
        trained = meta.get("training", {})
        steps = trained.get("timesteps")
        return "model", (
            f"{meta['algorithm']} evader policy trained on {meta['scenario']!r}"
            + (f" for {steps:,} env-steps" if isinstance(steps, int) else "")
            + " (evader: policy, params: {path: ...}; docs/rl.md)"
        )
    if path.suffix == ".py":
        doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
        return "launch file", _first_line(doc)
    from ..reading import read_text
    from ..strict_yaml import load_yaml

    data = load_yaml(read_text(path, what="recipe", max_bytes=4 * 2**20))  # the package's own YAML
    # Every experiment has seeds (at the top or in its groups); a scenario has none.
    kind = "experiment" if isinstance(data, dict) and ("seeds" in data or "groups" in data) else "scenario"
    return kind, _first_line(str(data.get("description", ""))) if isinstance(data, dict) else ""


@functools.cache
def recipes() -> dict[str, Recipe]:
    """Every shipped recipe by name, sorted by name."""
    out = {}
    for path in sorted(RECIPES_DIR.rglob("*")):
        if path.suffix not in _SUFFIXES or path.name == "__init__.py" or "__pycache__" in path.parts:
            continue
        name = path.relative_to(RECIPES_DIR).with_suffix("").as_posix()
        kind, description = _describe(path)
        out[name] = Recipe(name, kind, path, description)
    return out


def find_recipe(spec: str | Path, kind: str | None = None) -> Recipe | None:
    """The recipe ``spec`` names (``paper/fig5`` or ``paper/fig5.yaml``), of ``kind`` if
    given; None when there is none."""
    text = Path(spec).as_posix()
    found = recipes().get(text)
    if found is None and Path(text).suffix in _SUFFIXES:
        found = recipes().get(Path(text).with_suffix("").as_posix())
        if found is not None and found.path.suffix != Path(text).suffix:
            found = None
    return found if found is not None and kind in (None, found.kind) else None


def resolve(spec: str | Path, kind: str) -> Path:
    """The file ``spec`` names: the path itself if something exists there, else the
    shipped recipe of that name and ``kind``.

    Raises InputError ``SPEC: no such file`` (with the nearest recipe names of ``kind``,
    or the kind the recipe of that name has) when it is neither.
    """
    path = Path(spec)
    if path.exists():
        return path
    found = find_recipe(spec, kind)
    if found is not None:
        return found.path
    raise InputError(f"{spec}: no such file{near_recipes(spec, kind)}")


def near_recipes(spec: str | Path, kind: str) -> str:
    """``"; did you mean 'paper/fig5'?"`` for the shipped recipes of ``kind`` whose names
    are near ``spec``, ``"; 'NAME' is a shipped KIND, not a KIND"`` for a recipe of
    another kind, else nothing."""
    other = find_recipe(spec)
    if other is not None:
        return f"; {other.name!r} is a shipped {other.kind}, not a {kind}"
    stem = Path(spec).with_suffix("").as_posix() if Path(spec).suffix in _SUFFIXES else Path(spec).as_posix()
    names = [r.name for r in recipes().values() if r.kind == kind]
    return suggest(stem, names, list_all=False)
