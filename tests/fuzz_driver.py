"""Fuzzing the readers behind the command line, many inputs per process.

hypothesis mutates valid files — scenario files (YAML, JSON, TOML), experiment files,
``.npz`` trajectories and SQLite results databases — byte by byte (bit flips,
truncation, insertions, deletions) and by structure (a value replaced by a hostile one:
huge or tiny numbers, NaN, markup, escape codes, HTML, wrong types; a key dropped or
added; an array reshaped or retyped; a table or column dropped, a cell rewritten). Each
mutant goes to the library calls a command makes:

==============  ===================================================================
scenario        ``encircle run FILE``: resolve the trial, simulate a few steps, the
                metrics as strict JSON and as the rich table
experiment      ``encircle sweep FILE``: load it, list its trials, run the first
                (cut to a few steps)
npz             ``encircle replay`` / ``animate``: load, the replay page, one frame
sqlite          ``encircle report`` / ``export``: both, into a fresh directory
metadata        a policy's metadata ``.json`` (``--evader policy``): read and checked
mixed           ``encircle sweep FILE`` of an experiment whose groups mix valid and
                mutated trials: load it, run the first trial of every group (cut)
options         the command line's own numbers and names: ``run`` (``--seed``,
                ``--max-time``, ``--param``, ``--uncertainty``, ``--sensing``,
                ``--evader``) and ``animate`` (``--every``, ``--fps``, ``--dpi``,
                ``--trail``) with hostile values, through the CLI in this process
special         what is no regular file (``/dev/zero``, ``/dev/urandom``, a FIFO, a
                directory, a symlink to a device) given to every reader above
==============  ===================================================================

and the outcome is classified: *clean* (an ``InputError`` of one line, or a valid
result), *traceback* (any other exception), *hung* (longer than ``--timeout`` seconds
for one input), *wrong* (a result that is not valid: non-strict JSON, raw escape codes
in the terminal text, an error message of several lines) or *partial output* (an
output directory holding an incomplete file, a temporary file, or an empty directory
left by a failure). The test suite runs this in a subprocess with a memory limit
(``tests/test_fuzz.py``); run it directly for a bigger campaign and its table:

    python tests/fuzz_driver.py --examples 1000

(``--kinds scenario,npz`` to choose; ``--random`` for new mutants instead of the same
ones every run; ``--save-failures DIR`` keeps failing inputs).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import io
import json
import math
import os
import shutil
import signal
import sqlite3
import sys
import tempfile
import traceback
import zipfile
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

os.environ.setdefault("MPLBACKEND", "Agg")

CLASSES = ("clean", "traceback", "hung", "wrong", "partial output", "late refusal")

#: Values a careless or hostile file may hold where a number or name is expected.
NASTY: list[Any] = [
    0, -1, 1, 2, 40, 200, 10_000, 1_000_000_000, 10**300, -(10**300), 1e308, -1e308, 1e-300, 1e-12, 0.5,
    float("nan"), float("inf"), float("-inf"), True, False, None, "", "x", "results [/] final", "\x1b[31mred\x1b[0m",
    "<!--<script>", "</script><script>alert(1)</script>", "a | b", "${x}", "1e-3", "forest", "open", "fig5",
    [], [[]], [0], [1.0, 2.0], [[0, 0], [1, 0]], {}, {"a": 1}, "é\u202e", "x" * 2000,
    10**400, -(10**400), 2**63, 2**63 - 1, 1e300, [[1e300, 1e300], [-1e300, 1e300], [0, -1e300]],
    "/dev/zero", "/dev/urandom", ".", functools.reduce(lambda inner, _: [inner], range(200), []),
]

# --------------------------------------------------------------------------- the seeds


def _toml(data: dict, table: str = "") -> str:
    """A small TOML writer for the seed files (tables, inline arrays, no None)."""

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(repr(v), repr(v))
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v if x is not None) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{json.dumps(str(k))} = {value(x)}" for k, x in v.items() if x is not None) + "}"
        raise TypeError(type(v))

    lines = [f"[{table}]"] if table else []
    subs = []
    for k, v in data.items():
        if isinstance(v, dict) and v and all(not isinstance(x, dict) for x in v.values()):
            subs.append((k, v))
        elif v is not None:
            lines.append(f"{json.dumps(str(k))} = {value(v)}")
    out = "\n".join(lines) + "\n"
    for k, v in subs:
        out += "\n" + _toml(v, f"{table}.{json.dumps(str(k))}" if table else json.dumps(str(k)))
    return out


def _dump(data: Any, fmt: str) -> bytes:
    if fmt == ".json":
        return json.dumps(data).encode()
    if fmt == ".toml":
        return _toml(data if isinstance(data, dict) else {"value": data}).encode()
    return yaml.safe_dump(data, allow_unicode=True, width=10_000).encode()


def scenario_seeds() -> list[tuple[str, Any]]:
    """(format, data) of valid scenario files: built-ins as files, in every format."""
    from encircle.world import load_scenario

    out = []
    for name in ("open", "forest", "tunnel"):
        d = load_scenario(name).to_dict()
        d["max_time"] = 2.0
        out += [(fmt, d) for fmt in (".yaml", ".json", ".toml")]
    d = load_scenario("open").to_dict() | {"dynamics": "triple", "max_time": 1.0}
    out.append((".yaml", d))
    return out


def experiment_seeds() -> list[tuple[str, Any]]:
    return [
        (".yaml", {"name": "fuzz", "scenarios": {"fig5": {"obstacles": {"from": 0, "to": 2}}},
                   "pursuers": ["oa-ecbvc", "oavc"], "evaders": ["voronoi-centroid"], "seeds": 2, "max_time": 1.0}),
        (".yaml", {"name": "fuzz", "description": "d", "scenarios": "open",
                   "pursuers": {"oa-ecbvc": {"shrink_gain": [1.0, 1.5]}}, "seeds": {"from": 0, "to": 1},
                   "dynamics": ["single"], "max_time": [1.0]}),
    ]


def mixed_seeds() -> list[tuple[str, Any]]:
    """Experiments of two groups: the first stays valid, mutations go to the second."""
    return [
        (".yaml", {"name": "mixed", "max_time": 0.3, "groups": [
            {"scenarios": "open", "seeds": 1},
            {"scenarios": {"fig5": {"obstacles": [0, 1]}}, "pursuers": ["oavc", "oa-ecbvc"], "seeds": [3]},
        ]}),
        (".yaml", {"name": "mixed", "scenarios": "open", "seeds": 1, "max_time": [0.3], "groups": [
            {"pursuers": {"oa-ecbvc": {"shrink_gain": 1.5}}},
            {"evaders": ["flee-nearest"], "dynamics": "unicycle", "seeds": {"from": 0, "to": 1}},
        ]}),
    ]


def metadata_seeds() -> list[tuple[str, Any]]:
    """Valid policy metadata (what ``write_metadata`` writes), with and without normalisation."""
    env = {"normalize": True, "obstacle_slots": 2, "safe_actions": True, "max_time": 30.0}
    norm = {"mean": [0.0] * 6, "var": [1.0] * 6, "epsilon": 1e-8, "clip": 10.0}
    base = {"encircle_policy": 1, "algorithm": "PPO", "scenario": "open", "observation_size": 6, "env": env,
            "observation_normalization": norm, "training": {"timesteps": 1000, "seed": 0}}
    return [(".json", base), (".json", base | {"observation_normalization": None, "algorithm": "torchscript"})]


def npz_seeds(workdir: Path) -> list[Path]:
    from encircle import simulate
    from encircle.world import load_scenario

    out = []
    for name, dynamics in (("open", None), ("forest", "triple"), ("open", "unicycle")):
        sc = load_scenario(name)
        r = simulate(sc, seed=1, max_time=0.6, dynamics=dynamics)
        path = workdir / f"seed-{name}-{dynamics}.npz"
        r.trajectory.save(path)
        out.append(path)
    return out


def sqlite_seeds(workdir: Path) -> list[Path]:
    from encircle.experiments.spec import experiment_from_dict
    from encircle.experiments.sweep import run_sweep

    path = workdir / "seed.sqlite"
    exp = experiment_from_dict(experiment_seeds()[0][1] | {"name": "seed | <b>[/]</b>"}, "fuzz.yaml")
    run_sweep(exp, path)
    conn = sqlite3.connect(path)  # one failed trial too, as a sweep stores it
    conn.execute("UPDATE trials SET status = 'failed', error = 'boom' WHERE rowid = 1")
    conn.commit()
    conn.execute("PRAGMA journal_mode = DELETE")  # one file: the mutations see everything
    conn.close()
    return [path]


# --------------------------------------------------------------------------- mutations


@st.composite
def byte_mutations(draw, data: bytes) -> tuple[bytes, str]:
    """1–3 bit flips, a truncation, an insertion, a deletion or an overwrite."""
    buf = bytearray(data)
    what = []
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["flip", "truncate", "insert", "delete", "overwrite", "zero"]))
        at = draw(st.integers(0, max(len(buf) - 1, 0)))
        if op == "flip" and buf:
            buf[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "truncate":
            del buf[at:]
        elif op == "insert":
            buf[at:at] = draw(st.binary(min_size=1, max_size=64))
        elif op == "delete":
            del buf[at : at + draw(st.integers(1, 4096))]
        elif op == "overwrite":
            chunk = draw(st.binary(min_size=1, max_size=16))
            buf[at : at + len(chunk)] = chunk
        elif op == "zero":
            n = draw(st.integers(1, 4096))
            buf[at : at + n] = bytes(len(buf[at : at + n]))
        what.append(f"{op}@{at}")
    return bytes(buf), "bytes " + ",".join(what)


def _paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, (*prefix, i))
    return out


def _replace(data: Any, path: tuple, value: Any, delete: bool = False) -> Any:
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(data, dict):
        data = dict(data)
        if not rest:
            if delete:
                data.pop(head, None)
            else:
                data[head] = value
        else:
            data[head] = _replace(data[head], rest, value, delete)
    else:
        data = list(data)
        if delete and not rest:
            del data[head]
        else:
            data[head] = _replace(data[head], rest, value, delete)
    return data


nasty_values = st.one_of(
    st.sampled_from(NASTY),
    st.integers(),
    st.floats(),
    st.text(max_size=30),
    st.lists(st.floats(), max_size=4),
)


@st.composite
def tree_mutations(draw, data: Any) -> tuple[Any, str]:
    """1–3 structural edits of a parsed file: a value replaced, a key dropped or added,
    a value wrapped in a list, a list made huge."""
    what = []
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add", "wrap", "repeat"]))
        if op == "replace":
            data = _replace(data, path, draw(nasty_values))
        elif op == "delete" and path:
            data = _replace(data, path, None, delete=True)
        elif op == "add":
            parent = path[:-1] if path else ()
            target = data
            for p in parent:
                target = target[p]
            if isinstance(target, dict):
                key = draw(st.sampled_from(["extra", "name", "seed", "dt", "description", "unknown_key"]))
                data = _replace(data, (*parent, key), draw(nasty_values))
        elif op == "wrap":
            data = _replace(data, path, [_get(data, path)])
        elif op == "repeat":
            value = _get(data, path)
            if isinstance(value, list) and value:
                data = _replace(data, path, value * draw(st.sampled_from([2, 50, 1000])))
        what.append(f"{op} {'.'.join(map(str, path)) or '.'}")
    return data, "tree " + "; ".join(what)


def _get(data: Any, path: tuple) -> Any:
    for p in path:
        data = data[p]
    return data


# --------------------------------------------------------------------------- checks


class Hung(Exception):
    pass


class Wrong(Exception):
    pass


class Partial(Exception):
    pass


class Late(Exception):
    """An experiment accepted whole whose trial then could not run (it should have been refused)."""


def _alarm(signum, frame):
    raise Hung


def _strict_json(text: str) -> Any:
    def refuse(name):
        raise Wrong(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _no_escape_codes(text: str) -> None:
    from rich.text import Text

    plain = Text.from_ansi(text).plain if "\x1b[" in text else text
    if any(c in plain for c in ("\x1b", "\x9b", "\u202e")):
        raise Wrong("raw control characters in terminal text")


def check_outputs(directory: Path, existed: set[Path]) -> None:
    """Every new entry in ``directory`` is a complete file of its kind (no temporary
    file, no empty directory); raises Partial otherwise."""
    for p in sorted(directory.rglob("*")):
        if p in existed:
            continue
        if p.is_dir():
            if not any(p.iterdir()):
                raise Partial(f"an empty directory {p.name} left behind")
            continue
        if p.name.startswith(".") or ".tmp" in p.name:
            raise Partial(f"a temporary file {p.name} left behind")
        try:
            check_file(p)
        except Exception as e:  # noqa: BLE001 - any failure to read it back is a partial file
            raise Partial(f"{p.name} is incomplete ({type(e).__name__}: {e})") from None


def check_file(p: Path) -> None:
    """Read ``p`` back by its extension; raises if it is not complete."""
    suffix = p.suffix.lower()
    if suffix == ".npz":
        from encircle import load_trajectory

        load_trajectory(p)
    elif suffix in (".html", ".htm"):
        text = p.read_text(encoding="utf-8")
        if "</html>" not in text or 'id="replay-data"' not in text:
            raise ValueError("no closing </html> or no data element")
    elif suffix in (".png", ".gif", ".jpg"):
        from PIL import Image

        with Image.open(p) as im:
            im.load()
    elif suffix == ".svg":
        import xml.etree.ElementTree as ET

        ET.parse(p)
    elif suffix == ".pdf":
        data = p.read_bytes()
        if not data.startswith(b"%PDF") or b"%%EOF" not in data[-1024:]:
            raise ValueError("no PDF trailer")
    elif suffix == ".json":
        json.loads(p.read_text(encoding="utf-8"))
    elif suffix == ".parquet":
        import pyarrow.parquet as pq

        pq.read_table(p)
    elif suffix == ".md":
        p.read_text(encoding="utf-8")
    elif suffix in (".sqlite", ".db"):
        conn = sqlite3.connect(f"file:{p}?mode=ro", uri=True)
        try:
            conn.execute("SELECT COUNT(*) FROM trials").fetchone()
        finally:
            conn.close()
    elif suffix == ".mp4":
        if b"moov" not in p.read_bytes():
            raise ValueError("no moov atom")


def _one_line(e: BaseException) -> None:
    text = str(e)
    if not text or "\n" in text or len(text) > 2000:
        raise Wrong(f"error message is not one line: {text[:200]!r}")


def run_scenario(path: Path, out: Path) -> None:
    from rich.console import Console

    from encircle.commands.run import metrics_table
    from encircle.commands.trial import resolve_trial
    from encircle.sim import simulate
    from encircle.text import markup, output_json

    sc, p_name, e_name, p_kw, e_kw = resolve_trial(str(path), None, None, 0, ())
    sc = dataclasses.replace(sc, max_time=min(sc.max_time, 3 * sc.dt))
    result = simulate(sc, p_name, e_name, seed=0, pursuer_params=p_kw, evader_params=e_kw)
    _strict_json(output_json(result.metrics.to_dict() | {"scenario": sc.name}))
    console = Console(file=io.StringIO(), width=100, force_terminal=False)
    console.print(metrics_table(result.metrics, markup(f"{sc.name}: {p_name} vs {e_name}")))
    _no_escape_codes(console.file.getvalue())


def run_experiment(path: Path, out: Path) -> None:
    from encircle.experiments.spec import load_experiment
    from encircle.experiments.trials import run_trial

    exp = load_experiment(path)
    specs = exp.trials()
    for spec in specs[:1]:
        _ = spec.key
        run_trial(dataclasses.replace(spec, max_time=0.3))


def run_mixed(path: Path, out: Path) -> None:
    """Load an experiment; run the first trial of every group (a trial that the loading
    accepted and that cannot run is a late refusal, :class:`Late`)."""
    from encircle.errors import InputError
    from encircle.experiments.spec import load_experiment
    from encircle.experiments.trials import run_trial

    exp = load_experiment(path)
    for group in exp.groups:
        spec = group.trials()[0]
        try:
            run_trial(dataclasses.replace(spec, max_time=0.3))
        except InputError as e:
            raise Late(f"{group.where}: accepted, then the trial failed: {e}") from None


def run_metadata(path: Path, out: Path) -> None:
    from encircle.learned import read_metadata

    read_metadata(path.with_suffix(".zip"))


def run_npz(path: Path, out: Path) -> None:
    from encircle.metrics import compute_metrics
    from encircle.viz.animate import FrameRenderer
    from encircle.viz.frames import load_with_extras
    from encircle.viz.replay import write_replay

    traj = load_with_extras(path)
    m = compute_metrics(traj)
    write_replay(traj, out / "replay.html", m)
    FrameRenderer(traj, m, size=2.0, dpi=40).render(traj.t.shape[0] - 1)


def run_sqlite(path: Path, out: Path) -> None:
    from encircle.errors import InputError
    from encircle.experiments.export import export_parquet
    from encircle.experiments.report import write_report

    errors = []
    for write in (lambda: write_report(path, out / "report", "svg"), lambda: export_parquet(path, out / "parquet")):
        try:
            write()
        except InputError as e:
            errors.append(e)
    if errors:
        raise errors[0]


def run_options(path: Path, out: Path) -> None:
    """The command line of ``path`` (a JSON list of arguments) through the CLI in this
    process: exit 0, or exit 2 with one ``error:`` line."""
    from click.testing import CliRunner

    from encircle.cli import cli

    args = json.loads(path.read_text(encoding="utf-8"))
    res = CliRunner().invoke(cli, [a.replace("{out}", str(out)) for a in args])
    if res.exit_code not in (0, 2):
        exc = res.exception
        if exc is not None and not isinstance(exc, SystemExit):
            raise exc
        raise Wrong(f"exit status {res.exit_code}: {res.output[-200:]!r}")
    if res.exit_code == 2:
        lines = [x for x in res.output.strip().splitlines() if x.strip()]
        if not lines or not lines[-1].startswith("error: ") or sum(x.startswith("error: ") for x in lines) != 1:
            raise Wrong(f"exit 2 without one error line: {res.output[-300:]!r}")
        if "Warning" in res.output:
            raise Wrong(f"a raw warning: {res.output[-300:]!r}")


#: Special files given to every reader (kind ``special``): what the path names, made in a directory.
SPECIAL = ("/dev/zero", "/dev/urandom", "fifo", "directory", "symlink to /dev/zero", "/dev/null")


SUFFIXES = {"scenario": ".yaml", "experiment": ".yaml", "npz": ".npz", "sqlite": ".sqlite", "metadata": ".json"}


def make_special(how: str, where: Path, suffix: str) -> Path:
    """The special file ``how`` as a reader is given it: the device itself, or a FIFO, a
    directory or a symlink named with the reader's ``suffix`` (the metadata reader is
    given the model beside a metadata file that is the special one)."""
    if how.startswith("/dev/") and suffix != ".json":
        return Path(how)
    path = where / f"special{suffix}"
    if how.startswith("/dev/"):
        path.symlink_to(how)
        return path
    if how == "fifo":
        os.mkfifo(path)
    elif how == "directory":
        path.mkdir()
    else:
        path.symlink_to("/dev/zero")
    return path


RUNNERS = {"scenario": run_scenario, "experiment": run_experiment, "npz": run_npz, "sqlite": run_sqlite,
           "metadata": run_metadata, "mixed": run_mixed, "options": run_options}
SPECIAL_READERS = ("scenario", "experiment", "npz", "sqlite", "metadata")


def classify(kind: str, path: Path, timeout: float, workdir: Path | None = None) -> tuple[str, str]:
    """(class, detail) of feeding ``path`` to the ``kind`` runner; outputs go to a fresh
    directory in ``workdir`` (default: beside ``path``), which must be left as it was."""
    from encircle.errors import InputError

    workdir = path.parent if workdir is None else workdir
    out = Path(tempfile.mkdtemp(prefix="out-", dir=workdir))
    existed = set(out.rglob("*"))
    before = set(workdir.iterdir())
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        try:
            RUNNERS[kind](path, out)
            verdict = ("clean", "ok")
        except InputError as e:
            _one_line(e)
            verdict = ("clean", f"error: {e}"[:160])
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        check_outputs(out, existed)
        left = {p for p in set(workdir.iterdir()) - before - {out}}
        if left:
            raise Partial(f"left beside the input: {sorted(p.name for p in left)}")
    except Hung:
        verdict = ("hung", f"more than {timeout} s")
    except Wrong as e:
        verdict = ("wrong", str(e))
    except Partial as e:
        verdict = ("partial output", str(e))
    except Late as e:
        verdict = ("late refusal", str(e)[:200])
    except BaseException as e:  # noqa: BLE001 - anything else would be a traceback from the CLI
        if isinstance(e, KeyboardInterrupt):
            raise
        tb = traceback.extract_tb(e.__traceback__)
        where = f"{Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else "?"
        verdict = ("traceback", f"{type(e).__name__}: {str(e)[:160]} at {where}")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        shutil.rmtree(out, ignore_errors=True)
    return verdict


# --------------------------------------------------------------------------- the command line

OPTION_VALUES = ["0", "-1", "1", "29", "0.5", "1e308", "-1e308", "1e400", "1" + "0" * 400, "inf", "nan", "",
                 " ", "100000", "1000000000", "9223372036854775808", "abc", "[" * 100 + "]" * 100, "[1, 2]",
                 "{a: 1}", "true", "null", "\x1b[31m", "1e-300"]
RUN_KEYS = {"--param": ["shrink_gain", "loss_hysteresis", "pursuers", "min_group", "evader.max_speed"],
            "--uncertainty": ["delay", "position_noise", "noise_bound", "drop_probability", "error_bound"],
            "--sensing": ["range", "communication"]}


@st.composite
def option_lines(draw) -> tuple[list[str], str]:
    """An ``encircle run`` or ``animate`` command line with one hostile option value."""
    value = draw(st.one_of(st.sampled_from(OPTION_VALUES), st.integers().map(str), st.floats().map(repr),
                           st.text(max_size=12)))
    if draw(st.booleans()):
        option = draw(st.sampled_from(["--seed", "--max-time", "--evader", "--pursuers", *RUN_KEYS]))
        if option in RUN_KEYS:
            value = f"{draw(st.sampled_from(RUN_KEYS[option]))}={value}"
        args = ["run", "open", "--max-time", "0.2", "--json", option, value]
    else:
        option = draw(st.sampled_from(["--every", "--fps", "--dpi", "--trail"]))
        args = ["animate", "{out}/none.npz", "{out}/a.gif", option, value]
    return args, f"options {' '.join(args[3:])[:80]}"


# --------------------------------------------------------------------------- the campaign


def _npz_tree(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


@st.composite
def npz_mutations(draw, arrays: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], str]:
    arrays = dict(arrays)
    what = []
    for _ in range(draw(st.integers(1, 2))):
        key = draw(st.sampled_from(sorted(arrays)))
        op = draw(st.sampled_from(["drop", "reshape", "retype", "nan", "huge", "scenario", "meta", "extra", "empty"]))
        a = arrays.get(key)
        if op == "drop":
            arrays.pop(key, None)
        elif op == "reshape" and a is not None and a.size:
            arrays[key] = a.reshape(-1) if a.ndim > 1 else np.stack([a, a], axis=-1)
        elif op == "retype" and a is not None:
            dtype = draw(st.sampled_from(["U8", "S4", "complex128", "bool", "int8", "float16", "uint64"]))
            with contextlib.suppress(ValueError, TypeError, OverflowError):
                arrays[key] = a.astype(dtype)
        elif op == "nan" and a is not None and a.dtype.kind == "f" and a.size:
            b = a.copy()
            b.flat[draw(st.integers(0, b.size - 1))] = draw(st.sampled_from([np.nan, np.inf, -np.inf, 1e308]))
            arrays[key] = b
        elif op == "huge" and a is not None and a.dtype.kind in "fi" and a.size:
            arrays[key] = a * draw(st.sampled_from([1e300, -1e300, 0.0]))
        elif op in ("scenario", "meta"):
            try:
                data = json.loads(str(arrays.get(op, np.array("{}"))))
            except ValueError:  # an earlier edit of this mutant retyped or reshaped it
                data = {}
            data, how = draw(tree_mutations(data))
            arrays[op] = np.array(json.dumps(data))
            what.append(how)
        elif op == "extra":
            arrays[draw(st.sampled_from(["cell_99", "cell_-1", "headings", "x"]))] = np.zeros(
                draw(st.sampled_from([(0,), (3, 2), (7,)]))
            )
        elif op == "empty" and a is not None and a.ndim:
            arrays[key] = a[:0]
        what.append(f"{op} {key}")
    return arrays, "npz " + "; ".join(what)


SQL_VALUES = ["NULL", "0", "-1", "1e308", "'x'", "'[/] <!--<script> |'", "X'00ff'", "'{'", "'[1, 2]'",
              "'{\"obstacles\": \"many\"}'", "'{\"obstacles\": 1e300}'", "9223372036854775807", "'nan'"]


@st.composite
def sqlite_mutations(draw, columns: dict[str, list[str]]) -> tuple[list[str], str]:
    """SQL statements that damage a results database's content or schema."""
    statements = []
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["update", "update", "drop_table", "drop_column", "rename", "delete", "insert"]))
        table = draw(st.sampled_from(sorted(columns)))
        col = draw(st.sampled_from(columns[table]))
        if op == "update":
            statements.append(f'UPDATE {table} SET "{col}" = {draw(st.sampled_from(SQL_VALUES))} '
                              f"WHERE rowid = {draw(st.integers(1, 3))}")
        elif op == "drop_table":
            statements.append(f"DROP TABLE {table}")
        elif op == "drop_column":
            statements.append(f'ALTER TABLE {table} DROP COLUMN "{col}"')
        elif op == "rename":
            statements.append(f'ALTER TABLE {table} RENAME COLUMN "{col}" TO "{col}_old"')
        elif op == "delete":
            statements.append(f"DELETE FROM {table}")
        else:
            statements.append(f"INSERT INTO {table} DEFAULT VALUES")
    return statements, "sql " + "; ".join(statements)


