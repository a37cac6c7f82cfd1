"""The one bounded reader every file of the user goes through.

A file named on the command line or inside another file may be anything: a FIFO that
never ends, ``/dev/zero``, a directory, a 50 GB log, a zip archive whose member
inflates to gigabytes. Every read here

- accepts only a regular file, checked with ``os.stat`` before opening and again with
  ``os.fstat`` on the opened descriptor (opened with ``O_NONBLOCK``, so a FIFO swapped in
  between cannot block the open);
- checks the size against the caller's cap before reading, and reads at most
  ``max_bytes + 1`` bytes whatever the size said (a file growing meanwhile, a ``/proc``
  file reporting 0);
- raises :class:`encircle.errors.InputError` naming the path and the reason.

- :func:`read_bytes`, :func:`read_text`: a whole file, capped.
- :func:`check_regular`: the checks alone, for a file another library opens (SQLite).
- :func:`open_regular`: the file opened after the checks, for a reader that streams.
- :func:`open_zip`: a zip archive read through :func:`read_bytes`, its members' count
  and declared sizes checked before anything is decompressed; :func:`read_member`
  reads one member, capped again while inflating.
"""

from __future__ import annotations

import io
import os
import stat
import zipfile
import zlib
from pathlib import Path

from .errors import InputError

__all__ = ["check_regular", "open_regular", "open_zip", "read_bytes", "read_member", "read_text"]

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


#: zipfile's and zlib's ways of saying an archive is damaged.
_DAMAGED = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, ValueError, EOFError, NotImplementedError, OSError,
            RuntimeError)


def _kind(mode: int) -> str | None:
    """Why a file of ``mode`` is not read (None: a regular file)."""
    if stat.S_ISREG(mode):
        return None
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _refuse(path: str | Path, what: str, reason: str) -> InputError:
    return InputError(f"{path}: cannot read the {what} ({reason})")


def _check_size(path: str | Path, what: str, size: int, max_bytes: int) -> None:
    if size > max_bytes:
        raise InputError(f"{path}: the {what} holds {size:,} bytes, more than the limit of {max_bytes:,}")


def check_regular(path: str | Path, *, what: str, max_bytes: int) -> os.stat_result:
    """``os.stat(path)`` if ``path`` is a regular file of at most ``max_bytes`` bytes;
    else an InputError naming it and ``what`` it was to be ("scenario file")."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise _refuse(path, what, "no such file") from None
    except OSError as e:
        raise _refuse(path, what, e.strerror or type(e).__name__) from None
    kind = _kind(st.st_mode)
    if kind is not None:
        raise _refuse(path, what, f"{kind}, not a regular file")
    _check_size(path, what, st.st_size, max_bytes)
    return st


def open_regular(path: str | Path, *, what: str, max_bytes: int) -> io.BufferedReader:
    """The regular file ``path`` of at most ``max_bytes`` bytes opened for reading
    (binary): checked with ``os.stat``, opened with ``O_NONBLOCK`` and checked again with
    ``os.fstat`` on the descriptor; an InputError naming it otherwise (as :func:`read_bytes`)."""
    check_regular(path, what=what, max_bytes=max_bytes)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise _refuse(path, what, e.strerror or type(e).__name__) from None
    try:
        st = os.fstat(fd)
        kind = _kind(st.st_mode)
        if kind is not None:  # replaced between the stat and the open
            raise _refuse(path, what, f"{kind}, not a regular file")
        _check_size(path, what, st.st_size, max_bytes)
    except BaseException:
        os.close(fd)
        raise
    return open(fd, "rb")


def read_bytes(path: str | Path, *, what: str, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` of them.

    Parameters
    ----------
    path : the file.
    what : what the file is to be, for messages ("scenario file", "experiment file").
    max_bytes : the largest size read [bytes]; a larger file is refused before reading.

    Raises
    ------
    InputError
        Naming ``path``: no such file, not a regular file (a FIFO, a device, a
        directory), too large, or unreadable.
    """
    with open_regular(path, what=what, max_bytes=max_bytes) as f:
        fd = f.fileno()
        chunks, left = [], max_bytes + 1
        try:
            while left > 0:
                chunk = os.read(fd, min(left, 1 << 20))
                if not chunk:
                    break
                chunks.append(chunk)
                left -= len(chunk)
        except OSError as e:
            raise _refuse(path, what, e.strerror or type(e).__name__) from None
    data = b"".join(chunks)
    if len(data) > max_bytes:
        raise InputError(f"{path}: the {what} holds more than the limit of {max_bytes:,} bytes")
    return data


def read_text(path: str | Path, *, what: str, max_bytes: int) -> str:
    """:func:`read_bytes` decoded as UTF-8; text that is no UTF-8 is an InputError
    naming the path and the byte offset."""
    data = read_bytes(path, what=what, max_bytes=max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise _refuse(path, what, f"not UTF-8 text: byte {e.start:,}, {e.reason}") from None


class _OwnedZip(zipfile.ZipFile):
    """A ZipFile that closes the file it was given when it closes."""

    def __init__(self, f: io.BufferedReader):
        self._owned = f
        super().__init__(f)

    def close(self) -> None:
        try:
            super().close()
        finally:
            self._owned.close()


def open_zip(
    path: str | Path, *, what: str, max_bytes: int, max_members: int, max_inflated: int
) -> zipfile.ZipFile:
    """The zip archive ``path`` (a regular file of at most ``max_bytes``, opened by
    :func:`open_regular`), its members checked before any is decompressed: at most
    ``max_members`` of them, declaring at most ``max_inflated`` bytes decompressed in
    all. A member's declared size is also the most :func:`read_member` inflates.

    Raises
    ------
    InputError
        Naming ``path``: unreadable (as :func:`read_bytes`), not a zip archive, too
        many members or too many bytes declared.
    """
    f = open_regular(path, what=what, max_bytes=max_bytes)
    try:
        archive: zipfile.ZipFile = _OwnedZip(f)
        infos = archive.infolist()
    except _DAMAGED as e:
        f.close()
        raise InputError(f"{path}: the {what} is not a readable zip archive ({e})") from None
    except BaseException:
        f.close()
        raise
    if len(infos) > max_members:
        archive.close()
        raise InputError(f"{path}: the {what} holds {len(infos):,} members, more than the limit of {max_members:,}")
    total = sum(i.file_size for i in infos)
    if total > max_inflated:
        archive.close()
        raise InputError(
            f"{path}: the {what}'s members declare {total:,} bytes decompressed, "
            f"more than the limit of {max_inflated:,}"
        )
    return archive


def read_member(archive: zipfile.ZipFile, name: str, *, where: str | Path, max_bytes: int) -> bytes:
    """Member ``name`` of an archive from :func:`open_zip`, at most ``max_bytes`` (and
    at most its declared size: zipfile stops there and checks the CRC); an InputError
    naming ``where`` and the member if it is missing, damaged or too large."""
    try:
        info = archive.getinfo(name)
    except KeyError:
        raise InputError(f"{where}: no member {name!r} in the archive") from None
    if info.file_size > max_bytes:
        raise InputError(
            f"{where}: member {name!r} declares {info.file_size:,} bytes, more than the limit of {max_bytes:,}"
        )
    try:
        with archive.open(info) as f:
            data = f.read(max_bytes + 1)
    except _DAMAGED as e:
        raise InputError(f"{where}: member {name!r} is damaged ({e})") from None
    if len(data) > max_bytes:
        raise InputError(f"{where}: member {name!r} inflates past the limit of {max_bytes:,} bytes")
    return data
