"""The public :func:`encircle.oa_ecbvc_cells`: a list of obstacles, a packed set and a
list changed in place all give the cells of the obstacles as they are at the call."""

import numpy as np
import pytest

import encircle
from encircle.geometry.obstacles import pack_obstacles

PURSUERS = np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 3.5]])
EVADER = np.array([2.0, 1.0])
KW = {"pursuer_radius": 0.15, "evader_radius": 0.15, "world": [-10.0, -10.0, 10.0, 10.0]}


def _square(x, y, h=0.5):
    return np.array([[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]])


def _same(a, b):
    (ca, ga), (cb, gb) = a, b
    assert len(ca) == len(cb)
    for p, q in zip(ca, cb):
        np.testing.assert_array_equal(p, q)
    np.testing.assert_array_equal(ga, gb)


def test_list_set_and_repeated_list_agree_bit_for_bit():
    obstacles = [_square(2.0, -1.2), _square(4.5, 2.5), _square(-1.0, 2.0)]
    packed = pack_obstacles(obstacles)
    first = encircle.oa_ecbvc_cells(PURSUERS, EVADER, obstacles, **KW)
    _same(first, encircle.oa_ecbvc_cells(PURSUERS, EVADER, packed, **KW))
    _same(first, encircle.oa_ecbvc_cells(PURSUERS, EVADER, obstacles, **KW))
    _same(first, encircle.oa_ecbvc_cells(PURSUERS, EVADER, [o.tolist() for o in obstacles], **KW))
    _same(first, encircle.oa_ecbvc_cells(PURSUERS, EVADER, tuple(obstacles), **KW))


def test_an_obstacle_moved_in_place_is_packed_again():
    obstacles = [_square(2.0, -1.2), _square(4.5, 2.5)]
    before = encircle.oa_ecbvc_cells(PURSUERS, EVADER, obstacles, **KW)
    obstacles[0] += np.array([0.0, 0.6])  # the same array object, new vertices
    after = encircle.oa_ecbvc_cells(PURSUERS, EVADER, obstacles, **KW)
    fresh = encircle.oa_ecbvc_cells(PURSUERS, EVADER, pack_obstacles([o.copy() for o in obstacles]), **KW)
    _same(after, fresh)
    assert not np.array_equal(before[1], after[1])


def test_float32_and_float64_lists_are_not_confused():
    a = [_square(2.0, -1.25)]  # exact in float32 too
    b = [_square(2.0, -1.25).astype(np.float32)]
    _same(encircle.oa_ecbvc_cells(PURSUERS, EVADER, a, **KW), encircle.oa_ecbvc_cells(PURSUERS, EVADER, b, **KW))


def test_cells_are_independent_arrays_of_shape_k_by_2():
    cells, centroids = encircle.oa_ecbvc_cells(PURSUERS, EVADER, [_square(2.0, -1.2)], **KW)
    assert centroids.shape == (4, 2) and all(c.ndim == 2 and c.shape[1] == 2 for c in cells)
    cells[0][:] = 0.0
    assert np.all(cells[1] != 0.0) or cells[1].size == 0


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_bad_radii_are_rejected(bad):
    with pytest.raises(ValueError, match="pursuer_radius"):
        encircle.oa_ecbvc_cells(PURSUERS, EVADER, pursuer_radius=bad)
    with pytest.raises(ValueError, match="evader_radius"):
        encircle.oa_ecbvc_cells(PURSUERS, EVADER, evader_radius=bad)
