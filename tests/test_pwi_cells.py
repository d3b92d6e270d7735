"""Cells: known exact cases, agreement with the float map, maximality."""

import math
from fractions import Fraction

import numpy as np
import pytest
import sympy

from pwi_geom import Protocol, forward, half_map
from pwi_geom.cells import CellSearch, coverage_upper, find_cells


@pytest.fixture(scope="module")
def cells5757():
    return find_cells(Protocol(57, 57), max_period=12, min_area=1e-4)


def _disc_points(cell, n, frac, rng):
    c = cell.center_float
    a = np.cross(c, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(c, a)
    t = rng.uniform(0, 2 * np.pi, n)
    r = cell.radius_rad * frac
    return np.cos(r) * c + np.sin(r) * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b)


def test_9090_quarters_exact():
    cs = find_cells(Protocol(90, 90), max_period=6)
    assert len(cs) == 4
    for c in cs:
        assert c.period == 2 and c.shape == "polygon" and c.rotation_order == 3
        assert abs(abs(c.rotation_deg) - 120) < 1e-9
        lo, hi = c.area_interval_sr
        assert lo <= math.pi / 2 <= hi and hi - lo < 1e-12
        assert sympy.simplify(c.sympy_area() - sympy.pi / 2) == 0
        assert sympy.simplify(sympy.Abs(c.sympy_rotation_angle()) - 2 * sympy.pi / 3) == 0
        v = c.sympy_center()
        assert all(sympy.simplify(abs(x) - 1 / sympy.sqrt(3)) == 0 for x in v)
    assert len({c.orbit for c in cs}) == 2  # f maps each quarter onto the opposite one
    assert coverage_upper(cs) < 1e-12


def test_5757_two_orbits_of_three_period3_discs(cells5757):
    small = [c for c in cells5757 if c.period <= 3]
    assert len(small) == 6
    assert all(c.period == 3 and c.shape == "disc" for c in small)
    orbits = {}
    for c in small:
        orbits.setdefault(c.orbit, []).append(c)
    assert sorted(len(v) for v in orbits.values()) == [3, 3]
    # same radius on an orbit, both orbits mirror images (S o U symmetry)
    radii = {round(c.radius_rad, 12) for c in small}
    assert len(radii) == 1
    assert 13 < small[0].radius_deg < 15


def test_cells_are_invariant_under_float_map(cells5757):
    rng = np.random.default_rng(0)
    by_orbit = {}
    for c in cells5757:
        by_orbit.setdefault(c.orbit, []).append(c)
    for c in cells5757:
        pts = _disc_points(c, 200, 0.98, rng) if c.shape == "disc" else None
        if pts is None:
            continue
        # f maps the cell into another member of its orbit
        img = forward(pts, Protocol(57, 57), 1)
        members = by_orbit[c.orbit]
        assert any(np.all(m.contains(img)) for m in members)
        # f^p maps the cell onto itself, rotating by rotation_deg about the centre
        back = forward(pts, Protocol(57, 57), c.period)
        assert np.all(c.contains(back))
        d0 = pts @ c.center_float
        assert np.allclose(back @ c.center_float, d0, atol=1e-9)
        # rotation angle about the centre
        u = pts - d0[:, None] * c.center_float
        v = back - (back @ c.center_float)[:, None] * c.center_float
        ang = np.degrees(np.arctan2(np.einsum("ij,ij->i", np.cross(u, v), np.broadcast_to(c.center_float, u.shape)),
                                    np.einsum("ij,ij->i", u, v)))
        assert np.allclose(ang, c.rotation_deg, atol=1e-6)


def test_disc_radius_is_maximal(cells5757):
    """Points just outside the disc leave the cell's itinerary within one period."""
    p = Protocol(57, 57)
    rng = np.random.default_rng(1)
    for c in cells5757[:6]:
        pts = _disc_points(c, 4000, 1.02, rng)
        pts = pts[pts[:, 1] < 0]
        after = forward(pts, p, c.period)
        moved = np.abs(after @ c.center_float - pts @ c.center_float) > 1e-9
        # an isometry of the cell keeps the distance to the centre; a point that
        # took another branch generically does not
        assert moved.any()
        inner = _disc_points(c, 4000, 0.999, rng)
        after = forward(inner, p, c.period)
        assert np.allclose(after @ c.center_float, inner @ c.center_float, atol=1e-9)


def test_orbit_radius_matches_distance_along_orbit(cells5757):
    """Independent check of the radius: min distance to cuts and rim along the
    orbit, half steps included (float)."""
    p = Protocol(57, 57)
    U, W = p.actions
    for c in cells5757[:6]:
        q = c.center_float[None, :]
        d = []
        for _ in range(c.period):
            for act in (U, W):
                d += [abs(float(q[0] @ act.cut_normal)), abs(float(q[0, 1]))]
                q = q @ (act.rotation.T if q[0] @ act.cut_normal > 0 else act.flipped.T)
        assert math.isclose(math.asin(min(d)), c.radius_rad, rel_tol=1e-9)


