"""The README's test command on a bare machine.

pytest runs in a subprocess with PATH pointed at an empty directory, so chromium,
ffmpeg and ffprobe are all missing (the subprocess is started by the interpreter's full
path). Without ``CI`` the tests that need them skip with a reason
that says what to install, while the MP4 test still runs through the ffmpeg of the
imageio-ffmpeg wheel (frames counted with it too); with ``CI=true`` the missing programs
are failures. One test of each kind is selected, to keep it fast.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SELECTED = [
    "tests/test_viz_replay.py::test_other_scenes_replay_without_errors[open-2]",  # chromium
    "tests/test_viz_animate.py::test_mp4_through_debian_ffmpeg_when_it_is_on_path",  # ffmpeg, ffprobe
    "tests/test_viz_animate.py::test_mp4_has_one_frame_per_sample_and_the_renderer_size",  # bundled ffmpeg
]
CHROMIUM_REASON = "needs chromium: apt-get install chromium (Debian) — the replay tests drive a real browser"
FFMPEG_REASON = "needs ffmpeg: apt-get install ffmpeg (Debian)"


def _pytest_on_a_bare_machine(tmp_path: Path, ci: str | None) -> tuple[int, str]:
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "PYTEST_ADDOPTS")}
    env["PATH"] = str(empty)
    if ci is not None:
        env["CI"] = ci
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rsfE", "-p", "no:cacheprovider", *SELECTED],
        check=False, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    return out.returncode, out.stdout + out.stderr


def _counts(output: str) -> dict[str, int]:
    summary = output.strip().splitlines()[-1]
    return {word: int(n) for n, word in re.findall(r"(\d+) (passed|skipped|failed|errors?)", summary)}


@pytest.mark.parametrize("ci", [None, "true"], ids=["without-CI", "CI=true"])
def test_missing_programs_skip_with_a_reason_or_fail_in_ci(tmp_path, ci):
    code, output = _pytest_on_a_bare_machine(tmp_path, ci)
    assert CHROMIUM_REASON in output, output
    assert FFMPEG_REASON in output, output
    if ci is None:
        assert code == 0, output
        assert _counts(output) == {"passed": 1, "skipped": 2}, output
        assert re.search(r"SKIPPED \[\d+\] .*" + re.escape(CHROMIUM_REASON), output), output
    else:
        # The browser is a module fixture, so its test errors in set-up; the ffmpeg test fails.
        assert code == 1, output
        assert _counts(output) == {"passed": 1, "failed": 1, "error": 1}, output
        assert "CI is set, so a missing program is a failure" in output
        assert "SKIPPED" not in output
