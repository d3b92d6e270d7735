"""diffusion with the finite-eps flowing layer (flowing_layer): passes, kicks, domain, studies."""

import numpy as np
import pytest
from scipy import stats

import flowing_layer as fl

from pwi_geom import Protocol

from diffusion import DiscRegion, SequentialExecutor, StochasticModel, TracerState, run_study

P = Protocol(57, 57)
EPS = 0.15


def _ball(n, seed, rmin=0.2, rmax=0.95):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u[:, 1] = -np.abs(u[:, 1])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return u * rng.uniform(rmin, rmax, (n, 1))


def test_deterministic_limit_is_the_fl_map_and_passes_are_counted():
    x = _ball(3000, 0)
    st = TracerState.at(x, 1)
    StochasticModel(P, EPS, diameter=0.0).advance(st, 3)
    assert np.abs(st.positions - fl.fl_map(x, P, EPS, iterations=3)).max() < 1e-10
    # layer passes seen with 4 sub-steps per transit = passes seen with 40
    fine = TracerState.at(x, 1)
    StochasticModel(P, EPS, diameter=0.0, substeps=40).advance(fine, 3)
    assert np.array_equal(fine.passes, st.passes)
    assert 0.3 < st.passes.mean() / 3 < 1.5


def test_rms_per_pass_at_finite_eps():
    """Kick at the layer exit; afterwards the bulk turns rigidly, so for a
    tracer with one pass that stays in the bulk the kicked and unkicked
    end points differ by the kick.  A small d keeps re-entries negligible."""
    d = 0.004
    x = _ball(20000, 1, 0.3, 0.9)
    a, b = TracerState.at(x, 3), TracerState.at(x, 3)
    StochasticModel(Protocol(57, 0), EPS, diameter=d).advance(a, 1)
    StochasticModel(Protocol(57, 0), EPS, diameter=0.0).advance(b, 1)
    one = (a.passes == 1) & (b.passes == 1)
    one &= ~fl.in_layer(a.positions, P, "U", EPS) & ~fl.in_layer(b.positions, P, "U", EPS)
    n = int(one.sum())
    assert n > 3000
    g2 = np.sum((a.positions[one] - b.positions[one]) ** 2, axis=1) / (d * d / 3)
    lo, hi = stats.chi2.ppf([1e-4, 1 - 1e-4], 3 * n)
    assert lo < g2.sum() < hi, g2.mean() / 3
    # tracers without a pass were not kicked
    none = (a.passes == 0) & (b.passes == 0)
    assert np.array_equal(a.positions[none], b.positions[none])


@pytest.mark.parametrize("radial", ["free", "fixed"])
def test_finite_eps_stays_in_domain_and_is_chunk_independent(radial):
    x = _ball(400, 2, 0.5, 1.0)
    m = StochasticModel(P, EPS, diameter=0.2, radial=radial)
    st = TracerState.at(x, 9)
    for _ in range(4):
        m.advance(st, 2)
        assert np.all(np.linalg.norm(st.positions, axis=1) <= 1 + 1e-12)
        assert np.all(st.positions[:, 1] <= 0)
    parts = []
    for a, b in [(0, 150), (150, 400)]:
        s = TracerState.at(x[a:b], 9, start=a)
        m.advance(s, 3)
        m.advance(s, 5)
        parts.append(s.positions)
    assert np.array_equal(np.concatenate(parts), st.positions)


def test_finite_eps_study_with_regions():
    from pwi_geom.cells import find_cells

    # the period-3 cells shrunk: stand-ins for the FL islands
    isl = [DiscRegion(c.center_float, 0.6 * c.radius_rad, c.period, c.orbit)
           for c in find_cells(P, max_period=3)]
    kw = dict(tracers=24, iterations=15, seed=4, progress=False, record=True)
    r1 = run_study(P, EPS, isl, executor=SequentialExecutor(), chunk_size=24, **kw)
    r2 = run_study(P, EPS, isl, executor=SequentialExecutor(), chunk_size=5, **kw)
    assert np.array_equal(r1.positions, r2.positions) and np.array_equal(r1.labels, r2.labels)
    assert np.all(r1.labels[:, 0] >= 0)
    s = r1.summary()
    assert len(s) == 2 and all(d["period"] == 3 for d in s)


