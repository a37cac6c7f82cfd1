"""What a learner observes and what a critic gets: the layouts' bounds and their assembly.

The tables of both layouts (entries, sizes, units) are in :mod:`encircle.envs.game`.
Here live the arrays: :func:`observation_bounds` and :func:`observations` (one robot's
vector, for every robot at once), :func:`state_bounds`, :func:`obstacle_state` and
:func:`global_state`, and, under a ``sensing`` key, :class:`Beliefs` — what each robot
knows now, remembers and has never known, from the per-robot views of
:class:`encircle.sim.knowledge.Knowledge` — with :func:`sensed_observation`, the
observation of one robot from its own view.

The robots are in robot order throughout: ``pursuer_0`` … ``pursuer_{n-1}``, then
``evader_0`` … ``evader_{m-1}`` (R = n + m rows).
"""

from __future__ import annotations

import math

import numpy as np

from ..core import Observation
from ..errors import InputError
from ..geometry.polygon import encirclement_distance
from ..sim.knowledge import obstacle_distances
from ..world.scenario import Scenario
from ..world.scene import Scene
from .kernels import observation_table

__all__ = [
    "Beliefs",
    "evader_block",
    "global_state",
    "known_now",
    "observation_bounds",
    "observations",
    "obstacle_state",
    "sensed_observation",
    "span",
    "state_bounds",
    "time_left",
    "with_evaders",
]


def time_left(step: int, max_steps: int) -> float:
    """The observation's and state's "time left": the fraction of ``max_steps`` not yet taken."""
    return 1.0 - step / max_steps


def span(scenario: Scenario) -> float:
    """L [m], the finite bound of every relative entry: two diagonals of the world box."""
    w = scenario.world
    return 2.0 * math.hypot(w.xmax - w.xmin, w.ymax - w.ymin)


def _top_speed(scenario: Scenario) -> float:
    return max(scenario.pursuers.max_speed, scenario.evader.max_speed)


def observation_bounds(scenario: Scenario, slots: int, max_time: float) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 of one robot's observation (layout in :mod:`encircle.envs.game`):
    the base entries, then with several evaders the evaders' block, then under a
    ``sensing`` key the knowledge block; ``max_time`` [s] bounds the ages."""
    n, m = scenario.pursuers.size, scenario.evader.size
    others = n + m - 1
    L, w, v = span(scenario), scenario.world, _top_speed(scenario)
    low = [[w.xmin - L, w.ymin - L], [-v, -v], np.full(2 * others, -L), np.tile([-L, -L, 0.0], slots)]
    high = [[w.xmax + L, w.ymax + L], [v, v], np.full(2 * others, L), np.tile([L, L, 1.0], slots)]
    low += [np.full(4, -L), [-L, 0.0]]
    high += [np.full(4, L), [L, 1.0]]
    if m > 1:
        low.append(np.tile([0.0, -L], m))
        high.append(np.tile([1.0, L], m))
    if scenario.sensing is not None:
        low += [np.tile([-1.0, 0.0], others), np.zeros(slots)]
        high += [np.tile([1.0, max_time], others), np.ones(slots)]
    return np.concatenate(low).astype(np.float32), np.concatenate(high).astype(np.float32)


def observations(scene: Scene, slots: int, bounds, positions, velocities, d_e: float, left: float) -> np.ndarray:
    """The base entries of every robot's observation (R, base size) float32 (layout in
    :mod:`encircle.envs.game`; with one evader and no ``sensing`` key, the whole of it).

    scene : the planners' :class:`~encircle.world.scene.Scene` (its obstacles and world
    box); slots : ``obstacle_slots``; bounds : (low, high) of :func:`observation_bounds`
    (their first entries are used); positions, velocities : (R, 2) in robot order [m],
    [m/s]; d_e : Eq. (1) [m]; left : :func:`time_left`. The one assembly of an
    observation: the environments and the ``policy`` evader (:mod:`encircle.learned`)
    both call it.
    """
    low, high = bounds
    return observation_table(
        positions,
        velocities,
        scene.packed,
        slots,
        scene.scenario.world.as_array(),
        d_e,
        left,
        np.asarray(low, dtype=np.float64),
        np.asarray(high, dtype=np.float64),
        np.arange(len(positions)),
    )


def evader_block(free: np.ndarray, d_e: np.ndarray, L: float) -> np.ndarray:
    """(2m,) the several-evader block: each evader's (in-game flag, d_e [m]) clipped to ±L."""
    return np.column_stack([free.astype(np.float64), np.clip(d_e, -L, L)]).reshape(-1)


