"""System programs the tests drive, and what happens when one is missing.

A test that needs chromium, ffmpeg or ffprobe asks :func:`require_program` for it (a
Python module of an optional extra, such as stable_baselines3: :func:`require_module`). On
a machine without the program the test is skipped, and the reason says what to
install; with the environment variable ``CI`` set (``.ci/run`` sets ``CI=true`` and
installs them) a missing program fails the test with the same text, so CI keeps
testing the real browser and the real MP4 path.

The programs are looked up on ``PATH`` (``shutil.which``), as the library itself
looks up ffmpeg: an empty ``PATH`` is a bare machine.
"""

from __future__ import annotations

import os
import shutil

import pytest

__all__ = ["INSTALL", "in_ci", "require_module", "require_program"]

#: How to get each program, as the skip reason tells it.
INSTALL = {
    "chromium": "apt-get install chromium (Debian)",
    "ffmpeg": "apt-get install ffmpeg (Debian)",
    "ffprobe": "apt-get install ffmpeg (Debian; ffprobe comes with it)",
    "stable_baselines3": 'pip install -e ".[train]" (after pip install torch==2.13.0 for a CPU build)',
    "torch": 'pip install torch==2.13.0, then pip install -e ".[train]"',
    "cyclonedds": 'pip install -e ".[ros]"',
}


def in_ci() -> bool:
    """True when ``CI`` is set to anything but an empty string, 0, false or no."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def require_program(name: str, why: str) -> str:
    """The path of system program ``name``; if it is not on PATH, skip the calling
    test (or fail it when :func:`in_ci`) with "needs NAME: HOW TO INSTALL — WHY"."""
    path = shutil.which(name)
    if path is not None:
        return path
    message = f"needs {name}: {INSTALL.get(name, 'install it')} — {why}"
    if in_ci():
        pytest.fail(f"{message} (CI is set, so a missing program is a failure)", pytrace=False)
    pytest.skip(message)


def require_module(name: str, why: str):
    """Python module ``name`` (an optional extra's), imported; if it is not installed,
    skip the calling test (or fail it when :func:`in_ci`) as :func:`require_program` does."""
    import importlib

    try:
        return importlib.import_module(name)
    except ImportError:
        pass
    message = f"needs {name}: {INSTALL.get(name, 'pip install it')} — {why}"
    if in_ci():
        pytest.fail(f"{message} (CI is set, so a missing module is a failure)", pytrace=False)
    pytest.skip(message, allow_module_level=True)  # also at a test module's top, before its imports
