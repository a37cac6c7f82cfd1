"""Fixed-size per-trial rows for the step-wise batch (:class:`encircle.batch.BatchWorld`).

Every trial owns one row of every array of :class:`~encircle.batch.engine.Packed`, its
obstacles included: trial b's ``ObstacleSet.packed`` lives in a slot of ``room`` int64
entries, ``packed[b * room:(b + 1) * room]`` (``obstacle_start[b] = b · room``; the
buffer's header says how much of the slot it uses, and
:func:`~encircle.geometry.obstacles.unpack` ignores the rest), and its random-walk turns
in a slot of the normals. Restarting k trials rewrites their rows and slots in place:
O(k), whatever B. A trial that needs a larger slot than any before doubles every
slot's room once (a copy of the B slots, rare).

Trials of a seeded built-in family (:data:`encircle.world.builtin.RECIPES`) restart in
one compiled call (:func:`restart_trials`): each layout is drawn from
``numpy.random.default_rng(seed)`` (built in compiled code,
:func:`encircle.world.pcg64.seeded`) by :func:`encircle.world.sampler.layout_kernel` — the
builder's draw, so the same robots and obstacles as the Python builder for the same
seed — and packed straight into its slot by
:func:`~encircle.geometry.obstacles.pack_into`; the rest of its row (the strategies'
constants, which depend on the family, not on the layout) is the family's template
row. Such a layout is valid by construction (:mod:`encircle.world.sampler` says why),
so no Python validation runs. Any other trial is packed in Python
(:func:`~encircle.batch.engine.pack`) and copied into its row.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..geometry.obstacles import pack_into
from ..world.pcg64 import seeded
from ..world.sampler import MAX_VERTICES, OK, layout_kernel
from . import kernels as K
from .engine import Packed

__all__ = ["ROW_FIELDS", "Slots", "restart_trial"]

#: The per-trial rows of Packed a restart rewrites (the obstacles and normals aside).
ROW_FIELDS = (
    "floats", "ints", "radii", "evader_radii", "window", "world", "start_pursuers", "start_evader",
    "start_fstate", "pursuers", "evader", "previous", "fstate", "istate",
)  # fmt: skip


@njit(cache=True, error_model="numpy")
def restart_trial(rng, ints, floats, fixed, b, P, E, previous, fs, st, ic, start_P, start_E, start_fs, slots):
    """Trial b of a recipe's family (``Recipe.arrays``: ints, floats, fixed) at its
    start: the layout drawn from ``rng`` (robots into ``start_P[b]``, ``start_E[b]`` and
    the state, obstacles packed into ``slots[b]``), the state from ``start_fs[b]`` and
    :func:`encircle.batch.kernels.start`. Returns 0, a layout status of
    :func:`~encircle.world.sampler.layout_kernel` (1, 2), or −L when the slot is shorter
    than the L entries the obstacles need (nothing is started then)."""
    n, m, count = ints[1], ints[2], ints[3]
    robots = np.empty((n + m, 2))
    vertices = np.empty((count, MAX_VERTICES, 2))
    sizes = np.zeros(count, dtype=np.int64)
    status = layout_kernel(rng, ints, floats, fixed, robots, vertices, sizes)
    if status != OK:
        return status
    offsets = np.zeros(count + 1, dtype=np.int64)
    for o in range(count):
        offsets[o + 1] = offsets[o] + sizes[o]
    vx = np.empty(offsets[count])
    vy = np.empty(offsets[count])
    for o in range(count):
        for v in range(sizes[o]):
            vx[offsets[o] + v] = vertices[o, v, 0]
            vy[offsets[o] + v] = vertices[o, v, 1]
    length = pack_into(vx, vy, offsets, slots[b])
    if length > slots.shape[1]:
        return -length
    for i in range(n):
        for c in range(2):
            start_P[b, i, c] = robots[i, c]
            P[b, i, c] = robots[i, c]
            previous[b, i, c] = 0.0
    for c in range(2):
        start_E[b, c] = robots[n, c]
        E[b, c] = robots[n, c]
    fs[b, :] = start_fs[b, :]
    st[b, :] = 0
    K.start(b, P, E, fs, st, ic)
    return 0


@njit(cache=True, error_model="numpy")
def restart_trials(index, seeds, ints, floats, fixed, P, E, previous, fs, st, ic, start_P, start_E, start_fs, slots):
    """:func:`restart_trial` of trials ``index[j]`` with ``default_rng(seeds[j])`` each
    (built in compiled code, :func:`encircle.world.pcg64.seeded`), in order. Returns
    (−1, 0), or (j, status) for the first trial that did not start."""
    for j in range(index.shape[0]):
        status = restart_trial(
            seeded(seeds[j]), ints, floats, fixed, index[j], P, E, previous, fs, st, ic, start_P, start_E, start_fs,
            slots,
        )  # fmt: skip
        if status != 0:
            return j, status
    return -1, 0


class Slots:
    """A :class:`Packed` of B trials in fixed-size rows (module docstring), grown from
    ``template`` (a one-trial Packed whose constants every trial starts from)."""

    def __init__(self, template: Packed, size: int):
        self.template = template
        B = size
        rows = {name: np.repeat(getattr(template, name), B, axis=0) for name in ROW_FIELDS}
        self.room = max(64, 2 * int(template.obstacle_start[1]))
        self.normal_room = max(1, int(template.normal_start[1]))
        p = Packed(
            [template.trials[0]] * B, [template.scenarios[0]] * B, [template.names[0]] * B,
            rows["floats"], rows["ints"], rows["radii"], rows["evader_radii"], rows["window"], rows["world"],
            np.zeros(B * self.room, dtype=np.int64), np.arange(B + 1, dtype=np.int64) * self.room,
            np.zeros(B * self.normal_room), np.arange(B + 1, dtype=np.int64) * self.normal_room,
            rows["start_pursuers"], rows["start_evader"], rows["start_fstate"],
        )  # fmt: skip
        self.packed = p

    @property
    def obstacle_slots(self) -> np.ndarray:
        """(B, room) int64: row b is trial b's obstacle slot (a view)."""
        return self.packed.packed.reshape(self.packed.size, self.room)

    def grow(self, need: int, normals: int = 0) -> None:
        """Room for ``need`` obstacle entries (and ``normals`` turns) in every slot."""
        p, B = self.packed, self.packed.size
        if need > self.room:
            room = max(need, 2 * self.room)
            slots = np.zeros((B, room), dtype=np.int64)
            slots[:, : self.room] = self.obstacle_slots
            self.room = room
            p.packed = slots.reshape(-1)
            p.obstacle_start = np.arange(B + 1, dtype=np.int64) * room
        if normals > self.normal_room:
            room = max(normals, 2 * self.normal_room)
            turns = np.zeros((B, room))
            turns[:, : self.normal_room] = p.normals.reshape(B, self.normal_room)
            self.normal_room = room
            p.normals = turns.reshape(-1)
            p.normal_start = np.arange(B + 1, dtype=np.int64) * room

    def copy_in(self, b: int, fresh: Packed, j: int) -> None:
        """Trial j of ``fresh`` (packed in Python) into row and slots b."""
        p = self.packed
        obstacles = fresh.packed[fresh.obstacle_start[j] : fresh.obstacle_start[j + 1]]
        turns = fresh.normals[fresh.normal_start[j] : fresh.normal_start[j + 1]]
        self.grow(obstacles.shape[0], turns.shape[0])
        for name in ROW_FIELDS:
            getattr(p, name)[b] = getattr(fresh, name)[j]
        p.trials[b], p.scenarios[b], p.names[b] = fresh.trials[j], fresh.scenarios[j], fresh.names[j]
        self.obstacle_slots[b, : obstacles.shape[0]] = obstacles
        p.normals[b * self.normal_room : b * self.normal_room + turns.shape[0]] = turns
        K.start(b, p.pursuers, p.evader, p.fstate, p.istate, p.ints)

    def restart(self, index: np.ndarray, seeds: np.ndarray, recipe: tuple[np.ndarray, np.ndarray, np.ndarray]) -> int:
        """Trials ``index`` restarted in compiled code from a recipe's arrays, trial
        ``index[j]`` with the layout of ``default_rng(seeds[j])`` (:func:`restart_trials`,
        seeds in [0, 2⁶³)). Returns −1, or the j of a trial whose layout does not fit."""
        p = self.packed
        done = 0
        while done < index.shape[0]:
            j, status = restart_trials(
                index[done:], seeds[done:], *recipe, p.pursuers, p.evader, p.previous, p.fstate, p.istate, p.ints,
                p.start_pursuers, p.start_evader, p.start_fstate, self.obstacle_slots,
            )  # fmt: skip
            if j < 0:
                return -1
            if status > 0:
                return done + j
            self.grow(-status)  # then the same draw again, into the larger slot
            done += j
        return -1
