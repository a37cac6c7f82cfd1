"""Hostile and careless input of every kind is one line naming it, before any work:
special files and huge files (bounded reading), numbers past float range and deep
nesting (one number path), answers that would be silently wrong, and a full disk that
leaves nothing behind."""

from __future__ import annotations

import errno
import json
import os
import sqlite3
import warnings

import pytest
import yaml
from click.testing import CliRunner

from encircle.cli import cli
from encircle.errors import InputError
from encircle.experiments.spec import load_experiment
from encircle.settings import MAX_INTEGER, number
from encircle.strict_yaml import MAX_VALUES, StrictLoader
from encircle.world import load_scenario
from encircle.world.parsing import MAX_OBSTACLE_VERTICES

HUGE = "1" + "0" * 400  # an integer literal past float range (1e400 written out)
EXPERIMENT = "name: tiny\nscenarios: open\nseeds: 1\nmax_time: 0.3\n"


def _scenario(**changes) -> dict:
    d = load_scenario("open").to_dict()
    d.update(changes)
    return d


def _cli(*args) -> tuple[int, str]:
    res = CliRunner().invoke(cli, [str(a) for a in args])
    return res.exit_code, res.output


def _one_line_error(*args) -> str:
    """The error line of a command that must fail with one (after any progress lines)."""
    code, out = _cli(*args)
    lines = out.strip().splitlines()
    assert code == 2, out
    assert lines[-1].startswith("error: ") and sum(x.startswith("error: ") for x in lines) == 1, out
    assert "Traceback" not in out, out
    return lines[-1]


# --- 4. bounded reading ------------------------------------------------------------------


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.yaml"
    os.mkfifo(path)
    return path


def test_devices_fifos_and_directories_are_refused_as_scenarios_and_experiments(tmp_path, fifo):
    for path, kind in (("/dev/zero", "a character device"), (fifo, "a FIFO")):
        for command in (("run",), ("sweep", "--db", tmp_path / "r.sqlite")):
            line = _one_line_error(command[0], path, *command[1:])
            what = "scenario file" if command[0] == "run" else "experiment file"
            assert f"{path}: cannot read the {what} ({kind}, not a regular file)" in line
    assert f"{tmp_path}: cannot read the scenario file (a directory" in _one_line_error("run", tmp_path)
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: x\nscenarios: /dev/zero\nseeds: 1\n")
    with pytest.raises(InputError, match=r"exp\.yaml: scenarios\./dev/zero: .*a character device"):
        load_experiment(exp)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["exp.yaml", "pipe.yaml"]  # no database made


def test_a_file_of_a_million_values_is_refused_while_it_is_parsed(tmp_path, monkeypatch):
    path = tmp_path / "many.yaml"
    path.write_text("name: m\nobstacles:\n  - [" + "0," * 1_200_000 + "0]\n")
    assert 2_000_000 < path.stat().st_size < 3_000_000
    composed, built = [0], []
    compose = StrictLoader.compose_node

    def counting(self, parent, index):
        composed[0] += 1
        return compose(self, parent, index)

    monkeypatch.setattr(StrictLoader, "compose_node", counting)
    monkeypatch.setattr(StrictLoader, "construct_document", lambda self, node: built.append(node))
    with pytest.raises(InputError, match=rf"many\.yaml: more than {MAX_VALUES:,} values"):
        load_scenario(path)
    assert composed[0] == MAX_VALUES + 1 and built == []  # stopped while parsing, nothing built


def test_an_obstacle_of_many_vertices_is_refused_before_its_geometry(tmp_path, monkeypatch):
    import encircle.world.parsing as parsing

    monkeypatch.setattr(parsing, "as_convex_polygon", lambda *a: pytest.fail("the geometry was checked"))
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    big = [[float(i), 0.0] for i in range(100_000)]
    for vertices, message in (
        (square * 251, f"obstacles\\[0\\]: 1,004 vertices, more than {MAX_OBSTACLE_VERTICES:,}"),
        (big, f"more than {MAX_VALUES:,} values"),
    ):
        path = tmp_path / "poly.json"
        path.write_text(json.dumps(_scenario(obstacles=[vertices])))
        with pytest.raises(InputError, match=message):
            load_scenario(path)


