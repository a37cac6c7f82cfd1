"""Hostile and careless input through the real command line, in subprocesses with a time
and a memory limit: every case ends in exit 2 with one line naming the problem, or in
exit 0 with a valid result; never a traceback, a hang, or a partial output file.

Two parts: the explicit cases (one or more per failure class of the robustness issue:
unbounded work, non-finite state, unescaped text, unsafe outputs, tracebacks, damaged
files), each a ``python -m encircle`` process; and the hypothesis-driven mutations of
valid scenario, experiment, ``.npz`` and SQLite files, many per process
(``tests/fuzz_driver.py``; ``ENCIRCLE_FUZZ_EXAMPLES`` raises their number, and
``python tests/fuzz_driver.py --examples N`` prints the table of a bigger campaign).
"""

from __future__ import annotations

import io
import json
import os
import re
import resource
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from fuzz_driver import SPECIAL, SPECIAL_READERS, check_outputs

#: Address space of each subprocess: numba and matplotlib fit; a 24 GiB allocation does not.
MEMORY_LIMIT = 3 * 2**30
#: Seconds one command may take (the slowest valid case is about 5 s on an idle machine).
TIME_LIMIT = 120
#: Mutants per kind in the hypothesis part (a few seconds of work per kind and 100).
EXAMPLES = int(os.environ.get("ENCIRCLE_FUZZ_EXAMPLES", "60"))