def campaign(kinds: list[str], examples: int, timeout: float, save_failures: Path | None,
             verbose: bool = False, derandomize: bool = True) -> dict[str, Counter]:
    """Run ``examples`` mutants of each kind; the tally {kind: Counter(class)}."""
    tally: dict[str, Counter] = {k: Counter() for k in kinds}
    failures: list[tuple[str, str, str, str]] = []
    work = Path(tempfile.mkdtemp(prefix="fuzz-"))
    try:
        for kind in kinds:
            seed_dir = work / f"seed-{kind}"
            seed_dir.mkdir()
            case_dir = work / kind
            case_dir.mkdir()
            counter = [0]

            def feed(payload: bytes, suffix: str, how: str, kind=kind, case_dir=case_dir, counter=counter) -> None:
                counter[0] += 1
                path = case_dir / f"case{counter[0]}{suffix}"
                path.write_bytes(payload)
                cls, detail = classify(kind, path, timeout)
                tally[kind][cls] += 1
                if cls != "clean":
                    failures.append((kind, cls, how, detail))
                    if save_failures:
                        save_failures.mkdir(parents=True, exist_ok=True)
                        shutil.copy(path, save_failures / f"{kind}-{counter[0]}{suffix}")
                if verbose:
                    print(f"{kind} {counter[0]} {cls}: {how[:100]} -> {detail[:100]}", file=sys.stderr)
                path.unlink(missing_ok=True)
                for p in case_dir.iterdir():  # a sidecar a reader left (-wal, -shm)
                    if p.is_file():
                        p.unlink()

            cfg = settings(max_examples=examples, derandomize=derandomize, database=None, deadline=None,
                           suppress_health_check=list(HealthCheck), print_blob=False)
            if kind == "special":
                for reader in SPECIAL_READERS:
                    for how in SPECIAL:
                        counter[0] += 1
                        where = case_dir / f"case{counter[0]}"
                        where.mkdir()
                        path = make_special(how, where, SUFFIXES[reader])
                        cls, detail = classify(reader, path, timeout, where)
                        tally[kind][cls] += 1
                        if cls != "clean":
                            failures.append((kind, cls, f"{reader} {how}", detail))
                        if verbose:
                            print(f"special {reader} {how}: {cls} -> {detail[:100]}", file=sys.stderr)
                        shutil.rmtree(where, ignore_errors=True)
                continue
            if kind in ("scenario", "experiment", "metadata", "mixed"):
                seeds = {"scenario": scenario_seeds, "experiment": experiment_seeds, "metadata": metadata_seeds,
                         "mixed": mixed_seeds}[kind]()
                texts = [(fmt, _dump(d, fmt), d) for fmt, d in seeds]

                @cfg
                @given(st.data())
                def one(data):
                    fmt, text, tree = texts[data.draw(st.integers(0, len(texts) - 1))]
                    if data.draw(st.booleans()):
                        payload, how = data.draw(byte_mutations(text))
                    else:
                        if kind == "mixed":  # the first group stays valid, the second is mutated
                            second, how = data.draw(tree_mutations(tree["groups"][1]))
                            mutated = tree | {"groups": [tree["groups"][0], second]}
                        else:
                            mutated, how = data.draw(tree_mutations(tree))
                        try:
                            payload = _dump(mutated, fmt)
                        except (TypeError, ValueError, OverflowError, yaml.YAMLError):
                            payload = _dump(mutated, ".yaml")
                            fmt = ".yaml"
                    feed(payload, fmt, f"{fmt} {how}")

            elif kind == "options":

                @cfg
                @given(option_lines())
                def one(line):
                    args, how = line
                    feed(json.dumps(args).encode(), ".json", how)

            elif kind == "npz":
                seeds = [(p.read_bytes(), _npz_tree(p)) for p in npz_seeds(seed_dir)]

                @cfg
                @given(st.data())
                def one(data):
                    raw, arrays = seeds[data.draw(st.integers(0, len(seeds) - 1))]
                    if data.draw(st.booleans()):
                        payload, how = data.draw(byte_mutations(raw))
                    else:
                        mutated, how = data.draw(npz_mutations(arrays))
                        buf = io.BytesIO()
                        np.savez_compressed(buf, **mutated)  # type: ignore[arg-type]
                        payload = buf.getvalue()
                    feed(payload, ".npz", how)

            else:
                (db,) = sqlite_seeds(seed_dir)
                raw = db.read_bytes()
                conn = sqlite3.connect(db)
                columns = {t: [r[1] for r in conn.execute(f"PRAGMA table_info({t})")] for t in ("trials", "experiments")}
                conn.close()

                @cfg
                @given(st.data())
                def one(data):
                    if data.draw(st.booleans()):
                        payload, how = data.draw(byte_mutations(raw))
                    else:
                        statements, how = data.draw(sqlite_mutations(columns))
                        scratch = seed_dir / "scratch.sqlite"
                        scratch.write_bytes(raw)
                        conn = sqlite3.connect(scratch)
                        for sql in statements:
                            with contextlib.suppress(sqlite3.Error):
                                conn.execute(sql)
                        conn.commit()
                        conn.close()
                        payload = scratch.read_bytes()
                    feed(payload, ".sqlite", how)

            one()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    tally["_failures"] = failures  # type: ignore[assignment]
    return tally


