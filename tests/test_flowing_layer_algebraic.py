"""The flowing-layer model at algebraic angles (issue 17: "the float and compiled
maps, the flowing-layer model and the diffusion studies accept the same
protocols (the floats of the exact values)").

Three independent references: an algebraic text whose value is a rational
number of degrees is that protocol bit for bit; the map at ``acos(1/3)`` equals
the flows of the same axes run for ``math.acos(1/3)`` (a float computed here,
not by the library); and nearby rational protocols converge to it linearly in
the angle difference.  The island finder's orbits are checked against the
exchange symmetry of theta_z = theta_x protocols."""

import math
from fractions import Fraction

import numpy as np
import pytest

import flowing_layer as fl
from flowing_layer.model import FlowModel
from pwi_geom import Protocol, forward

T = math.acos(1 / 3)  # radians, independent of the library's parser and fields
RIGHT60 = ("acos(1/3)", "acos(1/3)", 60, "right")


def _ball(n=300, seed=7, r=0.95):
    q = np.random.default_rng(seed).normal(size=(n, 3))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[:, 1] = -np.abs(q[:, 1])
    return r * q


def _exchange_mirror(p):
    """Reflection in the vertical plane swapping the downstream ends of U and W (tests/test_atlas_symmetry.py)."""
    d_u, d_w = (np.asarray(a.downstream, float) for a in p.actions)
    b = (d_u - d_w) / np.linalg.norm(d_u - d_w)
    return np.eye(3) - 2 * np.outer(b, b)


# -- algebraic texts of rational angles: the rational protocol, bit for bit ----------------
@pytest.mark.parametrize("alg, rat", [
    (("acos(1/2)", 57), (60, 57)),
    (("asin(-1/2)", "atan(1)", "acos(1/2)", "right"), (150, 45, 60, "right")),
])
def test_rational_valued_texts_give_the_rational_map_bit_for_bit(alg, rat):
    pa, pr = Protocol(*alg), Protocol(*rat)
    assert pa == pr and repr(pa) != repr(pr)  # equal by value, printed as written
    # models built from each protocol (not the shared cache of flow_model)
    ma, mr = FlowModel(pa, 0.15), FlowModel(pr, 0.15)
    assert ma.protocol is pa and mr.protocol is pr
    assert np.array_equal(ma.frames, mr.frames) and np.array_equal(ma.theta, mr.theta)
    q = _ball()
    for n in (1, 7):
        assert np.array_equal(ma.map(q, n), mr.map(q, n))
        assert np.array_equal(ma.inverse(q, n), mr.inverse(q, n))
    assert np.array_equal(fl.fl_map(q, pa, 0.1, 3), fl.fl_map(q, pr, 0.1, 3))
    assert np.array_equal(fl.fl_half_map(q, pa, 0.1), fl.fl_half_map(q, pr, 0.1))
    sa = fl.poincare_section(pa, 0.1, tracers=8, iterations=5, seed=3, progress=False)
    sr = fl.poincare_section(pr, 0.1, tracers=8, iterations=5, seed=3, progress=False)
    assert np.array_equal(sa.blue, sr.blue) and np.array_equal(sa.red, sr.red)
    # the test can fail: another rational protocol is another map
    other = Protocol(*((61,) + tuple(rat[1:])))
    assert np.abs(fl.fl_map(q, other, 0.1, 3) - fl.fl_map(q, pr, 0.1, 3)).max() > 1e-3


# -- acos(1/3): the flows of the same axes run for math.acos(1/3) ------------------------------
def test_acos_one_third_is_the_flows_for_the_float_angle():
    p = Protocol(*RIGHT60)
    m = fl.flow_model(p, 0.1)
    assert m.theta.tolist() == pytest.approx([T, T], abs=1e-15)
    axes = Protocol(60, 60, 60, "right")  # same axes and senses; the durations are ours
    q = _ball()
    one = fl.flow(fl.flow(q, axes, "U", 0.1, T), axes, "W", 0.1, T)
    assert np.abs(fl.fl_map(q, p, 0.1) - one).max() < 1e-12
    assert np.abs(fl.fl_half_map(q, p, 0.1) - fl.flow(q, axes, "U", 0.1, T)).max() < 1e-12
    assert np.abs(fl.fl_inverse(one, p, 0.1) - q).max() < 1e-9
    # eps = 0: the flowing-layer map is the float PWI map of the same protocol
    u = q / np.linalg.norm(q, axis=1, keepdims=True)
    assert np.abs(fl.fl_map(u, p, 0.0, 3) - forward(u, p, 3)).max() < 1e-9
    # the test can fail: (60, 60) itself is another map
    assert np.abs(fl.fl_map(q, axes, 0.1) - one).max() > 1e-2


