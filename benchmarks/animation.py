"""Seconds per animation frame and file sizes for the default scenario (forest).

    python benchmarks/animation.py [--dpi 100]

Prints: the per-sample cell recomputation, one frame drawn with blitting (what
``animate`` does) against a full redraw of the figure (the reference, same process),
the whole MP4 and GIF renders per frame, and the file sizes.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

import encircle
from encircle.viz.animate import FrameRenderer, animate
from encircle.viz.frames import frame_cells


def _per_frame(fn, frames) -> float:
    t0 = time.perf_counter()
    for k in frames:
        fn(k)
    return (time.perf_counter() - t0) / len(frames)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dpi", type=int, default=100)
    args = ap.parse_args()

    result = encircle.simulate("forest")
    traj, m = result.trajectory, result.metrics
    T = traj.t.shape[0]
    print(f"forest: {T} samples ({m.outcome} at {m.capture_time} s), dpi {args.dpi}")

    frame_cells(traj)  # warm the kernels
    t0 = time.perf_counter()
    frame_cells(traj)
    print(f"cells recomputed per sample        {1e6 * (time.perf_counter() - t0) / T:8.1f} µs")

    r = FrameRenderer(traj, m, dpi=args.dpi)
    frames = list(range(T))
    blit = _per_frame(r.render, frames)

    def full(k):
        artists = r._update(k)
        for a in artists:
            a.set_animated(False)
        r.canvas.draw()
        for a in artists:
            a.set_animated(True)
        return np.asarray(r.canvas.buffer_rgba())[..., :3].copy()

    reference = _per_frame(full, frames[::4])
    print(f"frame {r.width}x{r.height}, blitted        {1e3 * blit:8.1f} ms")
    print(f"frame, full redraw (reference)    {1e3 * reference:8.1f} ms   ({reference / blit:.1f}x the blitted frame)")

    with tempfile.TemporaryDirectory() as tmp:
        for name, kw in (("mp4", {}), ("gif", {})):
            path = os.path.join(tmp, f"forest.{name}")
            t0 = time.perf_counter()
            animate(traj, path, metrics=m, dpi=args.dpi, **kw)
            spf = (time.perf_counter() - t0) / T
            size = os.path.getsize(path)
            print(f"{name.upper()} render + encode per frame   {1e3 * spf:8.1f} ms   file {size / 1e6:6.2f} MB ({size / T / 1e3:.1f} kB/frame)")


if __name__ == "__main__":
    main()
