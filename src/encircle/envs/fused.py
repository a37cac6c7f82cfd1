"""The vector environments' step in one compiled call: move, reject, observe, reward.

:func:`step_envs` advances the sub-environments ``index`` of a
:class:`~encircle.envs.batched.BatchBackend` by one Δt, each exactly as
:meth:`encircle.envs.PursuitGame.step` does, in parallel over sub-environments
(:func:`step_envs_serial`: the same in the calling thread):

1. both sides plan and every robot moves (:func:`encircle.batch.kernels.advance`, not finished);
   a learner's command v [m/s] is saturated at its top speed, its target p + v·Δt
   projected into its safe polygon with ``safe_actions`` (``project``);
2. each learner in robot order lands on its target (an ulp short of it) and, when it
   overlaps an obstacle or (a pursuer) another pursuer beyond round-off, is put back
   where it was: the move is rejected (:func:`~encircle.envs.kernels.rejects`);
3. sample k + 1: d_e and the events (:func:`~encircle.batch.kernels.close_step`);
4. every robot's velocity (Δp / Δt), the learners' observations
   (:func:`~encircle.envs.kernels.observe_into`) and rewards
   (:func:`encircle.envs.rewards.reward`, the games' rule).

:func:`start_envs` fills the same outputs for sub-environments just restarted, and the
obstacle part of their global state (:func:`obstacle_state_into`, the layout of
:func:`encircle.envs.game.obstacle_state`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..batch import kernels as BK
from ..geometry.obstacles import obstacle_count, unpack
from .kernels import observe_into, rejects
from .rewards import reward

__all__ = ["obstacle_state_into", "start_envs", "step_envs", "step_envs_serial"]



@njit(cache=True, error_model="numpy")
def _capture_distance(P, E, b):
    """d_c = min_i ‖p_i − p_e‖ (Eq. 2) of trial b [m]."""
    best = np.inf
    for i in range(P.shape[1]):
        dx = P[b, i, 0] - E[b, 0]
        dy = P[b, i, 1] - E[b, 1]
        best = min(best, math.sqrt(dx * dx + dy * dy))
    return best


@njit(cache=True, error_model="numpy")
def _publish(b, P, E, st, positions, outcomes):
    n = P.shape[1]
    for i in range(n):
        positions[b, i, 0] = P[b, i, 0]
        positions[b, i, 1] = P[b, i, 1]
    positions[b, n, 0] = E[b, 0]
    positions[b, n, 1] = E[b, 1]
    outcomes[b] = st[b, BK.CODE]


@njit(cache=True, error_model="numpy")
def step_envs_serial(
    index, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
    normals, normal_start, quadrature, learner, actions, project, rows, slots, low, high, terms, shaped,
    velocity, observations, rejected, rewards, positions, outcomes,
):  # fmt: skip
    """:func:`step_envs` in the calling thread (batches too small to share): one Δt of
    each running sub-environment in ``index`` (module docstring)."""
    for j in range(index.shape[0]):
        b = index[j]
        if st[b, BK.CODE] != 0:
            continue
        n = P.shape[1]
        P0 = P[b].copy()
        e0x, e0y = E[b, 0], E[b, 1]
        c0 = _capture_distance(P, E, b) if shaped else 0.0
        d0 = fs[b, BK.D_E]
        goals = np.empty((n, 2))
        e_goal = np.empty(2)
        BK.advance(
            b, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
            normals, normal_start, quadrature, learner, actions, project, goals, e_goal, np.bool_(False),
        )  # fmt: skip
        obstacles = packed[obstacle_start[b] : obstacle_start[b + 1]]
        for r in range(rows.shape[0]):
            a = rows[r]
            if a == n:
                BK.land(E[b], e_goal)
            else:
                BK.land(P[b, a], goals[a])
            hit = rejects(b, P, E, a, radii, evader_radii, obstacles)
            if hit and a == n:
                E[b, 0] = e0x
                E[b, 1] = e0y
            elif hit:
                P[b, a, 0] = P0[a, 0]
                P[b, a, 1] = P0[a, 1]
            rejected[b, r] = hit
        BK.close_step(b, P, E, fs, st, fc, ic, window)
        dt = fc[b, BK.DT]
        for i in range(n):
            velocity[b, i, 0] = (P[b, i, 0] - P0[i, 0]) / dt
            velocity[b, i, 1] = (P[b, i, 1] - P0[i, 1]) / dt
        velocity[b, n, 0] = (E[b, 0] - e0x) / dt
        velocity[b, n, 1] = (E[b, 1] - e0y) / dt
        observe_into(b, P, E, velocity, obstacles, slots, world, fs[:, BK.D_E], st[:, BK.STEP], ic[:, BK.MAX_STEPS],
                     low, high, rows, observations)  # fmt: skip
        c1 = _capture_distance(P, E, b) if shaped else 0.0
        code = st[b, BK.CODE]
        for r in range(rows.shape[0]):
            rewards[b, r] = reward(terms, rows[r] == n, code, rejected[b, r], shaped, c0, c1, d0, fs[b, BK.D_E])
        _publish(b, P, E, st, positions, outcomes)


@njit(cache=True, error_model="numpy", parallel=True)
def step_envs(
    index, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
    normals, normal_start, quadrature, learner, actions, project, rows, slots, low, high, terms, shaped,
    velocity, observations, rejected, rewards, positions, outcomes,
):  # fmt: skip
    """One Δt of every running sub-environment in ``index`` (module docstring), in parallel.

    The batch's arrays (:meth:`encircle.batch.engine.Packed.args`), then learner (the
    batch's learner code), actions (B, L, 2) velocities [m/s], project (safe actions),
    rows (L,) the learners' robot indices (the evader is n), slots (obstacle slots of an
    observation), low, high : observation bounds (float64), terms (6,) and shaped (the
    rewards); outputs velocity (B, n + 1, 2) [m/s], observations (B, L, size) float32,
    rejected (B, L) bool, rewards (B, L), positions (B, n + 1, 2) [m], outcomes (B,).
    """
    for j in prange(index.shape[0]):  # the serial kernel's one compilation, one sub-environment each
        if st[index[j], BK.CODE] == 0:
            step_envs_serial(
                index[j : j + 1], P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed,
                obstacle_start, normals, normal_start, quadrature, learner, actions, project, rows, slots, low, high,
                terms, shaped, velocity, observations, rejected, rewards, positions, outcomes,
            )  # fmt: skip


@njit(cache=True, error_model="numpy")
def obstacle_state_into(obstacles, out):
    """The obstacle part of the global state of ``obstacles`` (``ObstacleSet.packed``)
    into ``out`` (M, 1 + 2K): M slots of (flag 1, the K vertices padded by repeating the
    last one), zeros after. Returns 0, 1 when there are more than M obstacles, 2 when an
    obstacle has more than K vertices (``out`` is then incomplete)."""
    M, K = out.shape[0], (out.shape[1] - 1) // 2
    m = obstacle_count(obstacles)
    out[:] = 0.0
    if m > M:
        return 1
    vx, vy, _, _, _, _, offsets, _, _ = unpack(obstacles)
    for o in range(m):
        a, k = offsets[o], offsets[o + 1] - offsets[o]
        if k > K:
            return 2
        out[o, 0] = 1.0
        for v in range(K):
            w = a + min(v, k - 1)
            out[o, 1 + 2 * v] = vx[w]
            out[o, 2 + 2 * v] = vy[w]
    return 0


@njit(cache=True, error_model="numpy")
def start_envs(
    index, P, E, fs, st, ic, world, packed, obstacle_start, rows, slots, low, high,
    velocity, observations, rejected, rewards, positions, outcomes, obstacle_states,
):  # fmt: skip
    """The outputs of :func:`step_envs` for sub-environments ``index`` just restarted
    (velocities, rewards 0; no move rejected; their first observations), and the
    obstacle part of their global states into ``obstacle_states`` (B, M, 1 + 2K).
    Returns −1, or the first j whose obstacles do not fit the state's slots."""
    bad = -1
    for j in range(index.shape[0]):
        b = index[j]
        velocity[b] = 0.0
        rewards[b] = 0.0
        rejected[b] = False
        obstacles = packed[obstacle_start[b] : obstacle_start[b + 1]]
        observe_into(b, P, E, velocity, obstacles, slots, world, fs[:, BK.D_E], st[:, BK.STEP], ic[:, BK.MAX_STEPS],
                     low, high, rows, observations)  # fmt: skip
        if obstacle_state_into(obstacles, obstacle_states[b]) != 0 and bad < 0:
            bad = j
        _publish(b, P, E, st, positions, outcomes)
    return bad