def test_special_and_damaged_trajectories_and_databases_are_one_line(tmp_path, fifo):
    out = tmp_path / "x.gif"
    for path, kind in (("/dev/zero", "a character device"), (fifo, "a FIFO")):
        assert f"{path}: cannot read the trajectory file ({kind}" in _one_line_error("animate", path, out)
        line = _one_line_error("report", path, "--out", tmp_path / "report")
        assert f"{path}: cannot read the results database ({kind}" in line
    exp = tmp_path / "exp.yaml"
    exp.write_text(EXPERIMENT)
    text = tmp_path / "notes.sqlite"
    text.write_text("not a database\n" * 20)
    foreign = tmp_path / "other.sqlite"
    conn = sqlite3.connect(foreign)
    conn.execute("CREATE TABLE notes (body TEXT)")
    conn.commit()
    conn.close()
    truncated = tmp_path / "cut.sqlite"
    truncated.write_bytes(foreign.read_bytes()[:3000])
    before = {p: p.read_bytes() for p in (text, foreign, truncated)}
    for db, message in (
        (fifo, "is not a regular file; the results database replaces the file at its path"),
        (text, "not a results database (not an SQLite file)"),
        (foreign, "not a results database (no trials table)"),
        (truncated, "damaged results database (its size, 3,000 bytes, is not a whole number of 4,096-byte pages)"),
    ):
        assert f"{db}: {message}" in _one_line_error("sweep", exp, "--db", db, "-q")
    assert {p: p.read_bytes() for p in before} == before  # a sweep wrote nothing into them


def test_policy_metadata_is_read_bounded_and_its_numbers_checked(tmp_path):
    from encircle.learned import read_metadata

    model = tmp_path / "evader.zip"
    meta = model.with_suffix(".json")
    for text, message in (
        ('{"a": ' + "[" * 10_000 + "]" * 10_000 + "}", "nested more than 64 levels deep"),
        (f'{{"encircle_policy": 1, "observation_size": {HUGE}, "env": {{}}}}', "observation_size: out of range"),
        ("\xff", "cannot read the policy metadata"),
    ):
        meta.write_bytes(text.encode("latin-1"))
        with pytest.raises(InputError, match=message):
            read_metadata(model)


# --- 5. one number path ------------------------------------------------------------------


def test_number_reads_integers_past_float_and_64_bit_range_as_errors():
    assert number(MAX_INTEGER, "seed", integer=True) == MAX_INTEGER
    for value in (10**400, -(10**400), MAX_INTEGER + 1):
        for integer in (False, True):
            with pytest.raises(InputError, match=r"^dt: out of range"):
                number(value, "dt", integer=integer)
    with pytest.raises(InputError, match=r"x: out of range \(at most 1e\+09 in absolute value\), got -1e\+300"):
        number(-1e300, "x", within=1e9)


@pytest.mark.parametrize(
    "key", ["dt", "max_time", "capture_radius", "pursuers.radius", "pursuers.max_speed", "evader.max_speed"]
)
def test_integer_literals_past_float_range_in_a_scenario_are_one_line(tmp_path, key):
    d = _scenario()
    *parents, last = key.split(".")
    target = d
    for p in parents:
        target = target[p]
    target[last] = "HUGE"
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(d).replace("HUGE", HUGE))
    line = _one_line_error("run", path)
    assert line == f"error: s.yaml: {key}: out of range (an integer of 1,329 bits, past 64)"


@pytest.mark.parametrize("suffix", [".yaml", ".json", ".toml"])
def test_integer_literals_of_thousands_of_digits_are_one_line(tmp_path, suffix):
    digits = "1" * 5000  # past what Python converts from text
    path = tmp_path / f"s{suffix}"
    path.write_text({".yaml": f"dt: {digits}\n", ".json": f'{{"dt": {digits}}}', ".toml": f"dt = {digits}\n"}[suffix])
    assert _one_line_error("run", path) == f"error: {path}: an integer literal of more than 4,300 digits"
    assert _one_line_error("run", "open", "--param", f"shrink_gain={digits}") == (
        "error: --param shrink_gain: an integer literal of more than 4,300 digits"
    )


@pytest.mark.parametrize("seeds", [f"[{HUGE}]", f"{{from: 0, to: {HUGE}}}", f"[{2**63}]", f"[1, {HUGE}]"])
def test_seeds_past_64_bits_are_refused_before_anything_is_stored(tmp_path, seeds):
    path = tmp_path / "exp.yaml"
    path.write_text(f"name: x\nscenarios: open\nseeds: {seeds}\nmax_time: 0.3\n")
    line = _one_line_error("sweep", path, "--db", tmp_path / "r.sqlite")
    assert line.startswith("error: exp.yaml: seeds") and "out of range" in line
    assert not (tmp_path / "r.sqlite").exists()


def test_deep_command_line_values_are_one_line():
    deep = "[" * 5000 + "]" * 5000
    assert _one_line_error("run", "open", "--param", f"obstacles={deep}") == (
        "error: --param obstacles: nested more than 64 levels deep"
    )
    line = _one_line_error("run", "open", "--uncertainty", f"delay={deep}")
    assert line == "error: --uncertainty delay: nested more than 64 levels deep"