def test_symmetry_S_o_U_maps_A_to_B(cells5757):
    p = Protocol(57, 57)
    S = np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0]], float)
    small = [c for c in cells5757 if c.period == 3]
    o0 = [c for c in small if c.orbit == small[0].orbit]
    others = [c for c in small if c.orbit != small[0].orbit]
    for c in o0:
        img = half_map(c.center_float[None], p) @ S.T
        assert any(np.allclose(img[0], d.center_float, atol=1e-12) for d in others)
        # the half map alone sends A onto the mirror image S(B), not onto B
        h = half_map(c.center_float[None], p)[0]
        assert not any(np.allclose(h, d.center_float, atol=1e-6) for d in others)


def test_completeness_statement_and_pruning():
    s = CellSearch(Protocol(57, 57), max_period=20, min_area=1e-3)
    cs = s.run()
    s0 = CellSearch(Protocol(57, 57), max_period=20, min_area=0.0)
    cs0 = s0.run()
    big0 = {c.word for c in cs0 if c.area_interval_sr[0] >= 1e-3}
    assert big0 <= {c.word for c in cs}
    assert s.partition.n_pruned > 0


def test_bad_limits():
    with pytest.raises(ValueError, match="max_period"):
        find_cells(Protocol(57, 57), max_period=0)
    with pytest.raises(ValueError, match="min_area"):
        find_cells(Protocol(57, 57), max_period=3, min_area=-1)
    with pytest.raises(ValueError, match="min_area"):
        find_cells(Protocol(57, 57), max_period=3, min_area=float("nan"))


def test_symbolic_disc_radius_and_area(cells5757):
    c = cells5757[0]
    r = c.sympy_radius()
    a = c.sympy_area()
    assert abs(float(sympy.N(r, 30)) - c.radius_rad) < 1e-12
    lo, hi = c.radius_interval
    assert lo <= c.radius_rad <= hi and hi - lo < 1e-14
    assert abs(float(sympy.N(a, 30)) - c.area_sr) < 1e-12
    # radius closed form: sin^2 r is an element of the field, positive and < 1
    assert 0 < c.radius_sin2.sign() and (c.radius_sin2 - 1).sign() < 0


def test_coverage_history_decreases():
    s = CellSearch(Protocol(57, 57), max_period=15, min_area=1e-4)
    s.run()
    cov = [h[2] for h in s.history]
    assert all(b <= a for a, b in zip(cov, cov[1:]))
    assert cov[0] == pytest.approx(1.0) and cov[-1] < 0.8


from hypothesis import given, settings, strategies as st


@settings(max_examples=8, deadline=None)
@given(st.integers(1, 179), st.integers(1, 179), st.sampled_from([90, 60, 120]), st.sampled_from(["paper", "right"]))
def test_random_protocol_cells_are_invariant(tz, tx, G, sense):
    p = Protocol(tz, tx, axis_angle=G, sense=sense)
    cs = find_cells(p, max_period=4, min_area=1e-3)
    rng = np.random.default_rng(0)
    for c in cs:
        if c.shape == "disc":
            pts = _disc_points(c, 50, 0.95, rng)
        else:
            V = c.vertices_float()
            w = rng.dirichlet(np.ones(len(V)), 50)
            pts = w @ V + 1e-3 * c.center_float
            pts /= np.linalg.norm(pts, axis=1)[:, None]
        pts = pts[pts[:, 1] < 0]
        back = forward(pts, p, c.period)
        assert np.all(c.contains(back))


@pytest.mark.parametrize("angles,expect", [((90, 0), [(2, math.pi)] * 2), ((0, 0), [(1, 2 * math.pi)]),
                                           ((60, 0), [(3, 2 * math.pi / 3)] * 3), ((0, 90), [(2, math.pi)] * 2)])
def test_identity_actions_give_polygon_cells(angles, expect):
    cs = find_cells(Protocol(*angles), max_period=4)
    got = sorted((c.period, round(c.area_sr, 12)) for c in cs)
    assert got == sorted((p, round(a, 12)) for p, a in expect)
    assert all(c.rotation_order == 1 and c.shape == "polygon" for c in cs)
    assert coverage_upper(cs) < 1e-12