def with_evaders(table: np.ndarray, n: int, d_e: np.ndarray, free: np.ndarray, bounds, L: float) -> np.ndarray:
    """Every robot's observation (R, size) float32 of a game of several evaders from the
    base entries ``table`` (R, base size) of :func:`observations`: each evader's own d_e
    (``d_e`` (m,) [m]) in its row, and the evaders' block (``free`` (m,) bool, d_e clipped
    to ±L [m], :func:`span`) in every row."""
    low, high = bounds
    raw = table.astype(np.float64)
    raw[n:, table.shape[1] - 2] = d_e
    block = evader_block(free, d_e, L)
    raw = np.hstack([raw, np.tile(block, (len(raw), 1))])
    return np.clip(raw, low, high).astype(np.float32)


def obstacle_state(obstacles, M: int, K: int, seed: int) -> np.ndarray:
    """The obstacle part of the global state (:mod:`encircle.envs.game`): (M, 1 + 2K)
    float64, M slots of (flag, K vertices); too many obstacles or vertices is an
    InputError naming ``state_obstacles`` / ``state_vertices`` and the seed."""
    if len(obstacles) > M:
        raise InputError(
            f"state_obstacles: the scenario at seed {seed} has {len(obstacles)} obstacles, more than the "
            f"state's {M} slots (set EnvConfig(state_obstacles=...))"
        )
    out = np.zeros((M, 1 + 2 * K))
    for o, polygon in enumerate(obstacles):
        v = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
        if v.shape[0] > K:
            raise InputError(
                f"state_vertices: obstacle {o} at seed {seed} has {v.shape[0]} vertices, more than the "
                f"state's {K} (set EnvConfig(state_vertices=...))"
            )
        padded = np.vstack([v, np.repeat(v[-1:], K - v.shape[0], axis=0)])
        out[o, 0] = 1.0
        out[o, 1:] = padded.reshape(-1)
    return out


def state_bounds(scenario: Scenario, M: int, K: int) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 of the global state with M obstacle slots of K vertices."""
    n, m = scenario.pursuers.size, scenario.evader.size
    R, L, w, v = n + m, span(scenario), scenario.world, _top_speed(scenario)
    corner_lo, corner_hi = [w.xmin - L, w.ymin - L], [w.xmax + L, w.ymax + L]
    slot_lo = np.concatenate([[0.0], np.tile(corner_lo, K)])
    slot_hi = np.concatenate([[1.0], np.tile(corner_hi, K)])
    low = [np.tile(corner_lo, R), np.full(2 * R, -v), [-L, 0.0], np.tile(slot_lo, M)]
    high = [np.tile(corner_hi, R), np.full(2 * R, v), [L, 1.0], np.tile(slot_hi, M)]
    if m > 1:
        low.append(np.tile([0.0, -L], m))
        high.append(np.tile([1.0, L], m))
    return np.concatenate(low).astype(np.float32), np.concatenate(high).astype(np.float32)


def global_state(positions, velocities, d_e, left, obstacles, low, high, evaders=None) -> np.ndarray:
    """The global state (:mod:`encircle.envs.game`) as float32, for any leading batch shape.

    positions, velocities : (..., R, 2) in robot order [m], [m/s]; d_e, left : (...) [m]
    and the fraction of time left; obstacles : (..., M, 1 + 2K) of :func:`obstacle_state`;
    low, high : float64 bounds (:func:`state_bounds`); evaders : (..., 2m) the
    several-evader block (:func:`evader_block`), or None with one evader.
    """
    positions = np.asarray(positions)
    lead = positions.shape[:-2]
    parts = [
        positions.reshape(*lead, -1),
        np.asarray(velocities).reshape(*lead, -1),
        np.stack(np.broadcast_arrays(np.asarray(d_e, dtype=np.float64), np.asarray(left, dtype=np.float64)), -1),
        np.asarray(obstacles).reshape(*lead, -1),
    ]
    if evaders is not None:
        parts.append(np.asarray(evaders, dtype=np.float64))
    return np.clip(np.concatenate(parts, axis=-1), low, high).astype(np.float32)


#: The flags of the knowledge block: known now, remembered, never known.
NOW, REMEMBERED, NEVER = 1.0, 0.0, -1.0


class Beliefs:
    """What each robot knows of the others and of the obstacles, under a ``sensing`` key.

    Each sample, :meth:`update` takes who knows whom now (``known`` (R, R) bool, from the
    robots' views: a pursuer knows the pursuers it senses or is told of and the evaders
    it senses or is told of now; an evader the robots it senses) and which obstacles
    each robot knows now (``obstacles`` (R, m_o) bool). A robot known now is believed at
    its true position; one known before, at the true position it had when last known
    (``last`` (R, R, 2) [m], ``since`` (R, R) the sample it was last known, −1 never).
    An obstacle once known is remembered where it is (it does not move).
    """

    def __init__(self, robots: int, obstacles: int):
        self.last = np.zeros((robots, robots, 2))
        self.since = np.full((robots, robots), -1, dtype=np.int64)
        self.now = np.zeros((robots, robots), dtype=bool)
        self.obstacles_now = np.zeros((robots, obstacles), dtype=bool)
        self.obstacles_ever = np.zeros((robots, obstacles), dtype=bool)
        self.step = -1

    def update(self, step: int, positions: np.ndarray, known: np.ndarray, obstacles: np.ndarray) -> None:
        """Sample ``step``: ``positions`` (R, 2) the true positions [m]; ``known`` (R, R)
        and ``obstacles`` (R, m_o) what each robot knows now (class docstring)."""
        self.now = known | np.eye(len(known), dtype=bool)
        self.last[self.now] = np.broadcast_to(positions[None, :, :], self.last.shape)[self.now]
        self.since[self.now] = step
        self.obstacles_now = obstacles
        self.obstacles_ever |= obstacles
        self.step = step

    def positions(self, a: int) -> np.ndarray:
        """(R, 2) where robot ``a`` believes every robot is [m] (its own position for one it
        never knew, so that its relative entry is (0, 0))."""
        out = self.last[a].copy()
        out[self.since[a] < 0] = self.last[a, a]
        return out

    def knowledge(self, a: int, dt: float) -> np.ndarray:
        """(2(R − 1),) robot ``a``'s (flag, age [s]) of every other robot, in robot order."""
        flag = np.where(self.now[a], NOW, np.where(self.since[a] >= 0, REMEMBERED, NEVER))
        age = np.where(self.since[a] >= 0, (self.step - self.since[a]) * dt, 0.0)
        return np.delete(np.column_stack([flag, age]), a, axis=0).reshape(-1)

    def encirclement(self, a: int, n: int) -> np.ndarray:
        """(m,) d_e (Eq. 1) [m] of each evader by robot ``a``'s beliefs: the pursuers it
        knows or knew around where it believes the evader is; NaN for an evader it never
        knew or with no pursuer known."""
        R = self.last.shape[0]
        pursuers = np.flatnonzero(self.since[a, :n] >= 0)
        out = np.full(R - n, np.nan)
        for k in range(R - n):
            if self.since[a, n + k] >= 0 and pursuers.size:
                out[k] = encirclement_distance(self.last[a, pursuers], self.last[a, n + k])
        return out


