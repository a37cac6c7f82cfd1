"""Start-up time of the command line: ``encircle --help``, the listings and shell completion.

    python benchmarks/cli_start.py [--runs 7]

Each command is started ``--runs`` times as its own process (after one untimed run) and
timed from outside, start-up and exit included: the wall time and the CPU time (user +
system) of the finished child. Prints the median and the range of each, and the load
average before and after, since a shared machine's load moves the wall times.
Uses the ``encircle`` script beside this Python (``pip install -e .``).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

#: (label, arguments, extra environment): the commands a user starts most often.
COMMANDS: list[tuple[str, list[str], dict[str, str]]] = [
    ("encircle --help", ["--help"], {}),
    ("encircle scenarios", ["scenarios"], {}),
    ("encircle strategies", ["strategies"], {}),
    ("encircle run --help", ["run", "--help"], {}),
    (
        "TAB: encircle run f",
        [],
        {"_ENCIRCLE_COMPLETE": "bash_complete", "COMP_WORDS": "encircle run f", "COMP_CWORD": "2"},
    ),
    (
        "TAB: encircle run --pursuers o",
        [],
        {"_ENCIRCLE_COMPLETE": "bash_complete", "COMP_WORDS": "encircle run --pursuers o", "COMP_CWORD": "3"},
    ),
]


def timed(command: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds of one run of ``command`` (its output discarded)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def spread(values: list[float]) -> str:
    return f"{statistics.median(values):6.3f}  ({min(values):.3f}–{max(values):.3f})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="timed runs of each command (median reported)")
    args = parser.parse_args()
    script = Path(sys.executable).parent / "encircle"
    base = [str(script)] if script.exists() else [sys.executable, "-m", "encircle"]
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; {args.runs} runs each")
    print(f"{'command':32s} {'wall s median (range)':>24s} {'cpu s median (range)':>24s}")
    for label, arguments, extra in COMMANDS:
        env = dict(os.environ, **extra)
        timed(base + arguments, env)  # untimed: file-system caches warm
        runs = [timed(base + arguments, env) for _ in range(args.runs)]
        print(f"{label:32s} {spread([w for w, _ in runs]):>24s} {spread([c for _, c in runs]):>24s}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
