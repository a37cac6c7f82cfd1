"""The bounded reader: only regular files, a size cap before reading, zip members checked
before they inflate."""

from __future__ import annotations

import io
import os
import zipfile

import pytest

from encircle.errors import InputError
from encircle.reading import check_regular, open_zip, read_bytes, read_member, read_text


def test_reads_a_regular_file(tmp_path):
    p = tmp_path / "a.yaml"
    p.write_text("dt: 0.1\n", encoding="utf-8")
    assert read_text(p, what="scenario file", max_bytes=100) == "dt: 0.1\n"
    assert read_bytes(p, what="scenario file", max_bytes=8) == b"dt: 0.1\n"


@pytest.mark.parametrize(
    ("make", "reason"),
    [
        (lambda p: p.mkdir(), "a directory"),
        (lambda p: os.mkfifo(p), "a FIFO"),
        (None, "a character device"),
        (lambda p: None, "no such file"),
    ],
)
def test_refuses_what_is_no_regular_file_by_name(tmp_path, make, reason):
    if make is None:
        p = "/dev/zero"
    else:
        p = tmp_path / "x"
        make(p)
    with pytest.raises(InputError, match=rf"^{p}: cannot read the scenario file \({reason}"):
        read_bytes(p, what="scenario file", max_bytes=1 << 20)


def test_a_file_past_the_cap_is_refused_before_reading(tmp_path, monkeypatch):
    p = tmp_path / "big.yaml"
    p.write_bytes(b"x" * 1001)
    reads = []
    monkeypatch.setattr(os, "read", lambda *a: reads.append(a) or b"")
    with pytest.raises(InputError, match=r"big.yaml: the scenario file holds 1,001 bytes, more than the limit of 1,0"):
        read_bytes(p, what="scenario file", max_bytes=1000)
    assert reads == []
    with pytest.raises(InputError, match="1,001 bytes"):
        check_regular(p, what="scenario file", max_bytes=1000)


def test_a_file_reporting_a_wrong_size_is_read_at_most_to_the_cap(tmp_path, monkeypatch):
    p = tmp_path / "grows.yaml"
    p.write_bytes(b"")
    asked = []

    def endless(fd, n):
        asked.append(n)
        return b"y" * n

    monkeypatch.setattr(os, "read", endless)
    with pytest.raises(InputError, match="more than the limit of 10 bytes"):
        read_bytes(p, what="scenario file", max_bytes=10)
    assert sum(asked) == 11


def test_text_that_is_no_utf8_names_the_byte(tmp_path):
    p = tmp_path / "bin.yaml"
    p.write_bytes(b"ab\xff")
    with pytest.raises(InputError, match=r"bin.yaml: cannot read the scenario file \(not UTF-8 text: byte 2,"):
        read_text(p, what="scenario file", max_bytes=100)


def _zip(tmp_path, members):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in members.items():
            z.writestr(name, data)
    p = tmp_path / "a.zip"
    p.write_bytes(buf.getvalue())
    return p


def test_zip_members_are_checked_before_they_inflate(tmp_path):
    p = _zip(tmp_path, {"data": b"0" * 100_000, "weights": b"1" * 10})
    assert p.stat().st_size < 2000
    limits = {"what": "model file", "max_bytes": 1 << 20, "max_members": 4}
    with pytest.raises(InputError, match=r"a.zip: the model file's members declare 100,010 bytes decompressed, more"):
        open_zip(p, max_inflated=50_000, **limits)
    with pytest.raises(InputError, match="holds 2 members, more than the limit of 1"):
        open_zip(p, what="model file", max_bytes=1 << 20, max_members=1, max_inflated=1 << 20)
    with open_zip(p, max_inflated=1 << 20, **limits) as z:
        assert read_member(z, "weights", where=p, max_bytes=10) == b"1" * 10
        with pytest.raises(InputError, match="member 'data' declares 100,000 bytes, more than the limit of 1,000"):
            read_member(z, "data", where=p, max_bytes=1000)
        with pytest.raises(InputError, match=r"no member 'policy\.pth'"):
            read_member(z, "policy.pth", where=p, max_bytes=1000)


def test_a_damaged_zip_is_one_line(tmp_path):
    p = tmp_path / "bad.zip"
    p.write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(InputError, match=r"bad\.zip: the model file is not a readable zip archive"):
        open_zip(p, what="model file", max_bytes=1000, max_members=4, max_inflated=1000)
