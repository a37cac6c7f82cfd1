"""Outputs are checked before any work and written whole or not at all; a full disk and
damaged inputs are one-line errors; the read-only store changes nothing on disk."""

import errno
import io
import sqlite3
import zipfile

import numpy as np
import pytest
from click.testing import CliRunner

from encircle import load_trajectory, simulate
from encircle.cli import cli
from encircle.errors import InputError
from encircle.experiments.spec import experiment_from_dict
from encircle.experiments.store import ResultStore
from encircle.experiments.sweep import run_sweep
from encircle.outputs import atomic_write, check_output, check_output_dir, output_dir, write_text
from encircle.sim.trajectory import MAX_NPZ_BYTES

EXPERIMENT = {"name": "tiny", "scenarios": "open", "seeds": 2, "max_time": 0.5}


def _full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.fixture(scope="module")
def run_npz(tmp_path_factory):
    path = tmp_path_factory.mktemp("run") / "run.npz"
    simulate("open", seed=1, max_time=0.5).trajectory.save(path)
    return path


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("db") / "results.sqlite"
    run_sweep(experiment_from_dict(EXPERIMENT), path)
    return path


def _listing(directory):
    return sorted(p.name for p in directory.iterdir())


# --- the helper ----------------------------------------------------------------------------


def test_atomic_write_replaces_whole_or_leaves_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_write(target) as tmp:
        tmp.write_text("half")
        assert tmp.parent == tmp_path and tmp.suffix == ".txt" and tmp.name.startswith(".out.txt.")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old" and _listing(tmp_path) == ["out.txt"]
    write_text(target, "new")
    assert target.read_text() == "new" and _listing(tmp_path) == ["out.txt"]