def test_rotation_axis_kinds_and_orders():
    """The half-turn and finite-order branches on matrices built exactly."""
    from pwi_geom.cells import _possible_orders, rotation_axis
    from pwi_geom.field import RealCyclotomicField
    from pwi_geom.exact_linalg import matmul

    K = RealCyclotomicField(4)
    a = (K(1), K(-1), K(1))  # axis (1,-1,1)/sqrt 3: R = (2/3) a a^T - I is rational
    H = tuple(tuple(K(Fraction(2, 3)) * a[i] * a[j] - (1 if i == j else 0) for j in range(3)) for i in range(3))
    kind, v = rotation_axis(H)
    assert kind == "halfturn"
    assert all((v[i] * a[(i + 1) % 3] - v[(i + 1) % 3] * a[i]).is_zero() for i in range(3))  # v parallel to a
    I = tuple(tuple(K(1 if i == j else 0) for j in range(3)) for i in range(3))
    assert rotation_axis(I) == ("identity", None)
    assert rotation_axis(matmul(H, H))[0] == "identity"
    # a rotation by 120 degrees about (1,1,1): cyclic permutation, order 3
    P = tuple(tuple(K(1 if j == (i + 2) % 3 else 0) for j in range(3)) for i in range(3))
    kind, w = rotation_axis(P)
    assert kind == "generic" and len({float(x) for x in w}) == 1
    s = CellSearch(Protocol(90, 90), max_period=1)
    assert s._finite_order(P, I, (P[0][0] + P[1][1] + P[2][2] - 1) / 2, 1, w)[0] == 3
    # orders possible in Q(cos 2pi/120): include 3, 5, 8, 24 but not 7 or 9
    orders = _possible_orders(120, 16)
    assert {3, 5, 8, 24, 120} <= set(orders) and not {7, 9, 11} & set(orders)


@pytest.mark.parametrize("angles", [(0, 0), (90, 0), (90, 90), (60, 0)])
def test_polygon_cell_boundaries_lie_on_the_cell(angles):
    """Boundary points for plotting: on the closed cell, on some edge, closed loop;
    covers the hemisphere (no vertex) and lunes (antipodal vertices)."""
    for c in find_cells(Protocol(*angles), max_period=4):
        b = c.boundary_float(200)
        assert np.all(np.isfinite(b)) and np.allclose(np.linalg.norm(b, axis=1), 1)
        N = np.array([e.approx for e in c.polygon.edges])
        d = b @ N.T
        assert np.all(d > -1e-9)                      # inside the closed polygon
        assert np.all(np.min(np.abs(d), axis=1) < 1e-9)  # on an edge
        assert np.allclose(b[0], b[-1])


# -- the orbit's cells carried from its first cell ------------------------------------------------
def _cell_fields(c):
    d = c.to_dict()
    d["center_exact"] = tuple(str(x.p) for x in c.center)
    d["rotation_cos_exact"] = str(c.rotation_cos.p)
    d["radius_sin2"] = None if c.radius_sin2_ratio is None else str(c.radius_sin2.p)
    d["polygon_normals"] = (None if c.polygon is None else
                            sorted(str(tuple(str(x.p) for x in e.exact)) for e in c.polygon.edges))
    return d


@pytest.mark.parametrize("angles, G, P, A", [((57, 57), 90, 12, 1e-4), ((45, 45), 60, 10, 1e-4),
                                             ((30, 50), 30, 9, 1e-4), ((90, 90), 90, 3, 0.0),
                                             (("acos(1/3)", "acos(1/3)"), 60, 6, 0.0)])
def test_carried_cells_equal_the_direct_computation(angles, G, P, A):
    """The cells of an orbit carried by f^s from its first cell are the cells the
    atom-by-atom computation finds: same words, exact centres, exact rotation cosines,
    radii (sin^2 r as a field element), areas, and the same polygons (normals up to
    scale); and carrying is what happened (not a vacuous comparison)."""
    prot = Protocol(*angles, axis_angle=G)
    fast = CellSearch(prot, max_period=P, min_area=A)
    fast.run()
    slow = CellSearch(prot, max_period=P, min_area=A)
    slow._carry_orbits = False
    slow.run()
    assert fast.cells_shifted > 0 and slow.cells_shifted == 0
    assert fast.candidates_exact + fast.cells_shifted == slow.candidates_exact
    a, b = fast.sorted_cells(), slow.sorted_cells()
    assert [c.word for c in a] == [c.word for c in b]
    for x, y in zip(a, b):
        fx, fy = _cell_fields(x), _cell_fields(y)
        if x.polygon is not None:   # same normals up to a positive factor
            assert all(any(_same_ray(m, n) for n in y.polygon.edges) for m in x.polygon.edges)
            fx.pop("polygon_normals"), fy.pop("polygon_normals")
        if fx != fy:  # areas may differ in the last ulp of the enclosure, nothing else
            lo = max(fx["area_interval_sr"][0], fy["area_interval_sr"][0])
            hi = min(fx["area_interval_sr"][1], fy["area_interval_sr"][1])
            assert lo <= hi
            for f in (fx, fy):
                f.pop("area_interval_sr"), f.pop("area_sr")
            assert fx == fy


def _same_ray(m, n):
    from pwi_geom.predicates import exact_cross, side

    return all(x.is_zero() for x in exact_cross(m.exact, n.exact)) and side(m, n) > 0