def test_successors_from_member_attribute():
    from diffusion import RegionSet

    class Isl(DiscRegion):
        pass

    regs = []
    for k, c in enumerate(([1, -1, 0], [0, -1, 1], [-1, -1, 0])):
        r = Isl(c, 0.1, 3, 7)
        object.__setattr__(r, "member", (2 * k) % 3)  # members listed out of order: 0, 2, 1
        regs.append(r)
    rs = RegionSet(regs)
    # member 0 -> 1 -> 2 -> 0: listed indices 0 (m0) -> 2 (m1) -> 1 (m2) -> 0
    assert rs.successor.tolist() == [2, 0, 1]


def test_study_with_flowing_layer_islands():
    """The default eps > 0 provider: elliptic islands of flowing_layer.find_islands."""
    from diffusion import default_regions, virtual_experiment

    p = Protocol(90, 90)
    regs = default_regions(p, EPS, max_period=2)
    assert len(regs) == 4 and all(r.period == 2 for r in regs)
    ve = virtual_experiment(p, EPS, regs, n_repeats=16, iterations=60, seed=1,
                            executor=SequentialExecutor(), progress=False)
    rs = ve["result"].regions
    assert sorted(rs.successor.tolist()) == [0, 1, 2, 3] and np.all(rs.successor != np.arange(4))
    assert np.all(ve["result"].labels[:, 0] == 0)
    # the deterministic model keeps a tracer started at the centre in its island set
    r0 = run_study(p, EPS, rs, diameter=0.0, tracers=4, iterations=20, seed=0, where=rs.regions[0].center,
                   executor=SequentialExecutor(), progress=False)
    assert r0.stats.time_in[:, 0].tolist() == [20] * 4


def test_cli_residence_finite_eps(capsys):
    import json

    from tumbler.cli import main

    assert main(["residence", "90", "90", "--eps", "0.15", "--tracers", "8", "--iterations", "10",
                 "--workers", "1", "--json", "--max-period", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["eps"] == 0.15 and out["radial"] == "free"
    assert [i["period"] for i in out["islands"]] == [2, 2]
    assert all(i["size_R"] > 0 for i in out["islands"])


@pytest.mark.parametrize("interface", ["paper", "balanced", "conservative"])
@pytest.mark.parametrize("prot", [Protocol(57, 57), Protocol(30, 70, axis_angle=60)])
def test_own_layer_test_equals_flowing_layer(interface, prot):
    x = _ball(20000, 5, 0.0, 1.0)
    m = StochasticModel(prot, 0.2, interface=interface)
    for a in "UW":
        assert np.array_equal(m.in_layer(x, a), fl.in_layer(x, prot, a, 0.2, interface=interface))


def test_finite_eps_process_pool_is_identical():
    isl = [DiscRegion([0.6, -0.2, 0.64], 0.2, 3, 0), DiscRegion([0.17, -0.87, -0.17], 0.2, 3, 0)]
    kw = dict(tracers=16, iterations=6, seed=3, chunk_size=4, progress=False, where="everywhere")
    a = run_study(P, EPS, isl, executor=SequentialExecutor(), **kw)
    b = run_study(P, EPS, isl, workers=2, **kw)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.passes, b.passes)
    assert np.array_equal(a.stats.transitions, b.stats.transitions)


@pytest.mark.parametrize("eps", [0.05, 0.15])
def test_one_kick_per_pass_whatever_the_substeps(eps):
    """A kick that lands back in the lens must not count (and kick) the same
    pass twice: kicks per deterministic pass stay 1 for 4 and 32 sub-steps."""
    from diffusion import TracerState

    v = np.random.default_rng(1).normal(size=(2000, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    v[:, 1] = -np.abs(v[:, 1])
    v *= 0.9
    for sub in (4, 32):
        a = TracerState.at(v, seed=1)
        StochasticModel(P, eps, 0.0, substeps=sub).advance(a, 4)
        b = TracerState.at(v, seed=1)
        StochasticModel(P, eps, 0.027, substeps=sub).advance(b, 4)
        ratio = b.passes.sum() / a.passes.sum()
        assert abs(ratio - 1) < 0.02, (sub, ratio)
