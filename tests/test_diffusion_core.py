"""diffusion: random streams, kicks, reflection, the eps = 0 stochastic map."""

import math

import numpy as np
import pytest
from scipy import stats

import pwi_geom
from pwi_geom import Protocol

from diffusion import DEFAULT_DIAMETER, StochasticModel, TracerState
from diffusion._kernels import make_kick_rows
from diffusion._rng import normals, tracer_keys


def _hemisphere(n, seed=0, r=1.0):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u[:, 1] = -np.abs(u[:, 1])
    return r * u / np.linalg.norm(u, axis=1, keepdims=True)


def test_streams_are_normal_and_independent():
    keys = tracer_keys(7, 0, 3)
    assert len(set(keys.tolist())) == 3
    z = normals(keys[0], 200_000)
    assert stats.kstest(z, "norm").pvalue > 1e-4
    w = normals(keys[1], 200_000)
    assert abs(np.corrcoef(z, w)[0, 1]) < 5 / math.sqrt(len(z))
    # the two branches of each Box-Muller pair are independent normals too
    assert abs(np.corrcoef(z[0::2], z[1::2])[0, 1]) < 5 / math.sqrt(len(z) / 2)
    assert abs(np.corrcoef(z[0::2] ** 2, z[1::2] ** 2)[0, 1]) < 5 / math.sqrt(len(z) / 2)
    assert stats.kstest(z[1::2], "norm").pvalue > 1e-4
    # a stream depends only on (seed, index, position)
    assert np.array_equal(normals(tracer_keys(7, 2, 3)[0], 10), normals(keys[2], 10))
    assert np.array_equal(normals(keys[0], 5, start=3), z[3:8])
    assert not np.array_equal(tracer_keys(8, 0, 3), keys)


def test_deterministic_limit_is_the_pwi_map():
    p = Protocol(57, 57)
    u = _hemisphere(5000, 1)
    m = StochasticModel(p, 0.0, diameter=0.0)
    st = TracerState.at(u, seed=1)
    m.advance(st, 4)
    ref = pwi_geom.forward(u, p, 4)
    err = np.linalg.norm(st.positions - ref, axis=1)
    assert np.quantile(err, 0.999) < 1e-12
    # passes = jumps: each action jumps a point exactly when it uses piece 1
    U, W = p.actions
    jumps = np.zeros(len(u), int)
    q = u.copy()
    for _ in range(4):
        for act, name in ((U, "U"), (W, "W")):
            jumps += (q @ act.cut_normal <= 0)
            q = pwi_geom.action_map(q, p, name)
    agree = np.mean(jumps == st.passes)
    assert agree > 0.999


@pytest.mark.parametrize("radial", ["fixed", "free"])
def test_rms_per_pass_matches_diameter(radial):
    """One U action at eps = 0: the kicked point differs from the deterministic
    one by the kick (rotations are isometries, the free-surface reflection
    keeps the distance to a point on the surface); E|g|^2 = d^2."""
    d = 0.03
    u = _hemisphere(40000, 2, r=0.6)  # far from the wall
    m = StochasticModel(Protocol(57, 0), 0.0, diameter=d, radial=radial)
    m0 = StochasticModel(Protocol(57, 0), 0.0, diameter=0.0, radial=radial)
    a = TracerState.at(u, seed=5)
    b = TracerState.at(u, seed=5)
    m.advance(a, 1)
    m0.advance(b, 1)
    one = (a.passes == 1) & (b.passes == 1)
    assert one.sum() > 5000
    if radial == "fixed":
        # arc length on the shell
        cosang = np.sum(a.positions[one] * b.positions[one], axis=1) / 0.36
        disp = 0.6 * np.arccos(np.clip(cosang, -1, 1))
        dof = 2
    else:
        disp = np.linalg.norm(a.positions[one] - b.positions[one], axis=1)
        dof = 3
    n = one.sum()
    # |g|^2 / (d^2 / dof) is chi-square with dof degrees of freedom
    s = np.sum(disp ** 2) / (d * d / dof)
    lo, hi = stats.chi2.ppf([1e-4, 1 - 1e-4], dof * n)
    assert lo < s < hi, (s / (dof * n))
    assert stats.kstest(disp ** 2 / (d * d / dof), "chi2", args=(dof,)).pvalue > 1e-4
    # points that did not jump were not kicked
    zero = (b.passes == 0)
    assert np.allclose(a.positions[zero & (a.passes == 0)], b.positions[zero & (a.passes == 0)], atol=1e-14)


