"""Islands (find_islands, Island) and the islands CLI."""

import json
import math

import numpy as np
import pytest

from pwi_geom import Protocol, find_cells
import flowing_layer as fl


def _fp(x, protocol, eps, p, iface=0):
    """f^p through the public model."""
    return fl.flow_model(protocol, eps, fl.INTERFACES[iface]).map(np.asarray(x, dtype=float), p)

P = Protocol(57, 57)


@pytest.fixture(scope="module")
def islands_5757_015():
    return fl.find_islands(P, 0.15, max_period=3, grid=4000)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_eps0_islands_are_the_pwi_cells():
    isl = [i for i in fl.find_islands(P, 0.0, max_period=3, grid=4000) if i.kind == "elliptic"]
    cells = find_cells(P, max_period=3, min_area=1e-3)
    assert len(isl) == len(cells) == 6
    assert len({i.orbit for i in isl}) == 2
    for i in isl:
        c = min(cells, key=lambda c: np.linalg.norm(_unit(i.center) - c.center_float))
        assert np.linalg.norm(_unit(i.center) - c.center_float) < 1e-8
        assert i.period == c.period == 3
        # inner polygon of 48 rays: slightly smaller than the disc, within its resolution
        assert 0.99 * c.radius_rad < i.radius_rad <= c.radius_rad + i.resolution
        assert 0.99 * c.area_sr < i.area_sr <= c.area_sr * 1.001
        assert abs(i.rotation_deg - abs(c.rotation_deg)) < 1e-5


def test_eps0_9090_quarters():
    isl = [i for i in fl.find_islands(Protocol(90, 90), 0.0, max_period=2, grid=3000) if i.kind == "elliptic"]
    assert len(isl) == 4 and {i.period for i in isl} == {2}
    for i in isl:
        u = _unit(i.center)
        assert np.allclose(np.abs(u), 1 / math.sqrt(3), atol=1e-8)
        assert abs(i.rotation_deg - 120) < 1e-5
        assert abs(i.area_sr - math.pi / 2) < 0.01  # a quarter of the hemisphere


def test_found_orbits_are_periodic_and_correctly_classified(islands_5757_015):
    isl = islands_5757_015
    kinds = {i.kind for i in isl}
    assert kinds == {"elliptic", "hyperbolic"}
    for i in isl:
        x = i.center[None, :]
        assert np.linalg.norm(_fp(x, P, 0.15, i.period, 0) - x) < 1e-9
        for q in range(1, i.period):
            assert np.linalg.norm(_fp(x, P, 0.15, q, 0) - x) > 1e-6  # least period
    # dynamics check of the classification: neighbours of elliptic points stay close,
    # neighbours of hyperbolic points separate
    rng = np.random.default_rng(0)
    for i in isl:
        if i.member != 0:
            continue
        d = rng.normal(size=(20, 3))
        d -= (d @ _unit(i.center))[:, None] * _unit(i.center)
        near = i.center + 1e-4 * _unit(d)
        x = near.copy()
        far = 0.0
        for _ in range(150):
            x = _fp(x, P, 0.15, i.period, 0)
            far = max(far, float(np.max(np.linalg.norm(x - i.center, axis=1))))
        if i.kind == "elliptic":
            assert far < 2e-3
        else:
            assert far > 1e-2


def test_members_map_onto_each_other(islands_5757_015):
    by = {}
    for i in islands_5757_015:
        by.setdefault(i.orbit, []).append(i)
    for orb in by.values():
        p = orb[0].period
        assert len(orb) == p
        for k in range(p):
            img = fl.fl_map(orb[k].center, P, 0.15, 1)
            assert np.linalg.norm(img - orb[(k + 1) % p].center) < 1e-9


