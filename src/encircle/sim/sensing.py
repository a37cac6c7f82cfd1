"""Sensing and actuation uncertainty (paper §VII "uncertainties"; ALGORITHM.md §8).

Both sides plan on one observation, made from the true positions by, in order:

1. **delay** k: the positions of k steps ago (the start positions until then);
2. **drop**: with probability p the update is lost and everyone plans on the last
   observation received;
3. **noise**: every position gets an independent N(0, σ²) per axis, each noise vector
   truncated to ``noise_bound`` when one is given.

After both sides move, **actuation noise** displaces every robot by N(0, σ_a²) per axis
(truncated to ``actuation_bound``).

Declared error bound β (``error_bound``): every planner's radius is inflated by β.
If each sensed position is within β_s of the truth at planning time and each actuation
displacement within β_a, then every robot's motion over a step lies within β_s + β_a of
the safe polygon it was planned in (the polygon contains the sensed position and the
goal; the true path is the planned one shifted by the sensing error, plus the
displacement) — so with β ≥ β_s + β_a the inflated polygons' gaps absorb the error
whenever the sensed positions are at least the inflated radii apart. The kernels keep a
robot in its own set (buffers floored at 0) when noise puts two sensed positions closer
than that; there the guarantee is empirical, and the metrics count collisions from the
true positions only. What to declare:
:func:`~encircle.world.uncertainty.needed_error_bound` (β_s = noise_bound +
delay·(v_max·Δt + β_a), β_a = actuation_bound; the World warns when the declared β is
less). Without a bound (plain Gaussian, drops), collisions are reported, not prevented.

The observation is shared (one localisation for every robot, as with the motion
capture of the paper's hardware): all pursuers plan on the same noisy positions, so
their cells still tile, and the evader sees what they see. The ROS 2 runtime's world
process publishes exactly this observation as its motion-capture poses.
"""

from __future__ import annotations

import numpy as np

from ..world.uncertainty import Uncertainty

__all__ = ["Sensing", "truncated_gaussian"]


def truncated_gaussian(
    rng: np.random.Generator, sigma: float, bound: float | None, shape: tuple[int, ...]
) -> np.ndarray:
    """(…, 2) N(0, σ²) per axis; vectors longer than ``bound`` are scaled back onto it."""
    if sigma <= 0.0:
        return np.zeros(shape)
    x = rng.normal(0.0, sigma, size=shape)
    if bound is not None:
        norm = np.hypot(x[..., 0], x[..., 1])
        scale = np.where(norm > bound, bound / np.maximum(norm, 1e-300), 1.0)
        x = x * scale[..., None]
    return x


class Sensing:
    """The uncertainty models of one trial; ``rng`` drives all of them.

    ``sense(P, E)`` once per step with the true positions, then ``actuation(k)`` for each
    side after the plans, pursuers first.
    """

    def __init__(self, uncertainty: Uncertainty, rng: np.random.Generator):
        self.u = uncertainty
        self.rng = rng
        self._history: list[tuple[np.ndarray, np.ndarray]] = []
        self._last: tuple[np.ndarray, np.ndarray] | None = None
        self.drops = 0

    def sense(self, pursuers: np.ndarray, evaders: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(pursuers (n, 2), evaders) [m] as sensed now, from the true positions;
        ``evaders`` is one evader's (2,) or several (m, 2), and comes back in its shape.
        One noise draw of shape (n + m, 2) per update, pursuers first (m = 1: the draw of
        one evader, unchanged)."""
        u = self.u
        self._history.append((pursuers.copy(), evaders.copy()))
        if len(self._history) > u.delay + 1:
            self._history.pop(0)
        if self._last is not None and u.drop_probability > 0.0 and self.rng.random() < u.drop_probability:
            self.drops += 1
            return self._last
        P, e = self._history[0]
        if u.position_noise > 0.0:
            m = 1 if e.ndim == 1 else e.shape[0]
            noise = truncated_gaussian(self.rng, u.position_noise, u.noise_bound, (P.shape[0] + m, 2))
            P = P + noise[:-m]
            e = e + (noise[-1] if e.ndim == 1 else noise[-m:])
        self._last = (P, e)
        return P, e

    def actuation(self, k: int) -> np.ndarray:
        """(k, 2) displacements [m] for one side's robots this step."""
        return truncated_gaussian(self.rng, self.u.actuation_noise, self.u.actuation_bound, (k, 2))
