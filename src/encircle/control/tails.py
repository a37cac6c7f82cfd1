"""Safe sets of moving robots: ALGORITHM.md §2 applied to committed braking plans.

A robot with velocity cannot stop on the spot, so the safe set S_i computed from the
current positions alone may exclude every trajectory it can still fly. Each robot of a
side therefore carries a *committed* plan that ends at rest; T_i = conv(control points
of that plan) holds its whole remaining continuous-time path. The safe set used for
planning, :func:`committed_halfplanes`, is Eq. (10)–(11) with the points p_i replaced by
the sets T_i:

- other robot j: (c_i, c_j) the closest points of T_i and T_j, d = ‖c_j − c_i‖,
  a = (c_j − c_i)/d: a·p ≤ a·c_i + (d − r_i − r_j)/2 for i (and the mirror for j), the
  line that splits the free gap, exactly the kernel's bisector when T_i, T_j are points;
- obstacle O: (c_i, q) the closest points of T_i and O: a·p ≤ a·q − r_i;
- static disc (h, ρ) (an evader that left the game and holds its disc, docs/multi.md):
  c_i the point of T_i closest to h, a = (h − c_i)/‖h − c_i‖, q = h − ρ·a the disc's
  point closest to T_i: a·p ≤ a·q − r_i, the obstacle rule for a disc;
- only the robots j that robot i knows (``known[i, j]``: their committed plans reach it,
  docs/sensing.md); the others are far enough apart that no plan of either can reach
  the other within the horizon;
- a box |p − p_i|∞ ≤ R around the robot (R = v_max·N·Δt, which no plan leaves);
- each edge of the strategy's safe polygon that T_i satisfies (S_i wherever it is
  consistent with what the robot can still do).

Every T_i lies in its own set (a·p ≤ a·c_i on T_i by the closest-point property), and
the sets of two robots that know each other are ≥ r_i + r_j apart, of a robot and an
obstacle ≥ r_i, of a robot and a static disc ≥ r_i + ρ (when T_i is at least that far
from it, which ``held_radius`` arranges at the capture).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry._kernels import ONE, ZERO, clip_halfplane, closest_pair, convex_hull
from ..geometry.obstacles import obstacle_count, unpack

__all__ = ["REDUNDANCY_TOLERANCE", "committed_halfplanes", "committed_halfplanes_known", "hull_distances"]

#: A half-plane is kept unless every vertex of the clipped set is this far [m] inside it.
REDUNDANCY_TOLERANCE = 1e-6


@njit(cache=True, error_model="numpy")
def committed_halfplanes(tails, radii, origin, reach, safe, safe_k, obstacles, out):
    """Half-planes [n_x, n_y, h] (n·p ≤ h, absolute) of every robot's planning set.

    Parameters
    ----------
    tails : (n, M, 2) control points of each robot's committed plan [m];
    radii : (n,) safety radii [m]; origin : (n, 2) current positions [m];
    reach : (n,) half-size R of the box around each robot [m];
    safe, safe_k : the strategy's safe polygons (n, 2, K) and counts (n,);
    obstacles : ``ObstacleSet.packed``; out : (n, H, 3) with
    H ≥ 4 + (n − 1) + obstacles + K.

    Returns counts (n,): rows ``out[i, :counts[i]]`` (redundant ones dropped). Every robot
    knows every other and there is no static disc: :func:`committed_halfplanes_known`.
    """
    n = tails.shape[0]
    known = np.ones((n, n), dtype=np.bool_)
    no_discs = np.empty((0, 3))
    return committed_halfplanes_known(tails, radii, origin, reach, safe, safe_k, obstacles, known, no_discs, out)


@njit(cache=True, error_model="numpy")
def hull_distances(tails, x, y):
    """(n,) distance [m] from the point (x, y) to the convex hull of each ``tails[i]``
    (n, M, 2) (0 inside); the closest pair of the hull and the point."""
    n = tails.shape[0]
    out = np.empty(n)
    px = np.array([x])
    py = np.array([y])
    for i in range(n):
        idx = convex_hull(tails[i, :, 0].copy(), tails[i, :, 1].copy())
        if idx.shape[0] == 0:
            idx = np.zeros(1, dtype=np.int64)
        hx = tails[i, idx, 0].copy()
        hy = tails[i, idx, 1].copy()
        if idx.shape[0] >= 3 and _inside(hx, hy, x, y):
            out[i] = 0.0
        else:
            out[i] = closest_pair(hx, hy, idx.shape[0], px, py, ONE)[4]
    return out


@njit(cache=True, error_model="numpy")
def _inside(hx, hy, x, y):
    """Whether (x, y) is in the convex polygon (hx, hy) (either orientation, boundary in)."""
    k = hx.shape[0]
    sign = 0.0
    for e in range(k):
        f = e + 1 if e + 1 < k else 0
        c = (hx[f] - hx[e]) * (y - hy[e]) - (hy[f] - hy[e]) * (x - hx[e])
        if c != 0.0:
            if sign == 0.0:
                sign = c
            elif c * sign < 0.0:
                return False
    return True


@njit(cache=True, error_model="numpy")
def committed_halfplanes_known(tails, radii, origin, reach, safe, safe_k, obstacles, known, discs, out):
    """:func:`committed_halfplanes` where robot i is cut only by the robots j it knows
    (``known`` (n, n) bool, ``known[i, j]``) and by the static ``discs`` (h, 3)
    [x, y, ρ] [m], each like an obstacle; out : (n, H, 3) with
    H ≥ 4 + (n − 1) + obstacles + h + K."""
    n, M, _ = tails.shape
    hx = np.empty((n, M))
    hy = np.empty((n, M))
    hk = np.zeros(n, dtype=np.int64)
    for i in range(n):
        idx = convex_hull(tails[i, :, 0].copy(), tails[i, :, 1].copy())
        if idx.shape[0] == 0:
            idx = np.zeros(1, dtype=np.int64)
        hk[i] = idx.shape[0]
        for t in range(idx.shape[0]):
            hx[i, t] = tails[i, idx[t], 0]
            hy[i, t] = tails[i, idx[t], 1]
    H = out.shape[1]
    raw = np.empty((n, H, 3))
    cnt = np.zeros(n, dtype=np.int64)
    for i in range(n):
        R = reach[i]
        ox = origin[i, 0]
        oy = origin[i, 1]
        for s in range(4):
            ax = 1.0 if s == 0 else (-1.0 if s == 2 else 0.0)
            ay = 1.0 if s == 1 else (-1.0 if s == 3 else 0.0)
            raw[i, cnt[i], 0] = ax
            raw[i, cnt[i], 1] = ay
            raw[i, cnt[i], 2] = ax * ox + ay * oy + R
            cnt[i] += 1
    # Other robots: one closest pair per couple, shared, so the two sets agree.
    for i in range(n):
        for j in range(i + 1, n):
            if not (known[i, j] or known[j, i]):
                continue
            cix, ciy, cjx, cjy, d = closest_pair(hx[i], hy[i], hk[i], hx[j], hy[j], hk[j])
            if d <= 0.0:
                continue  # overlapping plans: already in collision, no separating line
            ax = (cjx - cix) / d
            ay = (cjy - ciy) / d
            gap = max(0.5 * (d - radii[i] - radii[j]), 0.0)
            if known[i, j]:
                raw[i, cnt[i], 0] = ax
                raw[i, cnt[i], 1] = ay
                raw[i, cnt[i], 2] = ax * cix + ay * ciy + gap
                cnt[i] += 1
            if known[j, i]:
                raw[j, cnt[j], 0] = -ax
                raw[j, cnt[j], 1] = -ay
                raw[j, cnt[j], 2] = -(ax * cjx + ay * cjy) + gap
                cnt[j] += 1
    m = obstacle_count(obstacles)
    if m > 0:
        vx, vy, cx, cy, obs_r, _meta, offsets, _start, _items = unpack(obstacles)
        for i in range(n):
            ox = origin[i, 0]
            oy = origin[i, 1]
            lim = reach[i] * math.sqrt(2.0) + radii[i]
            for o in range(m):
                if math.sqrt((cx[o] - ox) ** 2 + (cy[o] - oy) ** 2) - obs_r[o] > lim:
                    continue
                a0 = offsets[o]
                k = offsets[o + 1] - a0
                cix, ciy, qx, qy, d = closest_pair(hx[i], hy[i], hk[i], vx[a0 : a0 + k], vy[a0 : a0 + k], k)
                if d <= 0.0:
                    continue
                ax = (qx - cix) / d
                ay = (qy - ciy) / d
                raw[i, cnt[i], 0] = ax
                raw[i, cnt[i], 1] = ay
                raw[i, cnt[i], 2] = ax * cix + ay * ciy + max(d - radii[i], 0.0)
                cnt[i] += 1
    # Static discs (held evaders): the obstacle rule, with the disc's closest point to T_i.
    px = np.empty(1)
    py = np.empty(1)
    for i in range(n):
        lim = reach[i] * math.sqrt(2.0) + radii[i]
        for h in range(discs.shape[0]):
            hx0 = discs[h, 0]
            hy0 = discs[h, 1]
            rho = discs[h, 2]
            if math.sqrt((hx0 - origin[i, 0]) ** 2 + (hy0 - origin[i, 1]) ** 2) - rho > lim:
                continue
            px[0] = hx0
            py[0] = hy0
            if hk[i] >= 3 and _inside(hx[i, : hk[i]], hy[i, : hk[i]], hx0, hy0):
                continue  # the plan covers the centre: no separating line (held_radius is 0 then)
            cix, ciy, _, _, d = closest_pair(hx[i], hy[i], hk[i], px, py, ONE)
            if d <= 0.0:
                continue
            ax = (hx0 - cix) / d
            ay = (hy0 - ciy) / d
            raw[i, cnt[i], 0] = ax
            raw[i, cnt[i], 1] = ay
            raw[i, cnt[i], 2] = ax * cix + ay * ciy + max(d - rho - radii[i], 0.0)
            cnt[i] += 1
    # The strategy's own polygon, edge by edge, where the committed plan satisfies it.
    for i in range(n):
        k = safe_k[i]
        for e in range(k):
            f = e + 1 if e + 1 < k else 0
            ex = safe[i, 0, f] - safe[i, 0, e]
            ey = safe[i, 1, f] - safe[i, 1, e]
            L = math.sqrt(ex * ex + ey * ey)
            if L <= 1e-12:
                continue
            ax = ey / L
            ay = -ex / L
            b = ax * safe[i, 0, e] + ay * safe[i, 1, e]
            ok = True
            for t in range(hk[i]):
                if ax * hx[i, t] + ay * hy[i, t] > b:
                    ok = False
                    break
            if ok:
                raw[i, cnt[i], 0] = ax
                raw[i, cnt[i], 1] = ay
                raw[i, cnt[i], 2] = b
                cnt[i] += 1
    # Drop redundant half-planes: clip the box (in the robot's frame) by all of them.
    # Rows (0, 1) and (2, 3) of W are the two ping-pong polygons; ``cur`` is the current one.
    counts = np.zeros(n, dtype=np.int64)
    W = np.empty((4, H + 4))
    for i in range(n):
        ox = origin[i, 0]
        oy = origin[i, 1]
        R = reach[i] * 1.5 + 1.0
        W[0, 0] = -R
        W[1, 0] = -R
        W[0, 1] = R
        W[1, 1] = -R
        W[0, 2] = R
        W[1, 2] = R
        W[0, 3] = -R
        W[1, 3] = R
        k = np.int64(4)  # int64, not literals: see geometry._kernels.ZERO
        cur = ZERO
        for h in range(cnt[i]):
            b = raw[i, h, 2] - raw[i, h, 0] * ox - raw[i, h, 1] * oy
            kk = clip_halfplane(W, cur, k, raw[i, h, 0], raw[i, h, 1], b, W, 2 - cur)
            if kk == 0:
                k = 0
                break
            if kk > 0:
                k = kk
                cur = 2 - cur
        for h in range(cnt[i]):
            keep = k == 0
            b = raw[i, h, 2] - raw[i, h, 0] * ox - raw[i, h, 1] * oy
            for t in range(k):
                if raw[i, h, 0] * W[cur, t] + raw[i, h, 1] * W[cur + 1, t] - b >= -REDUNDANCY_TOLERANCE:
                    keep = True
                    break
            if keep:
                out[i, counts[i], 0] = raw[i, h, 0]
                out[i, counts[i], 1] = raw[i, h, 1]
                out[i, counts[i], 2] = raw[i, h, 2]
                counts[i] += 1
    return counts
