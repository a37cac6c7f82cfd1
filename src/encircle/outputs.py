"""Files the package writes: checked before any work, then written whole or not at all.

Every writer (``run --save/--plot/--animate/--html``, ``animate``, ``replay``,
``export``, ``report``, ``ros world --result``) goes through this module:

=========================  ==================================================================
:func:`check_output`       before any work: the extension is one the writer writes (the
                           name reported is the name written), the path is not a
                           directory nor a special file, its directory exists and is
                           writable; an :class:`~encircle.errors.InputError` otherwise
:func:`check_output_dir`   the same for a directory of outputs (``report --out``): it may
                           not exist yet, the nearest existing parent must be writable
:func:`atomic_write`       a context manager giving a temporary path in the same
                           directory (same extension); on success the file is fsync'd and
                           renamed over the final path (``os.replace``), on any failure
                           the temporary file is removed
:func:`write_text`         :func:`atomic_write` for a text file
:func:`output_dir`         creates a directory of outputs; on failure removes the
                           directories it created if they are still empty
:func:`staged_output_dir`  a set of files (``report --out``, ``export --parquet``)
                           written into a hidden staging directory and renamed into
                           place together; on failure none of them is left
:func:`write_error`        an OSError while writing as one line: "no space left writing
                           X; ..." for a full disk, else "X: cannot write (reason)"
=========================  ==================================================================

So an interruption (even ``kill -9``) leaves the old file or no file at the final path,
never part of one; it may leave a hidden ``.NAME.*.tmp.EXT`` beside it, which nothing
reads and which may be deleted.
"""

from __future__ import annotations

import errno
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from .errors import InputError

__all__ = [
    "atomic_write",
    "check_output",
    "check_output_dir",
    "output_dir",
    "staged_output_dir",
    "write_error",
    "write_text",
]

#: errno values that mean the disk (or the user's quota) is full.
_FULL = {errno.ENOSPC, errno.EDQUOT}


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_MODE = 0o666 & ~_umask()


def write_error(path: str | Path, e: OSError, resume: str = "free some space and rerun") -> InputError:
    """The one-line error for an OSError ``e`` raised while writing ``path``."""
    if e.errno in _FULL:
        return InputError(f"no space left writing {path}; {resume}")
    return InputError(f"{path}: cannot write ({e.strerror or e})")


def _writable_dir(path: Path, for_: str | Path) -> None:
    if not path.is_dir():
        raise InputError(f"{for_}: no such directory {str(path)!r}" if not path.exists()
                         else f"{for_}: {str(path)!r} is not a directory")
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"{for_}: directory {str(path)!r} is not writable")


def check_output(path: str | Path, suffixes: tuple[str, ...] | None = None, what: str = "output") -> Path:
    """``path`` as a Path if a ``what`` file can be written there, else an InputError
    naming it: the (lower-case) extension is one of ``suffixes`` (None: any), the path
    is not a directory or other non-regular file, and its directory exists and is
    writable. Nothing is created."""
    p = Path(path)
    if not str(path) or p.name in ("", ".", ".."):
        raise InputError(f"{path!r}: not a file name for the {what}")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InputError(
            f"{path}: {what} format must be one of {', '.join(suffixes)}, got {p.suffix or 'no extension'!r}"
        )
    try:
        st = p.stat()
    except FileNotFoundError:
        st = None
    except OSError as e:
        raise InputError(f"{path}: cannot write the {what} ({e.strerror or e})") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(f"{path}: is a directory, not a {what} file")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise InputError(f"{path}: is not a regular file; the {what} replaces the file at its path")
    _writable_dir(p.parent, path)
    return p


def check_output_dir(path: str | Path, what: str = "outputs") -> Path:
    """``path`` as a Path if it is a writable directory, or if it does not exist and
    its nearest existing parent is one (it will be created), else an InputError."""
    p = Path(path)
    if p.exists():
        if not p.is_dir():
            raise InputError(f"{path}: not a directory (the {what} go into a directory)")
        _writable_dir(p, path)
        return p
    parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    _writable_dir(parent, path)
    return p


@contextmanager
def output_dir(path: str | Path) -> Iterator[Path]:
    """Create directory ``path`` (and missing parents) and yield it; if the block
    raises, the directories this created are removed again when they are empty."""
    p = Path(path)
    created = []
    q = p
    while not q.exists():
        created.append(q)
        if q == q.parent:
            break
        q = q.parent
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise write_error(p, e) from None
    try:
        yield p
    except BaseException:
        for d in created:  # deepest first
            with suppress(OSError):
                d.rmdir()
        raise


@contextmanager
def staged_output_dir(path: str | Path) -> Iterator[Path]:
    """A set of files written whole or not at all: yield a hidden staging directory
    inside directory ``path`` (created as by :func:`output_dir`) for the block to write
    every file into; when the block ends they are renamed into ``path`` together
    (``os.replace``, no data copied, so a full disk cannot strike then). If the block
    raises (a full disk at the third figure), the staging directory and everything in
    it are removed, and so is ``path`` if this created it: nothing of the set is left."""
    with output_dir(path) as out:
        try:
            stage = Path(tempfile.mkdtemp(dir=out, prefix=".staging.", suffix=".tmp"))
        except OSError as e:
            raise write_error(out, e) from None
        try:
            yield stage
            for f in sorted(stage.iterdir()):
                os.replace(f, out / f.name)
            stage.rmdir()
            with suppress(OSError):
                _fsync(out, directory=True)
        except OSError as e:
            shutil.rmtree(stage, ignore_errors=True)
            raise write_error(out, e) from None
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise


def _fsync(path: str | Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_write(path: str | Path, resume: str = "free some space and rerun") -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (a hidden name, the same extension) for
    the block to write; then fsync it and rename it to ``path``. If the block raises,
    the temporary file is removed and ``path`` is untouched. An OSError while writing
    becomes :func:`write_error` (``resume`` ends its message for a full disk)."""
    final = Path(path)
    try:
        fd, name = tempfile.mkstemp(dir=final.parent, prefix=f".{final.name}.", suffix=f".tmp{final.suffix}")
    except OSError as e:
        raise write_error(final, e, resume) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, _MODE)
        _fsync(tmp)
        os.replace(tmp, final)
        with suppress(OSError):  # not every file system syncs a directory
            _fsync(final.parent, directory=True)
    except OSError as e:
        with suppress(OSError):
            tmp.unlink()
        raise write_error(final, e, resume) from None
    except BaseException:
        with suppress(OSError):
            tmp.unlink()
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_write`); returns the path."""
    with atomic_write(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)