def known_now(obs: Observation, n: int) -> np.ndarray:
    """(R, R) bool: whom each robot knows now, from the views of ``obs`` (a World's
    Observation under a ``sensing`` key; n pursuers): a pursuer the pursuers of its view
    and the evaders of its view sensed or told of now (not the remembered ones), an evader
    the robots of its view."""
    assert obs.views is not None and obs.evader_views is not None
    R = n + len(obs.evader_views)
    known = np.zeros((R, R), dtype=bool)
    for i, view in enumerate(obs.views):
        known[i, view.members] = True
        known[i, n + view.evaders[view.current]] = True
    for k, view in enumerate(obs.evader_views):
        known[n + k, view.members] = True
        known[n + k, n + view.evaders] = True
    return known


def sensed_observation(
    a: int,
    beliefs: Beliefs,
    scene: Scene,
    packed_known: np.ndarray,
    slots: int,
    bounds,
    velocities: np.ndarray,
    n: int,
    free: np.ndarray,
    left: float,
) -> np.ndarray:
    """Robot ``a``'s observation from its own view (layout in :mod:`encircle.envs.game`):
    the base entries of its believed positions and known obstacles (``packed_known``, the
    obstacles it knows now or knew), d_e by its beliefs (:meth:`Beliefs.encirclement`; the
    bound L where it has none), with several evaders their block, then its knowledge
    block. ``velocities`` (R, 2) [m/s]; ``free`` (m,) the evaders in the game (the world
    holds the others: their status is known to every robot); float32."""
    low, high = bounds
    L = span(scene.scenario)
    believed = beliefs.positions(a)
    d_e = beliefs.encirclement(a, n)
    d_e = np.where(np.isnan(d_e), L, d_e)
    own = d_e[a - n] if a >= n else d_e[0]
    base = observation_table(
        believed, velocities, packed_known, slots, scene.scenario.world.as_array(), own, left,
        np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64), np.array([a]),
    )[0].astype(np.float64)  # fmt: skip
    parts = [base]
    if len(free) > 1:
        parts.append(evader_block(free, d_e, L))
    parts.append(beliefs.knowledge(a, scene.scenario.dt))
    known = np.flatnonzero(beliefs.obstacles_ever[a])
    now = np.zeros(slots)
    if known.size and slots:
        d = obstacle_distances(believed[a : a + 1], packed_known)[0]
        nearest = known[np.argsort(d, kind="stable")[:slots]]
        now[: nearest.size] = beliefs.obstacles_now[a, nearest]
    parts.append(now)
    raw = np.concatenate(parts)
    return np.clip(raw, low, high).astype(np.float32)