def test_islands_are_invariant_and_avoided_by_the_section(islands_5757_015):
    ell = [i for i in islands_5757_015 if i.kind == "elliptic"]
    assert len(ell) == 6 and all(0.1 < i.area_sr < 0.2 for i in ell) and not any(i.capped for i in ell)
    for i in ell:
        assert i.contains(i.center)[0]
        assert "0.9" in i.surface
        # points inside the boundary (80% of the way out) stay inside the island under f^p
        c = i.center
        inner = c + 0.8 * (i.boundary - c)
        inner *= (np.linalg.norm(c) / np.linalg.norm(inner, axis=1))[:, None]
        assert i.contains(inner).all()
        x = inner
        for _ in range(100):
            x = _fp(x, P, 0.15, i.period, 0)
        assert i.contains(x).mean() > 0.97
        # ... and f maps them into the next member's island
        nxt = [j for j in ell if j.orbit == i.orbit and j.member == (i.member + 1) % i.period][0]
        assert nxt.contains(fl.fl_map(inner, P, 0.15, 1)).mean() > 0.97
        # points well outside are not contained
        outer = c + 1.6 * (i.boundary - c)
        outer *= (np.linalg.norm(c) / np.linalg.norm(outer, axis=1))[:, None]
        outer = outer[outer[:, 1] <= 0]  # (contains() refuses points above the free surface)
        assert len(outer) > 10 and not i.contains(outer).any()
    # Non-mixing, checked on the paper's section (fewer tracers here), on the section sphere
    # (contains() is a cone, exact only there): the islands' inner 70% is empty, and the tracers
    # that enter the inner 90% (the seed circle crosses the islands' outer annuli, so some are
    # trapped on invariant curves) are inside the island at every iteration.
    import dataclasses

    core70 = [dataclasses.replace(i, boundary=i.center + 0.7 * (i.boundary - i.center)) for i in ell]
    core90 = [dataclasses.replace(i, boundary=i.center + 0.9 * (i.boundary - i.center)) for i in ell]
    sec = fl.poincare_section(P, 0.15, tracers=300, iterations=200)
    trapped = 0
    for arr in sec:
        a = arr[1:].astype(float)
        flat = a.reshape(-1, 3)
        shell = np.abs(np.linalg.norm(a, axis=2) - 0.9) < 1e-3
        assert shell.mean() > 0.8

        def member(regions):
            m = np.zeros(len(flat), bool)
            for r in regions:
                m |= r.contains(flat)
            return m.reshape(a.shape[:2]) & shell

        assert not member(core70).any()
        m_isl, m_core = member(ell), member(core90)
        ever = m_core.any(axis=0)
        assert np.array_equal(m_isl[:, ever], shell[:, ever])
        trapped += int(ever.sum())
    assert trapped >= 10


def test_contains_is_vectorised(islands_5757_015):
    i = [j for j in islands_5757_015 if j.kind == "elliptic"][0]
    rng = np.random.default_rng(1)
    x = rng.normal(size=(500_000, 3))
    x[:, 1] = -np.abs(x[:, 1])
    x *= (rng.uniform(0, 1, len(x)) ** (1 / 3) / np.linalg.norm(x, axis=1))[:, None]
    m = i.contains(x)
    assert m.shape == (500_000,) and 0 < m.mean() < 0.05
    # the same answer point by point
    assert np.array_equal(m[:200], [bool(i.contains(p)[0]) for p in x[:200]])
    # against an independent even-odd test in the gnomonic projection about the centre,
    # on points near the island (the cone through the boundary)
    c = _unit(i.center)
    near = x[(_unit(x) @ c > math.cos(0.4)) & (np.linalg.norm(x, axis=1) > 0)][:3000]
    e1 = _unit(np.cross(c, [0.0, 1.0, 0.0]))
    e2 = np.cross(c, e1)

    def g(v):
        v = _unit(v)
        return np.stack([v @ e1, v @ e2], axis=1) / (v @ c)[:, None]

    poly, q = g(i.boundary), g(near)
    inside = np.zeros(len(q), dtype=bool)
    for k in range(len(poly)):
        (x0, y0), (x1, y1) = poly[k], poly[k - 1]
        cross = (y0 > q[:, 1]) != (y1 > q[:, 1])
        xi = x0 + (q[:, 1] - y0) * (x1 - x0) / np.where(y1 != y0, y1 - y0, 1.0)
        inside ^= cross & (q[:, 0] < xi)
    assert 100 < inside.sum() < len(q) - 100
    assert np.array_equal(i.contains(near), inside)
    # the same after a round trip through pickle (the prepared polygon is rebuilt)
    import pickle

    assert np.array_equal(pickle.loads(pickle.dumps(i)).contains(near), inside)
    hyp = [j for j in islands_5757_015 if j.kind == "hyperbolic"][0]
    assert not hyp.contains(x[:100]).any() and hyp.area_sr == 0
    with pytest.raises(ValueError, match="shape"):
        i.contains(np.zeros((3, 2)))


