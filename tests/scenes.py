"""Random scenes for tests: crowded forests, near-contact starts, far from the origin.

Every scene comes from one ``numpy.random.Generator``, so a seed gives the same scene.
"""

from __future__ import annotations

import math

import numpy as np

from encircle.geometry import signed_distance
from encircle.world.builtin import random_convex_polygon
from encircle.world.scenario import Box, Scenario, Team, validate


def _ray_to_clearance(poly, centre, direction, clearance):
    """The point on the ray centre + t·direction whose distance to ``poly`` is ``clearance``."""
    lo, hi = 0.0, 1.0
    while signed_distance(poly, centre + hi * direction) < clearance:
        hi *= 2.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if signed_distance(poly, centre + mid * direction) < clearance:
            lo = mid
        else:
            hi = mid
    return centre + hi * direction


def random_scene(
    rng: np.random.Generator,
    n: int,
    m: int,
    *,
    origin=(0.0, 0.0),
    side: float = 12.0,
    near_contact: bool = True,
    radius_range=(0.1, 0.3),
    max_time: float = 4.0,
    clearance: float = 0.0,
    evaders: int = 1,
) -> Scenario:
    """n pursuers, m obstacles and an evader (``evaders`` of them) in a ``side``-metre
    square at ``origin``.

    With ``near_contact``, some pursuers start a hair (≤ 1e-7 m) outside an obstacle's
    buffer or another pursuer's, the hardest starts for the guarantee; so do some
    evaders next to another evader. ``clearance`` [m] widens every pursuer's buffer for
    the placement (the radii stay as drawn).
    """
    ox, oy = origin
    true_radii = rng.uniform(*radius_range, size=n)
    radii = true_radii + clearance
    r_e = 0.15
    obstacles: list[np.ndarray] = []
    centres: list[np.ndarray] = []
    tries = 0
    while len(obstacles) < m and tries < 20 * m + 100:
        tries += 1
        r = rng.uniform(0.3, 1.0)
        c = rng.uniform([ox + r, oy + r], [ox + side - r, oy + side - r])
        if centres and (np.hypot(*(np.array(centres) - c).T) - 0.0).min() < 2.0 * r + 0.05:
            continue
        obstacles.append(random_convex_polygon(rng, c, r))
        centres.append(c)

    def free(p, r, placed, placed_r):
        if any(signed_distance(o, p) < r for o in obstacles):
            return False
        return all(math.hypot(*(p - q)) >= r + rq for q, rq in zip(placed, placed_r))

    P: list[np.ndarray] = []
    for i in range(n):
        for _ in range(2000):
            mode = rng.uniform()
            if near_contact and obstacles and mode < 0.3:
                o = int(rng.integers(len(obstacles)))
                ang = rng.uniform(0, 2 * math.pi)
                p = _ray_to_clearance(
                    obstacles[o], centres[o], np.array([math.cos(ang), math.sin(ang)]), radii[i] + rng.uniform(0, 1e-7)
                )
            elif near_contact and P and mode < 0.55:
                j = int(rng.integers(len(P)))
                ang = rng.uniform(0, 2 * math.pi)
                gap = radii[i] + radii[j] + rng.uniform(0, 1e-7)
                p = P[j] + gap * np.array([math.cos(ang), math.sin(ang)])
            else:
                p = rng.uniform([ox, oy], [ox + side, oy + side])
            if free(p, radii[i], P, radii[:i]):
                P.append(p)
                break
        else:
            raise RuntimeError("could not place a pursuer")
    Pa = np.array(P)
    if evaders > 1:
        return _several_evaders(rng, Pa, true_radii, obstacles, evaders, origin, side, near_contact, max_time)
    for _ in range(5000):
        e = rng.uniform([ox + 1, oy + 1], [ox + side - 1, oy + side - 1])
        if np.hypot(*(Pa - e).T).min() > 1.2 and all(signed_distance(o, e) >= r_e for o in obstacles):
            break
    else:
        raise RuntimeError("could not place the evader")
    world = Box(ox - 5.0, oy - 5.0, ox + side + 5.0, oy + side + 5.0)
    sc = Scenario(
        name="random",
        dt=0.1,
        max_time=max_time,
        capture_radius=1.0,
        world=world,
        pursuers=Team(Pa, true_radii, float(rng.uniform(0.5, 1.5))),
        evader=Team(e[None, :], np.array([r_e]), float(rng.uniform(0.5, 1.2))),
        obstacles=tuple(obstacles),
    )
    return validate(sc)


def _several_evaders(rng, P, radii, obstacles, count, origin, side, near_contact, max_time) -> Scenario:
    """The scene of :func:`random_scene` with ``count`` evaders (radii 0.1–0.3 m), some a
    hair outside another evader's disc."""
    ox, oy = origin
    r_e = rng.uniform(0.1, 0.3, size=count)
    E: list[np.ndarray] = []
    for k in range(count):
        for _ in range(5000):
            if near_contact and E and rng.uniform() < 0.5:
                j = int(rng.integers(len(E)))
                ang = rng.uniform(0, 2 * math.pi)
                e = E[j] + (r_e[k] + r_e[j] + rng.uniform(0, 1e-7)) * np.array([math.cos(ang), math.sin(ang)])
            else:
                e = rng.uniform([ox + 1, oy + 1], [ox + side - 1, oy + side - 1])
            clear = np.hypot(*(P - e).T).min() > 1.2 and all(signed_distance(o, e) >= r_e[k] for o in obstacles)
            if clear and all(math.hypot(*(e - q)) >= r_e[k] + r_e[j] for j, q in enumerate(E)):
                E.append(e)
                break
        else:
            raise RuntimeError("could not place an evader")
    sc = Scenario(
        name="random-several",
        dt=0.1,
        max_time=max_time,
        capture_radius=1.0,
        world=Box(ox - 5.0, oy - 5.0, ox + side + 5.0, oy + side + 5.0),
        pursuers=Team(P, radii, float(rng.uniform(0.5, 1.5))),
        evader=Team(np.array(E), r_e, float(rng.uniform(0.5, 1.2))),
        obstacles=tuple(obstacles),
        end=str(rng.choice(["all-captured", "count"])),
    )
    return validate(sc)
