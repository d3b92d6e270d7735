"""The PWI map: float vs exact, inverse, known exact cases, symmetries, bad input."""

import random
from fractions import Fraction

import numpy as np
import pytest

from pwi_geom import (Protocol, exact_forward, exact_inverse, forward, inverse, itinerary)


def _random_points(n, seed=0):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    p[:, 1] = -np.abs(p[:, 1])
    return p


def _exact_random_points(n, seed=0):
    rng = random.Random(seed)
    return [(Fraction(rng.randint(-50, 50), 7), Fraction(-rng.randint(1, 50), 7), Fraction(rng.randint(-50, 50), 7))
            for _ in range(n)]


def _unit(v):
    f = np.array([float(x) for x in v])
    return f / np.linalg.norm(f)


@pytest.mark.parametrize("angles", [(57, 57), (75, 60), (45, 15), ("115/2", 33)])
def test_float_and_exact_maps_agree(angles):
    p = Protocol(*angles)
    for q in _exact_random_points(8, seed=hash(angles) % 1000):
        fx = _unit(exact_forward(q, p, 3))
        ff = forward(_unit(q), p, 3)[0]
        assert np.allclose(fx, ff, atol=1e-12)


@pytest.mark.parametrize("angles,G,sense", [((57, 57), 90, "paper"), ((75, 60), 60, "paper"),
                                            ((45, 45), 120, "right"), ((33, 71), 90, "right")])
def test_inverse_exact_and_float(angles, G, sense):
    p = Protocol(*angles, axis_angle=G, sense=sense)
    for q in _exact_random_points(6, seed=3):
        back = exact_inverse(exact_forward(q, p, 4), p, 4)
        # same ray: cross product exactly zero, positive dot
        K = p.field
        qq = tuple(K(x) for x in q)
        cr = (back[1] * qq[2] - back[2] * qq[1], back[2] * qq[0] - back[0] * qq[2], back[0] * qq[1] - back[1] * qq[0])
        assert all(c.is_zero() for c in cr)
        assert (back[0] * qq[0] + back[1] * qq[1] + back[2] * qq[2]).sign() > 0
    pts = _random_points(500)
    assert np.allclose(inverse(forward(pts, p, 5), p, 5), pts, atol=1e-10)


def test_9090_exact_structure():
    p = Protocol(90, 90)
    half_turn = np.diag([-1.0, 1.0, -1.0])  # about the vertical y axis
    pts = _random_points(1000, 1)
    assert np.allclose(forward(pts, p, 3), pts @ half_turn.T, atol=1e-12)
    assert np.allclose(forward(pts, p, 6), pts, atol=1e-12)
    assert not np.allclose(forward(pts, p, 2), pts, atol=1e-3)
    for q in _exact_random_points(5, 2):
        r = exact_forward(q, p, 6)
        K = p.field
        assert all((a - K(b)).is_zero() for a, b in zip(r, q))  # orthogonal matrices with 0/±1 entries


def test_itinerary_word_matches_float_pieces():
    p = Protocol(57, 57)
    q = (Fraction(3), Fraction(-5), Fraction(2))
    w = itinerary(q, p, 5)
    assert len(w) == 10 and set(w) <= {0, 1}
    x = _unit(q)[None]
    U, W = p.actions
    for k in range(10):
        act = (U, W)[k % 2]
        s = float(x[0] @ act.cut_normal)
        assert (0 if s > 0 else 1) == w[k]
        x = x @ (act.rotation.T if s > 0 else act.flipped.T)


def test_cut_point_is_owned_by_piece_1():
    p = Protocol(60, 60)
    # a point exactly on the U cut: rotation by -60 about z then half-turn
    K = p.field
    c = p.exact_actions[0]
    q = tuple(-K.cos_deg(60) * c.downstream[i] + c.sigma * K.sin_deg(60) * c.E[i] for i in range(3))
    assert itinerary(q, p, 1)[0] == 1
    # its image is on the rim, at the downstream end (x > 0)
    from pwi_geom.pwi_map import exact_action
    u = exact_action(q, p, "U")
    assert u[1].is_zero() and u[0].sign() > 0


def test_mirror_symmetries_orthogonal_axes():
    pts = _random_points(2000, 5)
    for tz, tx in [(57, 57), (75, 60), (45, 15)]:
        p = Protocol(tz, tx)
        Mx = np.diag([-1.0, 1.0, 1.0])
        Mz = np.diag([1.0, 1.0, -1.0])
        a = forward(pts @ Mx, p.mirror_x_protocol, 2) @ Mx
        b = forward(pts @ Mz, p.mirror_z_protocol, 2) @ Mz
        ref = forward(pts, p, 2)
        assert np.allclose(a, ref, atol=1e-9)
        assert np.allclose(b, ref, atol=1e-9)


def test_sense_right_equals_supplementary_angle_for_U():
    pts = _random_points(1000, 9)
    a = forward(pts, Protocol(57, 40, sense="right"), 3)
    b = forward(pts, Protocol(123, 40), 3)
    assert np.allclose(a, b, atol=1e-9)


def test_angles_reduced_mod_180_and_identity():
    pts = _random_points(100, 2)
    assert np.allclose(forward(pts, Protocol(237, -123), 2), forward(pts, Protocol(57, 57), 2))
    assert np.allclose(forward(pts, Protocol(180, 0), 3), pts)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "abc", None, True, "1/0"])
def test_bad_angles(bad):
    with pytest.raises((ValueError, TypeError), match="theta_z"):
        Protocol(bad, 57)


def test_bad_protocol_options():
    with pytest.raises(ValueError, match="sense"):
        Protocol(57, 57, sense="left")
    with pytest.raises(ValueError, match="axis_angle"):
        Protocol(57, 57, axis_angle=0)
    with pytest.raises(ValueError, match="axis_angle"):
        Protocol(57, 57, axis_angle=200)


def test_bad_points():
    p = Protocol(57, 57)
    with pytest.raises(ValueError, match="shape"):
        forward(np.zeros((4, 2)), p)
    with pytest.raises(ValueError, match="NaN"):
        forward(np.array([[np.nan, -1, 0]]), p)
    with pytest.raises(ValueError, match="unit sphere"):
        forward(np.array([[0.0, -0.5, 0.0]]), p)
    with pytest.raises(ValueError, match="lower hemisphere"):
        forward(np.array([[0.0, 1.0, 0.0]]), p)
    with pytest.raises(ValueError, match="iterations"):
        forward(np.array([[0.0, -1.0, 0.0]]), p, -1)
    with pytest.raises(ValueError, match="lower hemisphere"):
        exact_forward((0, 1, 0), p)
    with pytest.raises(ValueError, match="zero"):
        exact_forward((0, 0, 0), p)


def test_compiled_map_matches_numpy():
    from pwi_geom import forward_fast

    p = Protocol(57, 57)
    pts = _random_points(2000, 11)
    assert np.allclose(forward_fast(pts, p, 7), forward(pts, p, 7), atol=1e-12)
    assert np.allclose(forward_fast(pts, p, 7, parallel=False), forward(pts, p, 7), atol=1e-12)