@pytest.mark.parametrize("kw, exc, match", [
    (dict(eps=0.7), ValueError, "eps"), (dict(eps=float("nan")), ValueError, "eps"),
    (dict(max_period=0), ValueError, "max_period"), (dict(radius=1.5), ValueError, "radius"),
    (dict(seeds=[[0.0, 0.5, 0.0]]), ValueError, "lower half ball"),
])
def test_bad_island_arguments(kw, exc, match):
    args = dict(eps=0.1, max_period=2, grid=500)
    args.update(kw)
    eps = args.pop("eps")
    with pytest.raises(exc, match=match):
        fl.find_islands(P, eps, **args)


# -- CLI -------------------------------------------------------------------------
def test_cli_islands_json(capsys):
    from tumbler.cli import main

    assert main(["islands", "57", "57", "--eps", "0.15", "--max-period", "3", "--grid", "3000", "--json"]) == 0
    text = capsys.readouterr().out

    def refuse(token):
        raise AssertionError(f"non-strict JSON token {token}")

    out = json.loads(text, parse_constant=refuse)  # strict: no NaN/Infinity tokens
    assert out["protocol"] == P.to_dict() and out["eps"] == 0.15
    ell = [i for i in out["islands"] if i["kind"] == "elliptic"]
    assert len(ell) == 6
    for i in out["islands"]:
        assert {"period", "orbit", "center", "kind", "area_sr", "radius_deg", "surface"} <= set(i)
        assert (i["radius_deg"] is None) == (i["kind"] != "elliptic")
    for i in ell:  # the cap of the same solid angle
        assert math.isclose(2 * math.pi * (1 - math.cos(math.radians(i["radius_deg"]))), i["area_sr"],
                            rel_tol=1e-9, abs_tol=1e-12)
        assert len(i["center"]) == 3 and all(isinstance(v, float) for v in i["center"])
    assert len({i["orbit"] for i in ell}) == 2
    assert all(i["surface"].startswith("sphere") for i in ell)


def test_cli_section(tmp_path, capsys):
    from tumbler.cli import main

    npz = tmp_path / "s.npz"
    png = tmp_path / "s.png"
    assert main(["section", "115/2", "57", "--eps", "0.1", "--tracers", "20", "--iterations", "5",
                 "--npz", str(npz), "--plot", str(png), "--seed", "2"]) == 0
    sec = fl.load_section(npz)
    assert sec.blue.shape == (6, 20, 3) and sec.protocol == Protocol("115/2", 57) and sec.seed == 2
    assert png.stat().st_size > 1000


@pytest.mark.parametrize("argv, match", [
    (["section", "57", "57", "--eps", "0.5"], "--eps"),
    (["section", "57", "57", "--eps", "nan"], "--eps"),
    (["section", "57", "57", "--eps", "0.1", "--radius", "0.05"], "radius"),
    (["section", "57", "57", "--eps", "0.1", "--tracers", "0"], "--tracers"),
    (["islands", "57", "57", "--eps", "-0.1"], "--eps"),
    (["islands", "nan", "57", "--eps", "0.1"], "theta_z"),
])
def test_cli_errors(argv, match, capsys):
    from tumbler.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1


def test_coarse_rays_do_not_zero_the_area(islands_5757_015):
    """Rays whose every seed escapes (island smaller than the first seed distance on them)
    do not make the area 0: the orbits of the other rays' seeds fill the polygon."""
    i = [j for j in islands_5757_015 if j.kind == "elliptic"][0]
    coarse = fl.island_boundary(P, 0.15, i.center, i.period, n_rays=24, n_dist=1, refine=2, d_max=1.0)
    assert np.any(coarse["ray_distances"] == 0) and coarse["ray_area"] == 0.0
    assert abs(coarse["area"] - i.area_sr) < 0.25 * i.area_sr