def test_sweep_options_and_schedulers_are_checked_by_name(tmp_path):
    exp = tmp_path / "exp.yaml"
    exp.write_text(EXPERIMENT)
    db = tmp_path / "r.sqlite"
    assert _one_line_error("sweep", exp, "--db", db, "--connect-timeout", "1e308") == (
        "error: --connect-timeout: must be at most 3600, got 1e+308"
    )
    assert "scheduler '': not a scheduler address" in _one_line_error("sweep", exp, "--db", db, "--scheduler", "")
    assert _one_line_error("sweep", exp, "--db", db, "--jobs", "100000", "-q") == (
        "error: jobs: expected an integer from 1 to 1024, got 100000"
    )
    assert _one_line_error("compare", "open", "--seeds", "0:2", "--jobs", "100000") == (
        "error: --jobs: expected an integer from 1 to 1024, got 100000"
    )
    assert not db.exists()


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    exp = tmp_path / "exp.yaml"
    exp.write_text(EXPERIMENT)
    db = tmp_path / "r.sqlite"
    line = _one_line_error(
        "sweep", exp, "--db", db, "--scheduler", f"tcp://127.0.0.1:{port}", "--insecure", "--connect-timeout", "1", "-q"
    )
    assert line.startswith(f"error: scheduler tcp://127.0.0.1:{port}: cannot connect (")
    assert not db.exists()


# --- silent answers ------------------------------------------------------------------------


def test_a_delay_as_long_as_the_trial_is_refused():
    line = _one_line_error("run", "open", "--max-time", "3", "--uncertainty", "delay=1000000000")
    assert line == (
        "error: uncertainty.delay: 1,000,000,000 steps is not shorter than the trial (30 steps); "
        "every observation would be the start positions"
    )
    code, out = _cli("run", "open", "--max-time", "3", "--uncertainty", "delay=29", "--json")
    assert code == 0, out


@pytest.mark.parametrize(("option", "side"), [("--evader", "evader"), ("--pursuers", "pursuer")])
def test_an_empty_strategy_name_is_refused_by_name(option, side):
    assert _one_line_error("run", "open", option, "") == (
        f"error: {option}: expected the {side} strategy's name, got ''"
    )
    line = _one_line_error("run", "open", option, "  ")
    assert line.startswith(f"error: {option}: expected the {side} strategy's name")


def test_vertices_out_of_range_are_named_without_a_numpy_warning(tmp_path):
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump(_scenario(obstacles=[[[1e300, 1e300], [-1e300, 1e300], [0.0, -1e300]]])))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match=r"far\.yaml: obstacles\[0\]\[0\]\[0\]: out of range \(at most 1e\+09"):
            load_scenario(path)


# --- 7. a full disk leaves nothing -----------------------------------------------------------


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    from encircle.experiments.spec import experiment_from_dict
    from encircle.experiments.sweep import run_sweep

    path = tmp_path_factory.mktemp("db") / "results.sqlite"
    grid = {"name": "grid", "scenarios": {"fig5": {"obstacles": [0, 2]}}, "seeds": 2, "max_time": 0.3}
    run_sweep(experiment_from_dict(grid), path)
    return path


def _full_on(calls: int, real):
    """``real`` that raises ENOSPC from its ``calls``-th call on."""
    seen = [0]

    def wrapped(*args, **kwargs):
        seen[0] += 1
        if seen[0] >= calls:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(*args, **kwargs)

    return wrapped


@pytest.mark.parametrize("existing", [False, True])
def test_a_full_disk_during_a_report_leaves_no_part_of_it(tmp_path, monkeypatch, results, existing):
    import encircle.outputs as outputs

    out = tmp_path / "report"
    if existing:
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    monkeypatch.setattr(outputs, "_fsync", _full_on(2, outputs._fsync))  # the first figure is written whole
    line = _one_line_error("report", results, "--out", out)
    assert line.startswith("error: no space left writing ")
    assert sorted(p.name for p in tmp_path.iterdir()) == (["report"] if existing else [])
    if existing:
        assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    monkeypatch.undo()
    code, output = _cli("report", results, "--out", out)
    assert code == 0, output
    assert _cli("report", results, "--out", tmp_path / "clean")[0] == 0
    whole = sorted(p.name for p in (tmp_path / "clean").iterdir())
    assert {"fig5.png", "report.md", "report.json"} <= set(whole)  # the full disk struck at the second file
    assert sorted(p.name for p in out.iterdir()) == sorted(whole + (["notes.txt"] if existing else []))


def test_a_full_disk_while_a_sweep_creates_its_database_leaves_no_file(tmp_path, monkeypatch):
    from encircle.experiments.store import ResultStore

    def full(self):
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(ResultStore, "_create", full)
    exp = tmp_path / "exp.yaml"
    exp.write_text(EXPERIMENT)
    line = _one_line_error("sweep", exp, "--db", tmp_path / "r.sqlite", "-q")
    assert line.startswith(f"error: no space left writing {tmp_path / 'r.sqlite'}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["exp.yaml"]