COMPILING = "compiling geometry kernels"


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _encircle(args: list[str], cwd: Path, timeout: float = TIME_LIMIT) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(
            [sys.executable, "-m", "encircle", *args],
            cwd=cwd, capture_output=True, text=True, timeout=timeout, preexec_fn=_limits,
            env=os.environ | {"MPLBACKEND": "Agg", "COLUMNS": "120"},
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        pytest.fail(f"hung: encircle {' '.join(args)[:200]} ran longer than {timeout} s")


# --- the files the cases read ------------------------------------------------------------


def _scenario(**changes) -> dict:
    from encircle.world import load_scenario

    return load_scenario("open").to_dict() | {"max_time": 1.0} | changes


def _bomb(levels: int = 9) -> str:
    lines = ['l0: &l0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def _polygon(k: int, centre=(16.0, 4.0), r=2.0) -> list:
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    return np.c_[centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)].tolist()


DEEP = 100_000
BIG = "1" + "0" * 299  # a 300-digit integer
HUGE_INT = 10**400  # past float range
HUGE = str(HUGE_INT)

FILES: dict[str, str] = {
    "seeds.yaml": "name: x\nscenarios: open\nseeds: 1000000000\n",
    "grid.yaml": (
        "name: x\nscenarios:\n  fig5:\n    obstacles: {from: 0, to: 999}\n    pursuers: {from: 1, to: 1000}\n"
        "pursuers:\n  oa-ecbvc:\n    shrink_gain: {from: 1, to: 1000}\n    min_box_half: {from: 1, to: 1000}\n"
        "seeds: 10\n"
    ),
    "bomb-description.yaml": _bomb() + yaml.safe_dump(_scenario() | {"description": "x"}).replace(
        "description: x", "description: *l8"
    ),
    "bomb-params.yaml": _bomb() + "name: x\nscenarios: open\npursuers:\n  oa-ecbvc: {shrink_gain: *l8}\nseeds: 1\n",
    "bomb-grid.yaml": _bomb() + "name: x\nscenarios:\n  fig5: {obstacles: *l8}\nseeds: 1\n",
    "vertices.yaml": yaml.safe_dump(_scenario(obstacles=[_polygon(1000)])),
    "dt-tiny.yaml": yaml.safe_dump(_scenario(dt=1e-12)),
    "dt-huge.yaml": yaml.safe_dump(_scenario()).replace("dt: 0.1", "dt: 1.0e+308"),
    "digits.yaml": yaml.safe_dump(_scenario()).replace("max_time: 1.0", f"max_time: {BIG}"),
    "deep.yaml": "name: x\na: " + "[" * DEEP + "]" * DEEP + "\n",
    "deep.json": '{"name": "x", "a": ' + "[" * DEEP + "]" * DEEP + "}",
    "deep.toml": 'name = "x"\na = ' + "[" * DEEP + "]" * DEEP + "\n",
    "empty-obstacle.yaml": yaml.safe_dump(_scenario(obstacles=[[]])),
    "markup.yaml": yaml.safe_dump(_scenario(name="results [/] final [bold]x")),
    "escapes.yaml": yaml.safe_dump(_scenario(name="evil\x1b[31m red\x1b]0;title\x07")),
    "script.yaml": yaml.safe_dump(_scenario(name="<!--<script>", description="</script><script>alert(1)</script>")),
    "pipe.yaml": yaml.safe_dump(_scenario(name="a | b <i>x</i>")),
    "tiny-exp.yaml": "name: tiny | <b>[/]</b>\nscenarios: open\nseeds: 2\nmax_time: 0.5\n",
    # bounded reading: a device inside an experiment, a million values, 100,000 vertices
    "zero-exp.yaml": "name: x\nscenarios: /dev/zero\nseeds: 1\n",
    "million.yaml": "name: m\nobstacles:\n  - [" + "0," * 1_200_000 + "0]\n",
    "vertices-100k.json": json.dumps(_scenario(obstacles=[[[float(i % 7), float(i % 5)] for i in range(100_000)]])),
    # integer literals past float range, in the scenario's numbers and in seeds
    **{f"huge-{key}.yaml": yaml.safe_dump(_scenario(**{key: "HUGE"})).replace("HUGE", HUGE)
       for key in ("dt", "max_time", "capture_radius")},
    "huge-radius.yaml": yaml.safe_dump(_scenario(pursuers=_scenario()["pursuers"] | {"radius": "HUGE"})).replace(
        "HUGE", HUGE),
    "huge-speed.yaml": yaml.safe_dump(_scenario(evader=_scenario()["evader"] | {"max_speed": "HUGE"})).replace(
        "HUGE", HUGE),
    "huge-seeds.yaml": f"name: x\nscenarios: open\nseeds: [{HUGE}]\nmax_time: 0.3\n",
    "far-vertices.yaml": yaml.safe_dump(_scenario(obstacles=[[[1e300, 1e300], [-1e300, 1e300], [0.0, -1e300]]])),
    "policy.zip": "not read: its metadata is refused first",
    "policy.json": json.dumps({"encircle_policy": 1, "observation_size": HUGE_INT, "env": {}}),
    "deep-policy.zip": "not read: its metadata is refused first",
    "deep-policy.json": '{"a": ' + "[" * DEEP + "]" * DEEP + "}",
    "foreign.sqlite": "",  # made an SQLite database of another program by the fixture
}


# --- the explicit cases --------------------------------------------------------------------

#: (id, arguments, expected: "error" (exit 2), "ok" (exit 0) or "either", a regex the
#: error line must match). Files of FILES and run.npz / results.sqlite (valid) and
#: bad-*.npz / bad-*.sqlite (damaged) are in the working directory.
CASES = [
    ("seeds-count", ["sweep", "seeds.yaml", "--db", "r.sqlite"], "error", "seeds must be at most"),
    ("grid-product", ["sweep", "grid.yaml", "--db", "r.sqlite"], "error", "trials"),
    ("alias-bomb-description", ["run", "bomb-description.yaml"], "error", "more than 100,000 values"),
    ("alias-bomb-params", ["sweep", "bomb-params.yaml", "--db", "r.sqlite"], "error", "values"),
    ("alias-bomb-grid", ["sweep", "bomb-grid.yaml", "--db", "r.sqlite"], "error", "values"),
    ("1000-vertices", ["run", "vertices.yaml", "--max-time", "0.3"], "either", "obstacles"),
    ("oavc-sigma", ["run", "open", "--pursuers", "oavc", "--param", "sigma=1e-300", "--max-time", "0.3"],
     "error", "sigma: must be at least"),
    ("pursuers-10000", ["run", "open", "--param", "pursuers=10000"], "error", "pursuers"),
    ("obstacles-200", ["run", "fig5", "--param", "obstacles=200"], "error", "obstacles"),
    ("dt-1e-12", ["run", "dt-tiny.yaml"], "error", "dt"),
    ("dt-1e308", ["run", "dt-huge.yaml"], "error", "dt"),
    ("max-time-inf", ["run", "forest", "--max-time", "inf"], "error", "max-time"),
    ("compare-max-time-inf", ["compare", "open", "--seeds", "0:1", "--max-time", "inf"], "error", "max-time"),
    ("noise-1e300", ["run", "forest", "--uncertainty", "position_noise=1.0e+300", "--json"], "error", "noise"),
    ("name-markup", ["run", "markup.yaml", "--max-time", "0.3", "--html", "m.html"], "ok", None),
    ("name-escapes", ["run", "escapes.yaml", "--max-time", "0.3", "--html", "e.html"], "ok", None),
    ("name-script", ["run", "script.yaml", "--max-time", "0.3", "--html", "s.html"], "ok", None),
    ("name-pipe", ["run", "pipe.yaml", "--max-time", "0.3", "--json"], "ok", None),
    ("seed-minus-1", ["run", "open", "--seed", "-1", "--max-time", "0.3", "--json"], "either", "seed"),
    ("300-digits-param", ["run", "fig5", "--param", f"obstacles={BIG}"], "error", "obstacles"),
    ("300-digits-file", ["run", "digits.yaml"], "error", "max_time"),
    ("300-digits-seed", ["run", "open", "--seed", BIG], "either", "seed"),
    ("deep-yaml", ["run", "deep.yaml"], "error", "nested"),
    ("deep-json", ["run", "deep.json"], "error", "nested"),
    ("deep-toml", ["run", "deep.toml"], "error", "nested"),
    ("obstacles-empty", ["run", "empty-obstacle.yaml"], "error", r"obstacles\[0\]"),
    ("pursuers-0", ["run", "open", "--param", "pursuers=0"], "error", "pursuers"),
    ("pursuers-40", ["run", "open", "--param", "pursuers=40"], "error", "pursuers"),
    ("turn-sigma-1e308", ["run", "open", "--evader", "random-walk", "--param", "evader.turn_sigma=1e308",
                          "--max-time", "0.3", "--json"], "either", "turn_sigma"),
    ("compare-seeds-1e12", ["compare", "open", "--seeds", "0:1000000000000"], "error", "seeds"),
    ("scheduler-not-a-url", ["sweep", "tiny-exp.yaml", "--db", "r.sqlite", "--scheduler", "not a url",
                             "--connect-timeout", "2", "-q"], "error", "scheduler"),
    ("save-no-directory", ["run", "forest", "--save", "nodir/run.npz"], "error", "nodir/run.npz: no such directory"),
    ("save-wrong-extension", ["run", "open", "--save", "run.dat"], "error", r"run\.dat: .*\.npz"),
    ("html-is-a-directory", ["replay", "run.npz", "--html", "sub"], "error", "sub"),
    ("outputs-all", ["run", "open", "--max-time", "1", "--save", "o.npz", "--plot", "o.png", "--html", "o.html",
                     "--animate", "o.gif"], "ok", None),
    ("report-ok", ["report", "results.sqlite", "--out", "rep", "--format", "svg"], "ok", None),
    ("export-ok", ["export", "results.sqlite", "--parquet", "pq"], "ok", None),
    ("report-out-is-a-file", ["report", "results.sqlite", "--out", "run.npz"], "error", "is a file|not a directory"),
    # bounded reading (issue 25, part 4)
    ("dev-zero-scenario", ["run", "/dev/zero"], "error", "/dev/zero: cannot read the scenario file"),
    ("dev-urandom-scenario", ["run", "/dev/urandom"], "error", "a character device"),
    ("fifo-scenario", ["run", "pipe.fifo"], "error", "pipe.fifo: cannot read the scenario file .a FIFO"),
    ("dev-zero-experiment", ["sweep", "/dev/zero", "--db", "r.sqlite"], "error", "cannot read the experiment file"),
    ("dev-zero-in-experiment", ["sweep", "zero-exp.yaml", "--db", "r.sqlite"], "error", "scenarios./dev/zero"),
    ("fifo-npz", ["replay", "pipe.fifo", "--html", "r.html"], "error", "cannot read the trajectory file .a FIFO"),
    ("dev-zero-db", ["report", "/dev/zero", "--out", "rep"], "error", "cannot read the results database"),
    ("million-values", ["run", "million.yaml"], "error", "more than 100,000 values"),
    ("vertices-100k", ["run", "vertices-100k.json"], "error", "values|vertices"),
    # one number path (part 5)
    *[(f"huge-{key}", ["run", f"huge-{key}.yaml"], "error", f"{name}: out of range")
      for key, name in (("dt", "dt"), ("max_time", "max_time"), ("capture_radius", "capture_radius"),
                        ("radius", "pursuers.radius"), ("speed", "evader.max_speed"))],
    ("huge-seeds", ["sweep", "huge-seeds.yaml", "--db", "r.sqlite"], "error", "seeds: out of range"),
    ("huge-policy-metadata", ["run", "open", "--evader", "policy", "--param", "path=policy.zip"], "error",
     "observation_size: out of range|stable-baselines3|torch"),
    ("deep-policy-metadata", ["run", "open", "--evader", "policy", "--param", "path=deep-policy.zip"], "error",
     "nested more than 64|stable-baselines3|torch"),
    ("deep-param", ["run", "open", "--param", "obstacles=" + "[" * 5000 + "]" * 5000], "error", "nested"),
    ("deep-uncertainty", ["run", "open", "--uncertainty", "delay=" + "[" * 5000 + "]" * 5000], "error", "nested"),
    ("animate-trail-1e308", ["animate", "run.npz", "a.gif", "--trail", "1e308"], "error", "--trail"),
    ("animate-every-100000", ["animate", "run.npz", "a.gif", "--every", "100000"], "ok", None),
    ("animate-dpi-100000", ["animate", "run.npz", "a.gif", "--dpi", "100000"], "error", "--dpi"),
    ("connect-timeout-1e308", ["sweep", "tiny-exp.yaml", "--db", "r.sqlite", "--scheduler", "tcp://127.0.0.1:9",
                               "--connect-timeout", "1e308"], "error", "--connect-timeout: must be at most"),
    ("sweep-foreign-db", ["sweep", "tiny-exp.yaml", "--db", "foreign.sqlite"], "error", "not a results database"),
    ("sweep-text-db", ["sweep", "tiny-exp.yaml", "--db", "bad-text.sqlite"], "error", "not a results database"),
    ("sweep-truncated-db", ["sweep", "tiny-exp.yaml", "--db", "bad-truncated.sqlite"], "error", "damaged"),
    ("insecure-unreachable", ["sweep", "tiny-exp.yaml", "--db", "r.sqlite", "--scheduler", "tcp://127.0.0.1:9",
                              "--insecure", "--connect-timeout", "1", "-q"], "error", "cannot connect|distributed"),
    # silent answers (part 5)
    ("delay-longer-than-trial", ["run", "open", "--max-time", "3", "--uncertainty", "delay=1000000000"], "error",
     "uncertainty.delay"),
    ("evader-empty", ["run", "open", "--evader", ""], "error", "--evader: expected the evader strategy's name"),
    ("scheduler-empty", ["sweep", "tiny-exp.yaml", "--db", "r.sqlite", "--scheduler", ""], "error", "scheduler ''"),
    ("far-vertices", ["run", "far-vertices.yaml"], "error", r"obstacles\[0\]\[0\]\[0\]: out of range"),
]
DAMAGED_NPZ = ["truncated", "bit-flipped", "empty", "huge-member", "wrong-shape", "text"]
DAMAGED_DB = ["truncated", "text", "empty", "no-tables", "bad-column", "bad-value"]
CASES += [(f"replay-{d}-npz", ["replay", f"bad-{d}.npz", "--html", "r.html"], "error", f"bad-{d}.npz")
          for d in DAMAGED_NPZ]
CASES += [(f"animate-{d}-npz", ["animate", f"bad-{d}.npz", "a.gif"], "error", f"bad-{d}.npz") for d in DAMAGED_NPZ[:3]]
CASES += [(f"report-{d}-db", ["report", f"bad-{d}.sqlite", "--out", "rep"], "error", f"bad-{d}.sqlite")
          for d in DAMAGED_DB]
CASES += [(f"export-{d}-db", ["export", f"bad-{d}.sqlite", "--parquet", "pq"], "error", f"bad-{d}.sqlite")
          for d in DAMAGED_DB[:3]]


def _damage_npz(src: Path, dst: Path, how: str) -> None:
    raw = src.read_bytes()
    if how == "truncated":
        dst.write_bytes(raw[: len(raw) // 2])
    elif how == "bit-flipped":
        b = bytearray(raw)
        b[len(b) // 2] ^= 0x04
        dst.write_bytes(bytes(b))
    elif how == "empty":
        dst.write_bytes(b"")
    elif how == "text":
        dst.write_text("t,x,y\n0,1,2\n")
    elif how == "huge-member":  # the zip directory declares 28 GiB for t.npy (zip64 extra field)
        with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w", allowZip64=True) as out:
            for name in z.namelist():
                out.writestr(zipfile.ZipInfo(name), z.read(name))
        data = bytearray(dst.read_bytes())
        at = data.find(b"PK\x01\x02")
        data[at + 24 : at + 28] = (28 * 2**30 % 2**32 or 0xFFFFFFF0).to_bytes(4, "little")
        dst.write_bytes(bytes(data))
    else:
        with np.load(src) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["evader"] = arrays["evader"][:-1]
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        dst.write_bytes(buf.getvalue())


def _damage_db(src: Path, dst: Path, how: str) -> None:
    import sqlite3

    raw = src.read_bytes()
    if how == "truncated":
        dst.write_bytes(raw[: len(raw) // 2])
    elif how == "text":
        dst.write_text("key,status\n" * 100)
    elif how == "empty":
        dst.write_bytes(b"")
    else:
        dst.write_bytes(raw)
        conn = sqlite3.connect(dst)
        conn.execute({"no-tables": "DROP TABLE trials", "bad-column": "ALTER TABLE trials DROP COLUMN seed",
                      "bad-value": "UPDATE trials SET captured = 'yes'"}[how])
        conn.commit()
        conn.close()


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """A directory with every file the cases read."""
    import sqlite3

    from encircle import simulate
    from encircle.experiments.spec import experiment_from_dict
    from encircle.experiments.sweep import run_sweep

    d = tmp_path_factory.mktemp("inputs")
    for name, text in FILES.items():
        (d / name).write_text(text, encoding="utf-8")
    simulate("open", seed=1, max_time=0.5).trajectory.save(d / "run.npz")
    run_sweep(experiment_from_dict({"name": "tiny", "scenarios": {"fig5": {"obstacles": [0, 1]}},
                                    "pursuers": ["oa-ecbvc", "oavc"], "seeds": 2, "max_time": 0.5}), d / "results.sqlite")
    conn = sqlite3.connect(d / "results.sqlite")
    conn.execute("PRAGMA journal_mode = DELETE")
    conn.close()
    for how in DAMAGED_NPZ:
        _damage_npz(d / "run.npz", d / f"bad-{how}.npz", how)
    for how in DAMAGED_DB:
        _damage_db(d / "results.sqlite", d / f"bad-{how}.sqlite", how)
    (d / "foreign.sqlite").unlink()
    conn = sqlite3.connect(d / "foreign.sqlite")  # another program's database: a sweep must not write into it
    conn.execute("CREATE TABLE notes (body TEXT)")
    conn.commit()
    conn.close()
    return d


def _stderr_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip() and not line.startswith(COMPILING)]


#: Cases that still fail, outside what the output and error handling can fix.
KNOWN = {
}


@pytest.mark.parametrize(
    "args, expected, pattern",
    [pytest.param(*c[1:], id=c[0], marks=[pytest.mark.xfail(reason=KNOWN[c[0]], run=False)] if c[0] in KNOWN else [])
     for c in CASES],
)
def test_hostile_input_through_the_command_line(inputs, tmp_path, args, expected, pattern):
    import shutil

    work = tmp_path / "work"
    shutil.copytree(inputs, work)
    (work / "sub").mkdir()
    os.mkfifo(work / "pipe.fifo")  # made here: copying a FIFO would block
    unchanged = {p: p.read_bytes() for p in work.glob("*.sqlite")}
    existed = set(work.rglob("*"))
    res = _encircle(args, work)
    lines = _stderr_lines(res.stderr)
    assert "Traceback" not in res.stderr, res.stderr[-3000:]
    assert res.returncode in (0, 2), (res.returncode, res.stderr[-2000:])
    if res.returncode == 2:
        assert expected in ("error", "either"), f"refused a valid input: {res.stderr}"
        if args[0] != "sweep":  # a sweep may first say what it is about to run
            assert len(lines) == 1, lines
        assert lines[-1].startswith("error: ") and sum(line.startswith("error: ") for line in lines) == 1, lines
        if pattern:
            assert re.search(pattern, lines[-1]), lines[-1]
        new = set(work.rglob("*")) - existed
        assert not new, f"a failed command left {sorted(p.name for p in new)}"
        assert {p: p.read_bytes() for p in unchanged} == unchanged, "a failed command changed a database"
    else:
        assert expected in ("ok", "either"), f"accepted: {res.stdout[-500:]} {res.stderr[-500:]}"
        assert "\x1b" not in res.stdout, "raw escape codes reached the terminal"
        if "--json" in args:
            json.loads(res.stdout, parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))
        check_outputs(work, existed)
        for option in ("--save", "--plot", "--html", "--animate", "--out", "--parquet"):
            if option in args:
                assert (work / args[args.index(option) + 1]).exists(), f"{option} wrote nothing"


# --- hypothesis-driven mutations, many per process ------------------------------------------


def test_mutated_files_never_crash_the_readers(tmp_path):
    """Eight kinds of mutants in two processes (the CI machine has two cores)."""
    driver = Path(__file__).with_name("fuzz_driver.py")
    procs = [
        subprocess.Popen(
            [sys.executable, str(driver), "--kinds", kinds, "--examples", str(EXAMPLES), "--json"],
            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_limits,
            env=os.environ | {"MPLBACKEND": "Agg"},
        )  # fmt: skip
        for kinds in ("scenario,npz,metadata,special", "experiment,sqlite,mixed,options")
    ]
    reports = []
    for p in procs:
        try:
            out, err = p.communicate(timeout=20 * TIME_LIMIT)
        except subprocess.TimeoutExpired:
            for q in procs:
                q.kill()
            pytest.fail("the fuzz driver hung")
        assert out.strip(), err[-3000:]
        reports.append(json.loads(out.strip().splitlines()[-1]))
    failures = [f for r in reports for f in r["failures"]]
    tally = {k: v for r in reports for k, v in r["tally"].items()}
    special = len(SPECIAL) * len(SPECIAL_READERS)  # every special file to every reader, once
    assert all(sum(c.values()) == (special if k == "special" else EXAMPLES) for k, c in tally.items()), tally
    assert set(tally) == {"scenario", "npz", "metadata", "special", "experiment", "sqlite", "mixed", "options"}
    assert not failures, "\n".join(" | ".join(f) for f in failures[:20])
