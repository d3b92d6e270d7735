"""The precompiled model (flowing_layer.FlowModel), the interface-to-thickness rule
(flowing_layer.layer_coefficients) and the packed action geometry (pwi_geom.Protocol.packed)."""

import math
import pickle

import numpy as np
import pytest

import flowing_layer as fl
from pwi_geom import Protocol

IFACES = ("paper", "balanced", "conservative")


def ball(n, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v[:, 1] = -np.abs(v[:, 1])
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * rng.uniform(0, 0.99, size=(n, 1)) ** (1 / 3)


def test_packed_matches_the_actions_and_is_read_only():
    for p in (Protocol(57, 57), Protocol(30, 80, axis_angle=60, sense="right"), Protocol(0, 45)):
        pk = p.packed
        assert pk is p.packed
        for k, a in enumerate(p.actions):
            assert np.array_equal(pk.axis[k], a.axis) and np.array_equal(pk.downstream[k], a.downstream)
            assert np.array_equal(pk.sigma_E[k], a.sigma * a.E)
            assert np.array_equal(pk.cut_normal[k], a.cut_normal)
            assert np.array_equal(pk.rotation[k], a.rotation) and np.array_equal(pk.flipped[k], a.flipped)
            assert np.array_equal(pk.geo[k], [a.axis, a.downstream, a.sigma * a.E, a.cut_normal])
            assert np.array_equal(pk.mats[k], [a.rotation, a.flipped])
            assert pk.sigma[k] == a.sigma and pk.identity[k] == a.identity
            assert pk.theta[k] == (0.0 if a.identity else a.theta)
        for arr in (pk.geo, pk.mats, pk.theta, pk.identity):
            with pytest.raises(ValueError):
                arr.flat[0] = 0
    assert Protocol(0, 45).packed.identity.tolist() == [True, False]


def test_protocol_hash_is_stable_and_consistent_with_equality():
    a, b = Protocol(57, 57), Protocol("57", 57.0)
    assert a == b and hash(a) == hash(b) == hash(a)
    assert hash(pickle.loads(pickle.dumps(a))) == hash(a)
    assert len({a, b, Protocol(57, 58)}) == 2


def test_layer_coefficients_rule():
    eps = 0.2
    assert fl.layer_coefficients(eps) == (eps, 1.0)
    assert fl.layer_coefficients(eps, "conservative") == (eps, 1 - eps ** 2)
    c, kap = fl.layer_coefficients(eps, "balanced")
    assert math.isclose(c, eps / math.sqrt(1 + eps ** 2)) and math.isclose(kap, 1 / (1 + eps ** 2))
    for iface in IFACES:
        c, kap = fl.layer_coefficients(eps, iface)
        # the other public functions follow the same rule
        assert math.isclose(fl.layer_thickness([0.0, -0.5, 0.0], eps, interface=iface), c)
        assert math.isclose(fl.layer_transit_time(0.3, 0.1, eps, interface=iface), c * math.pi / kap)
        m = fl.flow_model(Protocol(57, 57), eps, iface)
        assert (m.thickness, m.velocity_factor) == (c, kap)
    with pytest.raises(ValueError, match="eps"):
        fl.layer_coefficients(0.5)
    with pytest.raises(ValueError, match="interface"):
        fl.layer_coefficients(0.1, "thin")


def test_flow_model_is_cached_per_protocol_eps_interface():
    p = Protocol(57, 57)
    m = fl.flow_model(p, 0.15)
    assert fl.flow_model(Protocol(57, 57), np.float64(0.15), "paper") is m
    assert fl.flow_model(p, 0.15, "balanced") is not m
    assert fl.flow_model(p, 0.1) is not m
    assert pickle.loads(pickle.dumps(m)) is m
    with pytest.raises(ValueError):
        m.frames[0, 0] = 1.0
    with pytest.raises(TypeError, match="Protocol"):
        fl.flow_model((57, 57), 0.15)
    with pytest.raises(ValueError, match="eps"):
        fl.flow_model(p, -0.1)


@pytest.mark.parametrize("iface", IFACES)
def test_flow_model_agrees_with_the_functions(iface):
    p = Protocol(45, 75, axis_angle=70)
    eps = 0.2
    m = fl.flow_model(p, eps, iface)
    x = ball(400, 3)
    y = fl.fl_map(x, p, eps, 3, interface=iface)
    assert np.array_equal(m.map(x, 3), y)
    assert np.allclose(m.inverse(y, 3), x, atol=1e-9)
    assert np.array_equal(m.inverse(y, 3), fl.fl_inverse(y, p, eps, 3, interface=iface))
    st = m.orbit(x, 3, every=1)
    assert st.shape == (4, 400, 3) and np.array_equal(st[0], x) and np.array_equal(st[-1], y)
    assert np.allclose(st[2], fl.fl_map(x, p, eps, 2, interface=iface), atol=1e-12)
    f = m.flow(x, "W", 0.8)
    assert np.array_equal(f, fl.flow(x, p, "W", eps, 0.8, interface=iface))
    assert np.allclose(m.flow(f, 1, -0.8), x, atol=1e-9)
    # the one-slot tables are cached per (action, duration): no mix-up between them
    g = m.flow(x, "U", 0.8)
    assert np.array_equal(g, fl.flow(x, p, "U", eps, 0.8, interface=iface)) and not np.allclose(g, f)
    assert np.array_equal(m.flow(x, "W", 0.8), f)
    assert np.array_equal(m.in_layer(x, "U"), fl.in_layer(x, p, "U", eps, interface=iface))
    assert m.map(x[0], 1).shape == (3,)
    with pytest.raises(ValueError, match="lower half ball"):
        m.map(np.array([[0.0, 0.5, 0.0]]))
