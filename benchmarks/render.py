"""Seconds per ``rgb_array`` frame of the environments: blitted canvas vs a full redraw.

    python benchmarks/render.py            # 40 frames per case
    python benchmarks/render.py --frames 100

For each scene (``forest``; ``fig5`` with 16 obstacles) an evader environment steps an
episode and renders every step, twice in the same process: with the environments'
renderer (:class:`encircle.envs.render.Renderer`: the animator's
:class:`~encircle.viz.animate.SceneCanvas`, static scene drawn once, each frame blitted)
and with the reference that redraws the figure each frame with
:func:`encircle.viz.static.plot_scene` (what ``render()`` did before). The episode's
steps are not timed, only the frames.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from encircle.envs import EnvConfig, PursuitGame
from encircle.envs.render import Renderer


class RedrawRenderer:
    """The reference: clear the axes and draw the whole scene with ``plot_scene`` every frame."""

    def __init__(self, size_inches: float = 5.0, dpi: int = 80):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.figure = Figure(figsize=(size_inches, size_inches), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.figure)
        self.ax = self.figure.add_subplot(1, 1, 1)

    def frame(self, game) -> np.ndarray:
        from encircle.viz.static import plot_scene

        self.ax.clear()
        box = game.plans()[0].info.get("box") if not game.done else None
        cells = game.cells() if not game.done else ()
        plot_scene(game.scenario, game.pursuers, game.evader, cells, box, ax=self.ax)
        self.ax.set_title(f"{game.scenario.name}, t = {game.k * game.scenario.dt:.1f} s, {game.outcome}")
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def seconds_per_frame(renderer, scenario: str, params: dict, frames: int, seed: int) -> list[float]:
    game = PursuitGame(scenario, ["evader_0"], EnvConfig(scenario_params=params))
    game.reset(seed)
    rng = np.random.default_rng(seed)
    times = []
    while len(times) < frames:
        if game.done:
            seed += 1
            game.reset(seed)
        t0 = time.perf_counter()
        renderer.frame(game)
        times.append(time.perf_counter() - t0)
        game.step({"evader_0": rng.uniform(-1.0, 1.0, 2)})
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=40)
    args = ap.parse_args()
    cases = [("forest", {}), ("fig5", {"obstacles": 16})]
    print(f"seconds per rgb_array frame, {args.frames} frames per case (median; first frame apart)")
    for scenario, params in cases:
        label = scenario + "".join(f" {k}={v}" for k, v in params.items())
        row = []
        for name, make in (("blitted canvas", Renderer), ("full redraw (reference)", RedrawRenderer)):
            times = seconds_per_frame(make(), scenario, params, args.frames, seed=0)
            row.append(statistics.median(times[1:]))
            print(f"  {label:22s} {name:26s} first {times[0]:7.3f} s   then {row[-1]:7.4f} s/frame")
        print(f"  {label:22s} speed-up {row[1] / row[0]:.0f}x")


if __name__ == "__main__":
    main()