def test_a_full_disk_is_one_line_naming_the_file_and_leaves_nothing(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(InputError, match=r"^no space left writing .*out\.txt; free some space and rerun$"):
        with atomic_write(target) as tmp:
            tmp.write_text("x")
            _full()
    assert _listing(tmp_path) == []


@pytest.mark.parametrize(
    "name, suffixes, message",
    [
        ("nodir/run.npz", (".npz",), "no such directory 'nodir'"),
        ("run.dat", (".npz",), r"format must be one of \.npz, got '\.dat'"),
        ("run", (".npz",), "got 'no extension'"),
        (".", None, "not a file name"),
        ("sub", None, "is a directory"),
        ("file.txt/run.npz", (".npz",), "Not a directory"),
    ],
)
def test_check_output_refuses_before_anything_is_written(tmp_path, monkeypatch, name, suffixes, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "file.txt").write_text("x")
    before = _listing(tmp_path)
    with pytest.raises(InputError, match=message):
        check_output(name, suffixes)
    assert _listing(tmp_path) == before


def test_check_output_refuses_special_files_and_read_only_directories(tmp_path):
    with pytest.raises(InputError, match="not a regular file"):
        check_output("/dev/null")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    import os

    if os.access(locked, os.W_OK):  # root writes anywhere
        pytest.skip("this user can write into a read-only directory")
    with pytest.raises(InputError, match="is not writable"):
        check_output(locked / "run.npz")


def test_output_dir_removes_what_it_created_on_failure(tmp_path):
    target = tmp_path / "a" / "b"
    check_output_dir(target)
    with pytest.raises(RuntimeError), output_dir(target):
        assert target.is_dir()
        raise RuntimeError
    assert _listing(tmp_path) == []
    (tmp_path / "plain").write_text("x")
    with pytest.raises(InputError, match="not a directory"):
        check_output_dir(tmp_path / "plain")


# --- the writers -----------------------------------------------------------------------------


def test_save_refuses_another_extension_and_writes_exactly_the_name(tmp_path):
    traj = load_trajectory_fixture()
    with pytest.raises(InputError, match=r"run\.dat: trajectory format must be one of \.npz"):
        traj.save(tmp_path / "run.dat")
    traj.save(tmp_path / "run.npz")
    assert _listing(tmp_path) == ["run.npz"]
    assert load_trajectory(tmp_path / "run.npz").steps == traj.steps


def load_trajectory_fixture():
    return simulate("open", seed=2, max_time=0.3).trajectory


def test_run_checks_every_output_before_the_simulation(tmp_path, monkeypatch):
    import encircle.sim as sim

    monkeypatch.setattr(sim, "simulate", lambda *a, **k: pytest.fail("the simulation ran"))
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    for args, message in [
        (["--save", "nodir/run.npz"], "nodir/run.npz: no such directory"),
        (["--save", "run.dat"], r"run\.dat: trajectory format must be one of \.npz"),
        (["--plot", "fig.txt"], r"fig\.txt: figure format must be one of \.png"),
        (["--html", "page.png"], r"page\.png: replay page format must be one of \.html"),
        (["--animate", "a.avi"], "animation format must be one of"),
        (["--save", "a.npz", "--html", "x/a.html"], "x/a.html: no such directory"),
    ]:
        res = runner.invoke(cli, ["run", "open", *args])
        assert res.exit_code == 2, res.output
        assert res.output.count("\n") == 1 and res.output.startswith("error: ")
        assert __import__("re").search(message, res.output), res.output
    assert _listing(tmp_path) == []


def test_a_full_disk_while_saving_a_run_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(np, "savez_compressed", _full)
    res = CliRunner().invoke(cli, ["run", "open", "--max-time", "0.3", "--save", str(tmp_path / "run.npz")])
    assert res.exit_code == 2
    assert res.output.strip().endswith("run.npz; free some space and rerun")
    assert "no space left writing" in res.output and _listing(tmp_path) == []


def test_a_full_disk_during_a_sweep_says_the_database_is_consistent(tmp_path, monkeypatch):
    def full(self, *a, **k):
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(ResultStore, "record", full)
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: tiny\nscenarios: open\nseeds: 1\nmax_time: 0.3\n")
    res = CliRunner().invoke(cli, ["sweep", str(exp), "--db", str(tmp_path / "r.sqlite"), "-q"])
    assert res.exit_code == 2
    last = res.output.strip().splitlines()[-1]
    assert last == f"error: no space left writing {tmp_path / 'r.sqlite'}; the database is consistent, rerun to resume"


def test_a_failed_sweep_leaves_no_new_database(tmp_path, monkeypatch):
    import encircle.experiments.sweep as sweep

    def unreachable(*a, **k):
        raise InputError("scheduler tcp://127.0.0.1:9: cannot connect")
        yield

    monkeypatch.setattr(sweep, "iter_dask", unreachable)
    exp = experiment_from_dict(EXPERIMENT)
    with pytest.raises(InputError, match="cannot connect"):
        run_sweep(exp, tmp_path / "new.sqlite", scheduler="tcp://127.0.0.1:9")
    assert _listing(tmp_path) == []


# --- damaged inputs --------------------------------------------------------------------------


def _forge_member_size(src, dst, size):
    """A copy of npz ``src`` whose zip directory declares ``size`` bytes for t.npy."""
    data = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as zf:
        info = zf.getinfo("t.npy")
    at = data.find(b"PK\x01\x02")  # the first central directory entry is t.npy
    assert data[at + 46 : at + 46 + len(info.filename)] == info.filename.encode()
    data[at + 24 : at + 28] = (0xFFFFFFFF).to_bytes(4, "little")  # ask for the zip64 extra field
    # The zip64 extra field of the entry holds the real 64-bit sizes: overwrite them.
    extra_at = at + 46 + len(info.filename)
    extra = data[extra_at : extra_at + int.from_bytes(data[at + 30 : at + 32], "little")]
    if extra[:2] == b"\x01\x00":
        data[extra_at + 4 : extra_at + 12] = size.to_bytes(8, "little")
    else:  # no zip64 field: the 32-bit size is all there is
        data[at + 24 : at + 28] = min(size, 0xFFFFFFFE).to_bytes(4, "little")
    dst.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", ["truncated", "bit-flipped", "empty", "huge-member", "huge-header", "shape"])
def test_damaged_trajectories_are_one_line_errors(tmp_path, run_npz, damage):
    path = tmp_path / "bad.npz"
    raw = run_npz.read_bytes()
    if damage == "truncated":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "bit-flipped":
        flipped = bytearray(raw)
        flipped[len(raw) // 3] ^= 0x10
        path.write_bytes(bytes(flipped))
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "huge-member":
        _forge_member_size(run_npz, path, 28 * 2**30)
    elif damage == "huge-header":  # t.npy's header declares 10**10 samples, its data is 6
        header = {"descr": "<f8", "fortran_order": False, "shape": (10**10,)}
        npy = io.BytesIO()
        np.lib.format.write_array_header_1_0(npy, header)
        with zipfile.ZipFile(run_npz) as src, zipfile.ZipFile(path, "w") as dst:
            for name in src.namelist():
                dst.writestr(name, npy.getvalue() + bytes(48) if name == "t.npy" else src.read(name))
    else:
        with np.load(run_npz) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["pursuers"] = arrays["pursuers"][:, :, :1]
        np.savez(path, **arrays)
    for command in (["replay", str(path), "--html", str(tmp_path / "r.html")],
                    ["animate", str(path), str(tmp_path / "a.gif")]):
        res = CliRunner().invoke(cli, command)
        assert res.exit_code == 2, res.output
        assert res.output.startswith(f"error: {path}: ") and res.output.count("\n") == 1, res.output
    assert _listing(tmp_path) == ["bad.npz"]
    expected = {"huge-member": f"more than the limit of {MAX_NPZ_BYTES:,}",
                "huge-header": "more data than it holds", "shape": "array 'pursuers' has shape"}
    assert expected.get(damage, "trajectory file") in res.output


@pytest.mark.parametrize("damage", ["truncated", "text", "no-tables", "bad-column", "bad-value", "zeroed-page"])
def test_damaged_databases_are_one_line_errors_and_create_nothing(tmp_path, db, damage):
    path = tmp_path / "bad.sqlite"
    raw = db.read_bytes()
    if damage == "truncated":
        path.write_bytes(raw[: len(raw) // 3])
    elif damage == "text":
        path.write_text("not a database\n" * 50)
    elif damage == "zeroed-page":
        path.write_bytes(raw[:4096] + bytes(4096) + raw[8192:])
    else:
        path.write_bytes(raw)
        conn = sqlite3.connect(path)
        if damage == "no-tables":
            conn.execute("DROP TABLE trials")
        elif damage == "bad-column":
            conn.execute("ALTER TABLE trials DROP COLUMN captured")
        else:
            conn.execute("UPDATE trials SET seed = 'many'")
        conn.commit()
        conn.close()
    for command in (["report", str(path), "--out", str(tmp_path / "report")],
                    ["export", str(path), "--parquet", str(tmp_path / "parquet")]):
        res = CliRunner().invoke(cli, command)
        assert res.exit_code == 2, res.output
        assert res.output.startswith(f"error: {path}: ") and res.output.count("\n") == 1, res.output
    assert _listing(tmp_path) == ["bad.sqlite"]


def test_the_read_only_store_creates_and_deletes_nothing(tmp_path, db):
    import shutil

    copy = tmp_path / "copy.sqlite"
    shutil.copy(db, copy)
    with ResultStore(copy, readonly=True) as store:
        assert len(store.rows()) == 2
    assert _listing(tmp_path) == ["copy.sqlite"]
    # A stale -wal (a writer killed) is read, and left as it was.
    live = sqlite3.connect(tmp_path / "live.sqlite", isolation_level=None)
    live.execute("PRAGMA journal_mode = WAL")
    live.execute("PRAGMA wal_autocheckpoint = 0")
    for name, value in (("trials", "a"), ("experiments", "b")):
        live.execute(f"CREATE TABLE {name}_raw (x)")
        live.execute(f"INSERT INTO {name}_raw VALUES (?)", (value,))
    src = tmp_path / "src"
    src.mkdir()
    with ResultStore(src / "db.sqlite") as store:
        store.conn.execute("PRAGMA wal_autocheckpoint = 0")
        shutil.copy(src / "db.sqlite", tmp_path / "stale.sqlite")
        store.conn.execute("INSERT INTO trials (key, status, scenario, pursuers, evader, seed) "
                           "VALUES ('k', 'failed', 'open', 'oa-ecbvc', 'voronoi-centroid', 0)")
        shutil.copy(src / "db.sqlite-wal", tmp_path / "stale.sqlite-wal")
    live.close()
    wal = (tmp_path / "stale.sqlite-wal").read_bytes()
    with ResultStore(tmp_path / "stale.sqlite", readonly=True) as store:
        assert [r["key"] for r in store.rows(status=None)] == ["k"]
    assert (tmp_path / "stale.sqlite-wal").read_bytes() == wal
