"""Cold and warm start of ``encircle run forest --json`` (issue 13, item 2).

Creates a fresh virtual environment with this checkout installed (``pip install -e``,
so the kernels' sources are these), then times the command with ``NUMBA_CACHE_DIR``
pointing at a fresh empty directory: the first run compiles every kernel the command
needs (cold), the later ones load them from that cache (warm). It also checks that
the cold run prints the compile notice on stderr and the warm ones print nothing.

    python benchmarks/first_run.py [--repeat 3] [--warm 3] [--keep DIR]

Each cold repeat uses a new empty cache in the same environment (creating the
environment is not timed). Prints each time and the min / median, and the load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMAND = ["run", "forest", "--json"]


def make_env(where: Path) -> Path:
    """A virtual environment at ``where`` with this checkout installed; its encircle script."""
    venv.EnvBuilder(with_pip=True).create(where)
    python = where / "bin" / "python"
    subprocess.run([python, "-m", "pip", "install", "-q", "-e", str(ROOT)], check=True)
    return where / "bin" / "encircle"


def timed(encircle: Path, cache: Path) -> tuple[float, str]:
    """Wall time [s] of one ``encircle run forest --json`` with the numba cache ``cache``, and its stderr."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    t0 = time.perf_counter()
    done = subprocess.run([encircle, *COMMAND], env=env, capture_output=True, text=True, check=True)
    return time.perf_counter() - t0, done.stderr


def summary(name: str, times: list[float]) -> str:
    each = ", ".join(f"{t:.2f}" for t in times)
    return f"{name}: min {min(times):.2f} s, median {statistics.median(times):.2f} s  ({each})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="cold runs, each with a new empty cache")
    parser.add_argument("--warm", type=int, default=3, help="warm runs after each cold one")
    parser.add_argument("--keep", type=Path, default=None, help="build the environment here and keep it")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="encircle-first-run-") as tmp:
        base = args.keep or Path(tmp)
        t0 = time.perf_counter()
        encircle = make_env(base / "venv")
        print(f"fresh environment built in {time.perf_counter() - t0:.1f} s (not counted)")
        cold: list[float] = []
        warm: list[float] = []
        for r in range(args.repeat):
            cache = base / f"numba-cache-{r}"
            cache.mkdir()
            t, err = timed(encircle, cache)
            cold.append(t)
            notice = err.strip().splitlines()
            print(f"cold {r + 1}: {t:.2f} s, stderr: {notice}")
            for _ in range(args.warm):
                t, err = timed(encircle, cache)
                warm.append(t)
                if err.strip():
                    print(f"  warm run wrote to stderr: {err.strip()!r}")
        print(summary("cold (fresh venv, empty numba cache)", cold))
        print(summary("warm (same cache)", warm))
        print(f"load average (1, 5, 15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
              f"{os.cpu_count()} CPUs; python {sys.version.split()[0]}")


if __name__ == "__main__":
    main()