def test_algebraic_axis_angle_and_unequal_angles():
    """(atan(2), acos(-1/4)) about an axis at acos(1/3): the frames are the floats
    of (sin G, 0, cos G), the durations the float angles, and the exchange
    conjugation M f M = U o W of the swapped protocol holds (atlas symmetry test)."""
    p = Protocol("atan(2)", "acos(-1/4)", "acos(1/3)", "paper")
    h = Protocol("acos(-1/4)", "atan(2)", "acos(1/3)", "paper")
    tz, tx = math.atan(2), math.acos(-1 / 4)
    assert np.abs(p.packed.axis[1] - [math.sqrt(8) / 3, 0, 1 / 3]).max() < 1e-15
    assert fl.flow_model(p, 0.15).theta.tolist() == pytest.approx([tz, tx], abs=1e-15)
    q = _ball(200)
    e = 0.15
    direct = fl.flow(fl.flow(q, p, "U", e, tz), p, "W", e, tx)
    assert np.abs(fl.fl_map(q, p, e) - direct).max() < 1e-12
    M = _exchange_mirror(p)
    lhs = fl.fl_map(q @ M.T, p, e) @ M.T
    rhs = fl.flow(fl.flow(q, h, "W", e, tz), h, "U", e, tx)
    assert np.abs(lhs - rhs).max() < 1e-6
    assert np.abs(lhs - fl.fl_map(q, h, e)).max() > 0.1  # the test can fail: h started with U differs


def test_nearby_rational_protocols_converge_linearly():
    """|f_alg - f_q| = O(|Delta theta|) over rational neighbours (70, 283/4 and
    141/2 degrees, 0.5 to 0.03 degrees away): the FL map is Lipschitz in the
    durations (layer speeds up to about 1/eps), and the differences divided by
    the angle difference agree across the neighbours."""
    p = Protocol(*RIGHT60)
    q = _ball(400)
    e = 0.15
    ref = fl.fl_map(q, p, e)
    worst, typical = [], []
    for deg in (Fraction(70), Fraction(283, 4), Fraction(141, 2)):
        d_theta = abs(T - math.radians(deg))
        diff = np.linalg.norm(fl.fl_map(q, Protocol(deg, deg, 60, "right"), e) - ref, axis=1)
        assert 0 < diff.max() <= 2 / e * d_theta
        worst.append(diff.max() / d_theta)
        typical.append(np.median(diff) / d_theta)
    assert max(worst) < 1.05 * min(worst) and max(typical) < 1.02 * min(typical)


# -- the island finder ---------------------------------------------------------------------
def test_islands_of_the_spec_example_are_periodic_and_exchange_symmetric():
    """theta_z = theta_x: f = W U and M f M = U W = U f U^-1, so g = M U maps
    periodic points of f to periodic points of the same period."""
    p = Protocol(*RIGHT60)
    e = 0.05
    isl = fl.find_islands(p, e, max_period=2, grid=200, progress=False)
    assert isl and {i.period for i in isl} <= {1, 2}
    assert any(i.kind == "elliptic" and i.area_sr > 0 for i in isl)
    M = _exchange_mirror(p)
    by_orbit = {}
    for i in isl:
        by_orbit.setdefault(i.orbit, []).append(i)
        c = i.center
        assert np.linalg.norm(fl.fl_map(c, p, e, i.period) - c) < 1e-9
        if i.period > 1:  # least period
            assert np.linalg.norm(fl.fl_map(c, p, e, 1) - c) > 1e-6
        if i.kind == "elliptic":
            assert i.contains(c[None, :])[0]
        g = M @ fl.flow(c, p, "U", e, T)
        assert np.linalg.norm(fl.fl_map(g, p, e, i.period) - g) < 1e-7
        # the test can fail: U run a little longer breaks the symmetry
        g2 = M @ fl.flow(c, p, "U", e, T + 0.01)
        assert np.linalg.norm(fl.fl_map(g2, p, e, i.period) - g2) > 1e-5
    for members in by_orbit.values():  # member k + 1 is the image of member k
        members.sort(key=lambda i: i.member)
        assert len({i.period for i in members}) == 1
        for a, b in zip(members, members[1:]):
            assert np.linalg.norm(fl.fl_map(a.center, p, e, 1) - b.center) < 1e-8


def test_section_file_keeps_the_algebraic_protocol(tmp_path):
    import json

    p = Protocol("acos(2/6)", "acos(1/3)", 60, "right")
    s = fl.poincare_section(p, 0.1, tracers=6, iterations=4, seed=2, progress=False)
    s2 = fl.poincare_section(p, 0.1, tracers=6, iterations=4, seed=2, progress=False)
    assert np.array_equal(s.blue, s2.blue) and np.array_equal(s.red, s2.red)  # seeded: reproducible
    f = tmp_path / "s.npz"
    fl.save_section(s, f)
    with np.load(f) as z:
        meta = json.loads(str(z["meta"]))["protocol"]
    assert meta["theta_z"] == "acos(2/6)" and meta["theta_x"] == "acos(1/3)"  # as typed
    assert meta["theta_z_deg"] == pytest.approx(math.degrees(T), abs=1e-12)
    back = fl.load_section(f)
    assert back.protocol == p and repr(back.protocol) == repr(p)
    assert np.array_equal(back.blue, s.blue.astype(back.blue.dtype))