def table(tally: dict[str, Counter]) -> str:
    rows = [("kind", "tried", *CLASSES)]
    total = Counter()
    for kind, c in tally.items():
        if kind.startswith("_"):
            continue
        rows.append((kind, str(sum(c.values())), *(str(c[k]) for k in CLASSES)))
        total.update(c)
    rows.append(("all", str(sum(total.values())), *(str(total[k]) for k in CLASSES)))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = [" | ".join(v.rjust(w) if i else v.ljust(w) for i, (v, w) in enumerate(zip(r, widths))) for r in rows]
    lines.insert(1, "-+-".join("-" * w for w in widths))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kinds", default="scenario,experiment,npz,sqlite,metadata,mixed,options,special")
    ap.add_argument("--examples", type=int, default=int(os.environ.get("ENCIRCLE_FUZZ_EXAMPLES", "100")))
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds one input may take")
    ap.add_argument("--save-failures", type=Path, default=None)
    ap.add_argument("--json", action="store_true", help="print the tally and failures as JSON")
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--random", action="store_true", help="new random mutants (default: the same every run)")
    args = ap.parse_args(argv)
    kinds = [k for k in args.kinds.split(",") if k]
    tally = campaign(kinds, args.examples, args.timeout, args.save_failures, args.verbose, not args.random)
    failures = tally.pop("_failures")
    if args.json:
        print(json.dumps({"tally": {k: dict(v) for k, v in tally.items()}, "failures": failures}))
    else:
        print(table(tally))
        for kind, cls, how, detail in failures[:50]:
            print(f"{kind} {cls}: {how[:120]} -> {detail}")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
