"""Atoms of f^n: area, disjointness and cover, words = itineraries, exactness."""

import math

import numpy as np
import pytest

from pwi_geom import Partition, Protocol, forward, predicate_stats, reset_predicate_stats


def _random_points(n, seed=0):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    p[:, 1] = -np.abs(p[:, 1])
    return p


def _float_words(p, pts, n):
    U, W = p.actions
    words = np.zeros((len(pts), 2 * n), dtype=np.int8)
    x = pts.copy()
    for k in range(2 * n):
        act = (U, W)[k % 2]
        s = x @ act.cut_normal
        one = s <= 0
        words[:, k] = one
        y = x @ act.rotation.T
        y[one] = x[one] @ act.flipped.T
        x = y
    return words


@pytest.mark.parametrize("angles,G,sense", [((57, 57), 90, "paper"), ((75, 60), 90, "paper"),
                                            ((38, 113), 90, "right"), ((45, 45), 60, "paper"),
                                            ((21, 84), 135, "right")])
def test_partition_invariants(angles, G, sense):
    p = Protocol(*angles, axis_angle=G, sense=sense)
    P = Partition(p)
    P.iterate(6)
    lo, hi = P.total_area_interval()
    assert lo <= 2 * math.pi <= hi and hi - lo < 1e-8
    pts = _random_points(3000, 1)
    N = np.array([[e.approx for e in a.poly.edges] + [a.poly.edges[0].approx] * (40 - a.poly.n_edges)
                  for a in P.atoms])
    inside = np.all(np.einsum("aek,nk->nae", N, pts) > 0, axis=2)
    counts = inside.sum(axis=1)
    assert np.all(counts == 1)  # disjoint and covering (generic points)
    # the atom containing a point has the point's itinerary as its word
    fw = _float_words(p, pts, 6)
    idx = inside.argmax(axis=1)
    words = np.array([a.word for a in P.atoms], dtype=np.int8)
    assert np.array_equal(words[idx], fw)
    # the accumulated rotation is f^6 on the atom
    img = forward(pts, p, 6)
    R = np.array([np.array(a.R).reshape(3, 3) for a in P.atoms])
    assert np.allclose(np.einsum("nij,nj->ni", R[idx], pts), img, atol=1e-10)
    # Monte Carlo areas agree with the certified areas
    areas = np.array([a.poly.area_sr for a in P.atoms])
    mc = np.bincount(idx, minlength=len(P.atoms)) / len(pts) * 2 * math.pi
    assert abs(mc.sum() - areas.sum()) < 1e-9
    assert np.max(np.abs(mc - areas)) < 0.15


def test_9090_partition_stays_four_quarters():
    reset_predicate_stats()
    P = Partition(Protocol(90, 90))
    for n in range(1, 9):
        P.step()
        assert len(P.atoms) == 4
        for a in P.atoms:
            lo, hi = a.poly.area_interval()
            assert lo <= math.pi / 2 <= hi and a.poly.n_edges == 3
    st = predicate_stats()
    assert st["exact"] > 0  # every cut runs exactly along old edges: decided exactly


def test_exact_rotation_matches_float():
    p = Protocol(57, 57)
    P = Partition(p)
    P.iterate(8)
    for a in P.atoms[::50]:
        Rx = P.exact_rotation(a)
        Rf = np.array([[float(x) for x in row] for row in Rx])
        assert np.allclose(Rf, np.array(a.R).reshape(3, 3), atol=1e-13)
        assert np.allclose(Rf @ Rf.T, np.eye(3), atol=1e-14)


def test_bad_min_area():
    with pytest.raises(ValueError, match="min_area"):
        Partition(Protocol(57, 57), min_area=-1.0)
    with pytest.raises(ValueError, match="iterations must"):
        Partition(Protocol(57, 57)).iterate(-2)


def test_exact_points_on_cuts_and_vertices_have_one_owner():
    """Points exactly on cut lines and atom vertices: at most one 2-D atom owns
    each (points on dropped lower-dimensional pieces own none), and the owner's
    word is the exact itinerary of the point."""

    for angles in [(57, 57), (90, 90), (90, 45), (60, 60)]:
        _check_owners(Protocol(*angles))


def _check_owners(p):
    from pwi_geom import itinerary

    P = Partition(p)
    P.iterate(3)
    K = p.field
    pts = [tuple(K(x) for x in q) for q in [(0, -1, 0), (1, -1, 0), (0, -1, 1), (1, -1, 1), (-1, -1, 1), (1, 0, 0)]]
    for a in P.atoms[::3]:
        for v in a.poly.vertices_exact():
            if v[1].sign() <= 0:
                pts.append(v)
    owned = 0
    for v in pts:
        owner = P.locate(v)
        if owner is not None:
            owned += 1
            assert owner.word == itinerary(v, p, 3)
        else:  # on a dropped lower-dimensional piece: no 2-D atom has its word
            assert itinerary(v, p, 3) not in {a.word for a in P.atoms}
    assert owned > 0


# -- the float fast paths of the cut: the same signs as orient --------------------------------------
def test_orient_vertices_and_float_side_of_all_agree_with_orient():
    """Random polygons (atoms of several protocols) against random cuts, and
    cuts through their vertices (exact zeros): orient_vertices gives orient's
    signs, and float_side_of_all says +-1 only when every sign is that."""
    from pwi_geom.predicates import LazyVec, float_side_of_all, orient, orient_vertices, vertex_crosses

    rng = np.random.default_rng(3)
    seen = {1: 0, -1: 0, 0: 0}
    for angles in ((57, 57), (30, 50), (45, 90)):
        part = Partition(Protocol(*angles))
        part.iterate(3)
        polys = [a.poly for a in part.atoms if a.poly.n_edges >= 3]
        K = part.protocol.field
        for poly in polys:
            E = poly.edges
            X = vertex_crosses(E)
            cuts = [LazyVec.from_exact(tuple(K(int(x)) for x in v))
                    for v in rng.integers(-3, 4, size=(4, 3)) if np.any(v)]
            cuts.append(LazyVec.from_exact(tuple(sum(E[i].exact[j] for i in (0, 1)) for j in range(3))))
            for n in cuts:
                ref = [orient(n, E[i], E[(i + 1) % len(E)]) for i in range(len(E))]
                assert orient_vertices(n, E, X) == ref
                s = float_side_of_all(n.approx, n.err, X)
                seen[s] += 1
                if s:
                    assert set(ref) == {s}
    assert min(seen.values()) > 0


def test_exact_rotations_equal_the_plain_matrix_products():
    """The sparse, once-reduced products of ExactRotations equal matmul of the pieces."""
    from pwi_geom.exact_linalg import matmul
    from pwi_geom.partition import ExactRotations

    rng = np.random.default_rng(5)
    for prot in (Protocol(11, 61), Protocol(45, 45, axis_angle=60), Protocol("acos(1/3)", 50, axis_angle=30)):
        rot = ExactRotations(prot)
        for _ in range(3):
            word = tuple(int(b) for b in rng.integers(0, 2, size=12))
            R = rot.identity
            for j, b in enumerate(word):
                R = matmul(rot.pieces[j % 2][b], R)
            assert rot(word) == R