@pytest.mark.parametrize("radial", ["fixed", "free"])
def test_particles_stay_in_the_domain(radial):
    p = Protocol(57, 57)
    # start at the wall and at the free surface, with big kicks
    u = _hemisphere(3000, 3)
    u[:1000, 1] = 0.0
    u[:1000] /= np.linalg.norm(u[:1000], axis=1, keepdims=True)
    m = StochasticModel(p, 0.0, diameter=0.25, radial=radial)
    st = TracerState.at(u, seed=2)
    for _ in range(20):
        m.advance(st, 5)
        r = np.linalg.norm(st.positions, axis=1)
        assert np.all(r <= 1 + 1e-12)
        assert np.all(st.positions[:, 1] <= 0)
        if radial == "fixed":
            assert np.allclose(r, 1.0, atol=1e-12)


def test_reflection_kernel_directly():
    pos = np.array([[0.0, -0.01, 0.999], [0.5, -0.001, 0.0], [0.0, -0.5, 0.0]])
    mask = np.ones(3, bool)
    keys = tracer_keys(0, 0, 3)
    ctr = np.zeros(3, np.uint64)
    passes = np.zeros(3, np.int64)
    for _ in range(2000):
        make_kick_rows(False)(pos, mask, keys, ctr, passes, 0.2, 1)
        assert np.all(np.linalg.norm(pos, axis=1) <= 1 + 1e-12) and np.all(pos[:, 1] <= 0)
    assert passes.tolist() == [2000] * 3 and ctr.tolist() == [8000] * 3  # 4 normals per kick


def test_results_do_not_depend_on_chunks_or_threads():
    p = Protocol(57, 57)
    u = _hemisphere(300, 4, 0.9)
    m = StochasticModel(p, 0.0)
    whole = TracerState.at(u, seed=11)
    m.advance(whole, 50)
    parts = []
    for a, b in [(0, 7), (7, 150), (150, 300)]:
        s = TracerState.at(u[a:b], seed=11, start=a)
        m.advance(s, 20)
        m.advance(s, 30)  # split in time too
        parts.append(s.positions)
    assert np.array_equal(np.concatenate(parts), whole.positions)
    par = StochasticModel(p, 0.0, parallel=True)
    s = TracerState.at(u, seed=11)
    par.advance(s, 50)
    assert np.array_equal(s.positions, whole.positions)
    other = TracerState.at(u, seed=12)
    m.advance(other, 50)
    assert not np.array_equal(other.positions, whole.positions)


def test_bad_input_raises():
    p = Protocol(57, 57)
    with pytest.raises(ValueError, match=r"eps .* \[0, 0.5\)"):
        StochasticModel(p, eps=-0.1)
    with pytest.raises(ValueError, match=r"diameter .* \[0, 0.25\]"):
        StochasticModel(p, 0.0, diameter=0.3)
    with pytest.raises(TypeError, match="eps"):
        StochasticModel(p, eps="0.1")
    with pytest.raises(ValueError, match="eps"):
        StochasticModel(p, eps=float("nan"))
    with pytest.raises(ValueError, match="radial"):
        StochasticModel(p, 0.0, radial="up")
    with pytest.raises(TypeError, match="protocol"):
        StochasticModel((57, 57))
    with pytest.raises(ValueError, match="bed"):
        TracerState.at([[0.0, 0.5, 0.0]], seed=1)
    with pytest.raises(ValueError, match="NaN"):
        TracerState.at([[np.nan, -0.5, 0.0]], seed=1)
    with pytest.raises(ValueError, match="seed"):
        TracerState.at([[0.0, -0.5, 0.0]], seed=-1)
    with pytest.raises(ValueError, match="iterations"):
        StochasticModel(p).advance(TracerState.at([[0.0, -0.5, 0.0]], seed=1), -1)
    assert DEFAULT_DIAMETER == pytest.approx(0.027)


from hypothesis import HealthCheck, given, settings, strategies as st


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tz=st.integers(1, 179), tx=st.integers(0, 179), G=st.sampled_from([90, 60, 120]),
       sense=st.sampled_from(["paper", "right"]), seed=st.integers(0, 2**31))
def test_any_protocol_deterministic_limit_and_domain(tz, tx, G, sense, seed):
    p = Protocol(tz, tx, axis_angle=G, sense=sense)
    u = _hemisphere(300, seed % 1000)
    st0 = TracerState.at(u, seed=seed)
    StochasticModel(p, 0.0, diameter=0.0).advance(st0, 3)
    ref = pwi_geom.forward(u, p, 3)
    assert np.quantile(np.linalg.norm(st0.positions - ref, axis=1), 0.99) < 1e-12
    s = TracerState.at(0.95 * u, seed=seed)
    StochasticModel(p, 0.0, diameter=0.1, radial="free").advance(s, 5)
    assert np.all(np.linalg.norm(s.positions, axis=1) <= 1 + 1e-12) and np.all(s.positions[:, 1] <= 0)
