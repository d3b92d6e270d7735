"""Exceptional set: isometry invariance of length, avoidance of cells, exact arcs."""

import math

import numpy as np
import pytest

from pwi_geom import Protocol, exceptional_set, find_cells


@pytest.mark.parametrize("angles", [(57, 57), (45, 45), (75, 60)])
def test_arcs_avoid_cells_and_keep_length(angles):
    p = Protocol(*angles)
    ex = exceptional_set(p, 30)
    # each image of a cut (length pi) keeps its length: f is an isometry on pieces
    total = sum(a.length() for a in ex["blue"])
    assert math.isclose(total, math.pi * 31, rel_tol=1e-9)
    total_r = sum(a.length() for a in ex["red"])
    assert math.isclose(total_r, math.pi * 30, rel_tol=1e-9)
    cells = find_cells(p, max_period=9, min_area=1e-4)
    assert cells
    for col in ("blue", "red"):
        pts = np.concatenate([a.sample(6) for a in ex[col]])
        assert np.all(pts[:, 1] <= 1e-12)
        for c in cells:
            assert not np.any(c.contains(pts))


def test_exact_endpoints_lie_on_their_circle():
    p = Protocol(57, 57)
    ex = exceptional_set(p, 5)
    from pwi_geom.predicates import exact_dot
    for a in ex["blue"][::7]:
        P, Q, g = a.exact()
        assert exact_dot(P, g).is_zero() and exact_dot(Q, g).is_zero()


def test_bad_iterations():
    with pytest.raises(ValueError, match="iterations"):
        exceptional_set(Protocol(57, 57), -1)


def test_float_tracers_avoid_cells():
    from pwi_geom import exceptional_points

    p = Protocol(57, 57)
    ex = exceptional_points(p, 200, 300, seed=1)
    assert ex["blue"].shape == (201, 300, 3) and ex["red"].shape == (200, 300, 3)
    cells = find_cells(p, max_period=3)
    for col in ("blue", "red"):
        pts = ex[col].reshape(-1, 3).astype(float)
        for c in cells:
            # float32 storage: allow points within 1e-6 of the boundary
            d = pts @ c.center_float
            assert not np.any(d > np.cos(c.radius_rad) + 1e-6)
    with pytest.raises(ValueError, match="n_seeds"):
        exceptional_points(p, 10, 0)
