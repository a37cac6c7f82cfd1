"""The compiled layout sampler (encircle.world.sampler) draws the layouts the numpy
rejection samplers drew, seed for seed: the reference below is those samplers as they
were written in numpy before the sampler was compiled (an independent implementation)."""

import math

import numpy as np
import pytest

from encircle.errors import InputError
from encircle.world import load_scenario
from encircle.world.builtin import SIM, layout_recipe
from encircle.world.sampler import Recipe, draw_layout


def _reference_polygon(rng, centre, radius, k_min=3, k_max=6):
    k = int(rng.integers(k_min, k_max + 1))
    while True:
        ang = np.sort(rng.uniform(0, 2 * math.pi, k))
        gaps = [*np.diff(ang).tolist(), ang[0] + 2 * math.pi - ang[-1]]
        if min(gaps) > 0.35 and max(gaps) < math.pi - 0.2:
            break
    return np.column_stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang)])


def _reference_place(rng, lo, hi, n, radius, e_lo, e_hi, rc):
    while True:
        P = rng.uniform(lo, hi, size=(n, 2))
        e = rng.uniform(e_lo, e_hi, size=2)
        d = np.hypot(*(P[:, None] - P[None]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        if d.min() >= 2 * radius + 0.1 and np.hypot(*(P - e).T).min() > rc + 0.1:
            return P, e[None]


def _reference_several(rng, lo, hi, n, m, radius, rc, gap):
    while True:
        P = rng.uniform(lo, hi, size=(n, 2))
        E = rng.uniform(lo, hi, size=(m, 2))
        d = np.hypot(*(P[:, None] - P[None]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        de = np.hypot(*(E[:, None] - E[None]).transpose(2, 0, 1))
        np.fill_diagonal(de, np.inf)
        reach = np.hypot(*(P[:, None] - E[None]).transpose(2, 0, 1))
        if d.min() >= 2 * radius + 0.1 and de.min() >= gap and reach.min() > rc + 0.1:
            return P, E


def _reference_scatter(rng, count, robots, clearance, r_range):
    polys, centres, radii = [], [], []
    while len(polys) < count:
        r = rng.uniform(*r_range)
        c = rng.uniform([r, r], [20.0 - r, 20.0 - r])
        if np.hypot(*(robots - c).T).min() < r + clearance:
            continue
        if centres and (np.hypot(*(np.array(centres) - c).T) - np.array(radii)).min() < r + 0.3:
            continue
        polys.append(_reference_polygon(rng, c, r))
        centres.append(c)
        radii.append(r)
    return polys


def _reference(name, seed, **params):
    return _reference_on(np.random.default_rng(seed), name, **params)


def _reference_on(rng, name, obstacles=16, pursuers=4, evaders=2):
    radius, rc = SIM["radius"], SIM["capture_radius"]
    if name == "forest-random":
        P = np.array([[3.0, 3.0], [5.0, 2.5], [2.5, 5.5], [7.0, 3.5], [4.5, 6.5], [8.5, 1.5], [1.5, 8.5]])
        E = np.array([[11.5, 11.0]])
        return P, E, _reference_scatter(rng, obstacles, np.vstack([P, E]), 0.6, (0.5, 1.1))
    if name == "multi-fig5":
        P, E = _reference_several(rng, 7.0, 13.0, pursuers, evaders, radius, rc, 2.0)
    else:
        P, E = _reference_place(rng, 10.0, 15.0, pursuers, radius, 10.0, 15.0, rc)
    count = 0 if name == "open" else obstacles
    return P, E, _reference_scatter(rng, count, np.vstack([P, E]), radius + 0.25, (0.4, 1.0))


CASES = [
    ("fig5", {"obstacles": 16, "pursuers": 4}),
    ("fig5", {"obstacles": 40, "pursuers": 7}),
    ("open", {"pursuers": 4}),
    ("forest-random", {"obstacles": 16}),
    ("large-world", {"obstacles": 16, "pursuers": 4}),
    ("multi-fig5", {"obstacles": 16, "pursuers": 6, "evaders": 3}),
]


@pytest.mark.parametrize(("name", "params"), CASES)
def test_builders_draw_the_numpy_samplers_layouts(name, params):
    for seed in range(60):
        sc = load_scenario(name, seed=seed, **params)
        P, E, obstacles = _reference(name, seed, **params)
        assert np.array_equal(sc.pursuers.positions, P), (name, seed)
        assert np.array_equal(sc.evader.positions, E), (name, seed)
        assert len(sc.obstacles) == len(obstacles)
        for a, b in zip(sc.obstacles, obstacles):
            assert np.array_equal(a, b), (name, seed)


@pytest.mark.parametrize(("name", "params"), CASES)
def test_recipe_is_the_builders_draw_and_leaves_the_generator_where_numpy_would(name, params):
    recipe = layout_recipe(name, params)
    assert recipe is not None
    for seed in (3, 17):
        rng = np.random.default_rng(seed)
        P, E, obstacles = draw_layout(recipe, rng)
        sc = load_scenario(name, seed=seed, **params)
        assert np.array_equal(P, sc.pursuers.positions) and np.array_equal(E, sc.evader.positions)
        assert all(np.array_equal(a, b) for a, b in zip(obstacles, sc.obstacles))
        ref = np.random.default_rng(seed)
        _reference_on(ref, name, **params)
        assert rng.random() == ref.random()


def test_a_layout_that_cannot_fit_is_one_clear_error():
    crowded = Recipe(0, 32, 1, 0, (0.0, 0.0, 20.0, 20.0), lo=10.0, hi=10.5, evader_lo=10.0, evader_hi=10.5, radius=0.15)
    with pytest.raises(InputError, match="cannot place 32 pursuers"):
        draw_layout(crowded, np.random.default_rng(0))
    full = Recipe(2, 1, 1, 64, (0.0, 0.0, 3.0, 3.0), fixed=((0.5, 0.5), (2.5, 2.5)), clearance=0.6, r_lo=0.5, r_hi=1.1)
    with pytest.raises(InputError, match="cannot fit 64 obstacles"):
        draw_layout(full, np.random.default_rng(0))


def test_only_seeded_families_have_a_recipe():
    assert layout_recipe("forest", {}) is None and layout_recipe("tunnel", {}) is None
    with pytest.raises(InputError, match="fig5"):
        layout_recipe("fig5", {"obstacle": 3})


def test_the_compiled_default_rng_draws_numpys_streams():
    from numba import njit

    from encircle.world.pcg64 import integers, seeded, uniform

    @njit
    def draws(seed, count):
        s = seeded(seed)
        out = np.empty((count, 2))
        for i in range(count):
            out[i, 0] = integers(s, 3, 7)
            out[i, 1] = uniform(s, -2.0, 5.0)
        return out

    for seed in [0, 1, 2, 99, 2**31 - 1, 2**32, 2**40 + 3, 2**63 - 1]:
        rng = np.random.default_rng(seed)
        want = np.array([[rng.integers(3, 7), rng.uniform(-2.0, 5.0)] for _ in range(200)])
        np.testing.assert_array_equal(draws(seed, 200), want)
