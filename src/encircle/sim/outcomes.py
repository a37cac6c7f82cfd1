"""The events of a trial: capture (Eq. 2), escape, timeout, and a game of several evaders.

==========================  ==================================================================
rule                        where
==========================  ==================================================================
capture, escape, timeout    :func:`events`, compiled as :func:`event_code`; a non-finite
                            position stops the trial with
                            :class:`~encircle.errors.NonFiniteStateError`
several evaders             an evader captured (or, with ``end: count``, escaped) leaves the
                            game, keeping the disc :func:`held_radius`; the game's outcome is
                            :func:`several_outcome`
==========================  ==================================================================

:class:`~encircle.sim.loop.World` decides them after every move.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..errors import NonFiniteStateError
from ..world.scenario import Scenario

__all__ = [
    "CAPTURED",
    "ESCAPED",
    "IN_GAME",
    "NON_FINITE",
    "OUTCOMES",
    "event_code",
    "events",
    "held_radius",
    "non_finite_error",
    "several_outcome",
]

#: What :func:`events` can say: the trial goes on, or how it ended.
OUTCOMES = ("running", "captured", "escaped", "timeout")

#: :func:`event_code` of a sample with a non-finite position (not an outcome: an error).
NON_FINITE = len(OUTCOMES)

def events(scenario: Scenario, pursuers: np.ndarray, evader: np.ndarray, step: int, max_steps: int) -> str:
    """The outcome at sample ``step`` with positions ``pursuers`` (n, 2), ``evader`` (2,) [m]:

    ``captured`` when d_c = min_i ‖p_i − p_e‖ ≤ r_c (Eq. 2), else ``escaped`` when the
    evader is outside the escape window, else ``timeout`` when ``step ≥ max_steps``,
    else ``running`` (:func:`event_code`, compiled). A non-finite position raises
    :class:`~encircle.errors.NonFiniteStateError`.
    """
    window = _NO_WINDOW if scenario.escape is None else scenario.escape.as_array()
    code = event_code(pursuers, evader, scenario.capture_radius**2, window, step, max_steps)
    return _outcome(code, pursuers, evader, step, scenario.dt)


def _outcome(code: int, pursuers: np.ndarray, evader: np.ndarray, step: int, dt: float) -> str:
    """The outcome :func:`event_code` returned as ``code``; NON_FINITE raises."""
    if code == NON_FINITE:
        raise non_finite_error(pursuers, evader, step, dt)
    return OUTCOMES[code]


def non_finite_error(pursuers: np.ndarray, evader: np.ndarray, step: int, dt: float) -> NonFiniteStateError:
    """The error naming the first non-finite position of ``pursuers`` (n, 2), ``evader`` (2,)."""
    for i in range(pursuers.shape[0]):
        if not np.isfinite(pursuers[i]).all():
            return NonFiniteStateError(f"pursuers.positions[{i}]", step, step * dt, pursuers[i].tolist())
    return NonFiniteStateError("evader.position", step, step * dt, np.asarray(evader).tolist())


_NO_WINDOW = np.array([-np.inf, -np.inf, np.inf, np.inf])


@njit(cache=True, error_model="numpy")
def event_code(pursuers, evader, capture_radius_sq, window, step, max_steps):
    """:func:`events` as an index into :data:`OUTCOMES`, or :data:`NON_FINITE` when a
    position is NaN or infinite; ``window`` (4,) is the escape box [x_lo, y_lo, x_hi,
    y_hi] (±inf: none). A tenth of the numpy version's time per step."""
    if not (np.isfinite(evader[0]) and np.isfinite(evader[1])):
        return NON_FINITE
    nearest = np.inf
    for i in range(pursuers.shape[0]):
        if not (np.isfinite(pursuers[i, 0]) and np.isfinite(pursuers[i, 1])):
            return NON_FINITE
        dx = pursuers[i, 0] - evader[0]
        dy = pursuers[i, 1] - evader[1]
        nearest = min(nearest, dx * dx + dy * dy)
    if nearest <= capture_radius_sq:
        return 1
    if not (window[0] <= evader[0] <= window[2] and window[1] <= evader[1] <= window[3]):
        return 2
    if step >= max_steps:
        return 3
    return 0


#: The state of each evader in a game of several (``World.status``).
IN_GAME, CAPTURED, ESCAPED = 0, 1, 2


def held_radius(
    pursuers: np.ndarray,
    radii: np.ndarray,
    evader: np.ndarray,
    radius: float,
    committed: np.ndarray | None = None,
) -> float:
    """The disc [m] an evader keeps once it leaves the game: its radius, shrunk to the gap
    the nearest pursuer leaves (min_i ‖p_i − p_e‖ − r_i, at least 0), so every pursuer
    starts clear of it; the Eq. (10) lines with it then keep every pursuer clear, since
    the held evader does not move.

    ``committed`` (n, M, 2): each pursuer's :meth:`~encircle.control.base.Mover.committed_points`;
    with M > 1 (the triple integrator) the gap is to the convex hull of each pursuer's
    committed plan instead, which holds the path it is still bound to fly."""
    if committed is not None and committed.shape[1] > 1:
        from ..control.tails import hull_distances

        gap = float((hull_distances(committed, float(evader[0]), float(evader[1])) - radii).min())
    else:
        gap = float((np.hypot(*(pursuers - evader).T) - radii).min())
    return min(radius, max(0.0, gap))


def several_outcome(status: np.ndarray, end: str, step: int, max_steps: int) -> str:
    """The outcome of a game of several evaders from each evader's ``status`` (m,)
    (IN_GAME, CAPTURED, ESCAPED) under the ``end`` rule (``Scenario.end``): ``captured``
    once every evader is caught; ``escaped`` at the first escape (``all-captured``), or
    once none is left in the game and some escaped (``count``); else ``timeout`` at
    ``max_steps``, else ``running``."""
    if (status == CAPTURED).all():
        return "captured"
    if (status == ESCAPED).any() and (end == "all-captured" or not (status == IN_GAME).any()):
        return "escaped"
    return "timeout" if step >= max_steps else "running"
