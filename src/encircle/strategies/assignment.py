"""Which evader each pursuer chases, in a game of several evaders.

The rule (:class:`Assigner`), deterministic and balanced:

1. **Groups.** Of the f evaders still in the game, g = min(f, max(1, ⌊n / min_group⌋))
   are chased at once, so each chased group has at least ``min_group`` pursuers while
   enough remain (encircling needs three). When g < f the chased evaders are those with
   the smallest sum of distances to their ``min_group`` nearest pursuers (ties: the lower
   index); the others wait for a capture to free pursuers.
2. **Balanced nearest assignment.** Each chased evader gets q = ⌊n / g⌋ slots, and the
   n − q·g pursuers left over one slot each that joins them to their nearest chased
   evader; :func:`scipy.optimize.linear_sum_assignment` assigns pursuers to slots at the
   least total distance ‖p_i − p_e‖ (so each chased evader has at least q pursuers).
3. **Hysteresis.** The chased set and the assignment are solved again when an evader
   leaves the game; in between, a newly solved assignment replaces the current one only
   when its total distance is below (1 − ``hysteresis``) times the current one's
   (``hysteresis`` = 1: only when an evader leaves the game).

Evaders out of the game, and pursuers, are given by index; the result is an (n,) int64
array of evader indices.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = [
    "ASSIGNMENTS",
    "Assigner",
    "Groups",
    "NearestAssigner",
    "balanced_assignment",
    "chased_evaders",
    "make_assigner",
    "nearest_evader",
]


def _distances(pursuers: np.ndarray, evaders: np.ndarray) -> np.ndarray:
    """(n, m) ‖p_i − e_k‖ [m]."""
    d = pursuers[:, None, :] - evaders[None, :, :]
    return np.hypot(d[..., 0], d[..., 1])


def nearest_evader(pursuers: np.ndarray, evaders: np.ndarray, free: np.ndarray) -> np.ndarray:
    """(n,) the index of each pursuer's nearest evader still in the game (``free`` (m,)
    bool; ties: the lower index)."""
    d = np.where(free[None, :], _distances(pursuers, evaders), np.inf)
    return np.argmin(d, axis=1)


def chased_evaders(pursuers: np.ndarray, evaders: np.ndarray, free: np.ndarray, min_group: int) -> np.ndarray:
    """The indices of the evaders chased at once (rule 1 of the module docstring), ascending."""
    candidates = np.flatnonzero(free)
    g = min(len(candidates), max(1, len(pursuers) // min_group))
    if g == len(candidates):
        return candidates
    d = np.sort(_distances(pursuers, evaders[candidates]), axis=0)[:min_group].sum(axis=0)
    order = np.lexsort((candidates, d))  # by distance, then index
    return np.sort(candidates[order[:g]])


def balanced_assignment(pursuers: np.ndarray, evaders: np.ndarray, chased: np.ndarray) -> np.ndarray:
    """(n,) the balanced nearest assignment of the pursuers to the ``chased`` evaders
    (rule 2 of the module docstring)."""
    n, g = len(pursuers), len(chased)
    d = _distances(pursuers, evaders[chased])  # (n, g)
    q = n // g
    extra = n - q * g
    cost = np.hstack([np.repeat(d, q, axis=1), np.repeat(d.min(axis=1, keepdims=True), extra, axis=1)])
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(n, dtype=np.int64)
    for i, c in zip(rows, cols):
        out[i] = chased[c // q] if c < q * g else chased[int(np.argmin(d[i]))]
    return out


class Assigner:
    """The assignment of one trial, with its hysteresis (the module docstring's rule).

    ``min_group`` : pursuers per chased evader while enough remain; ``hysteresis`` in
    [0, 1]: the fraction by which a new assignment must shorten the total distance.
    """

    def __init__(self, min_group: int = 3, hysteresis: float = 0.2):
        self.min_group = int(min_group)
        self.hysteresis = float(hysteresis)
        self.current: np.ndarray | None = None
        self._free: np.ndarray | None = None
        self._chased: np.ndarray | None = None

    def __call__(self, pursuers: np.ndarray, evaders: np.ndarray, free: np.ndarray) -> np.ndarray:
        """(n,) the evader each pursuer chases now."""
        if self.current is None or self._free is None or not np.array_equal(free, self._free):
            self._free = free.copy()
            self._chased = chased_evaders(pursuers, evaders, free, self.min_group)
            self.current = balanced_assignment(pursuers, evaders, self._chased)
            return self.current
        if self.hysteresis < 1.0:
            assert self._chased is not None
            new = balanced_assignment(pursuers, evaders, self._chased)
            n = np.arange(len(pursuers))
            d = _distances(pursuers, evaders)
            if d[n, new].sum() < (1.0 - self.hysteresis) * d[n, self.current].sum():
                self.current = new
        return self.current


#: The assignment rules a pursuer strategy can chase by (its ``assignment`` parameter):
#: ``balanced`` is :class:`Assigner` (the rule of the module docstring); ``nearest`` gives
#: each pursuer its nearest evader still in the game (:func:`nearest_evader`: no
#: coordination, the greedy chase).
ASSIGNMENTS = ("balanced", "nearest")


class NearestAssigner:
    """The ``nearest`` rule as an assigner: each pursuer's nearest evader in the game."""

    def __call__(self, pursuers: np.ndarray, evaders: np.ndarray, free: np.ndarray) -> np.ndarray:
        return nearest_evader(pursuers, evaders, free)


def make_assigner(rule: str, min_group: int, hysteresis: float) -> Assigner | NearestAssigner:
    """The assigner of rule ``rule`` (one of :data:`ASSIGNMENTS`)."""
    return NearestAssigner() if rule == "nearest" else Assigner(min_group, hysteresis)


class Groups:
    """The pursuers of one planner grouped by the evader each chases, and one planner
    state ("mind") per chased evader, kept from step to step.

    ``make`` builds a fresh mind (a strategy of the same class and parameters, reset on
    the scene); ``assigner`` is :func:`make_assigner`'s. :meth:`split` assigns the
    pursuers of an Observation of several evaders and returns, per chased evader k, its
    members (n,) bool and its mind; a mind whose members changed is told so
    (``Strategy.regroup``). Minds of evaders no longer chased are dropped.
    """

    def __init__(self, make, assigner):
        self.make = make
        self.assigner = assigner
        self.minds: dict[int, tuple[Any, np.ndarray]] = {}
        self._known: tuple[np.ndarray, np.ndarray] | None = None

    def split(self, pursuers: np.ndarray, evaders: np.ndarray, free: np.ndarray):
        """(targets (n,) int64, [(k, members (n,) bool, mind), ...] in ascending k)."""
        targets = self.assigner(pursuers, evaders, free)
        groups = []
        minds: dict[int, tuple[Any, np.ndarray]] = {}
        for k in np.unique(targets).tolist():
            members = targets == k
            mind, known = self.minds.get(k) or (self.make(), members)
            if not np.array_equal(members, known):
                mind.regroup()
            minds[k] = (mind, members)
            groups.append((k, members, mind))
        self.minds = minds
        return targets, groups

    def know(self, members: np.ndarray, evaders: np.ndarray, assigner) -> None:
        """The planner's known team changed (limited sensing: ``members`` the team indices
        of the pursuers it knows, ``evaders`` of the evaders): the assignment is solved
        afresh (``assigner``, a new one), and the minds are kept for the evaders it still
        knows (their rows in the Observation change with the known evaders)."""
        if (
            self._known is not None
            and np.array_equal(self._known[0], members)
            and np.array_equal(self._known[1], evaders)
        ):
            return
        if self._known is not None:
            self.assigner = assigner
            row = {int(e): j for j, e in enumerate(evaders)}
            was = self._known[1]
            self.minds = {row[int(was[k])]: g for k, g in self.minds.items() if int(was[k]) in row}
        self._known = (members, evaders)
