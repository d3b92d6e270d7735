"""Islands followed through the ball (IslandTube)."""

import math

import numpy as np
import pytest

from pwi_geom import Protocol
import flowing_layer as fl

P = Protocol(57, 57)
EPS = 0.15


def _fp(x, protocol, eps, p, iface=0):
    """f^p through the public model."""
    return fl.flow_model(protocol, eps, fl.INTERFACES[iface]).map(np.asarray(x, dtype=float), p)


@pytest.fixture(scope="module")
def island_and_tube():
    a = [i for i in fl.find_islands(P, EPS, max_period=3, grid=4000) if i.kind == "elliptic"][0]
    return a, fl.island_tube(P, EPS, a)


def _ball(n, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v[:, 1] = -np.abs(v[:, 1])
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * rng.uniform(0, 0.995, (n, 1)) ** (1 / 3)


def test_sections_shrink_with_depth_and_the_family_ends(island_and_tube):
    a, t = island_and_tube
    assert len(t.sections) >= 8 and t.to_wall and not t.to_centre
    assert np.allclose(np.diff(t.radii), 0.05)
    areas = np.array([s.area_sr for s in t.sections])
    assert np.all(np.diff(areas) > 0)  # deeper sections are smaller
    assert t.radii[0] > 0.3 and areas[0] < 0.1 * areas[-1]
    for r, s in zip(t.radii, t.sections):
        assert abs(np.linalg.norm(s.center) - r) < 1e-8  # the family's periodic point on that sphere
        assert np.linalg.norm(_fp(s.center[None], P, EPS, a.period, 0)[0] - s.center) < 1e-8
        assert s.kind == "elliptic"
    # the section on the island's own sphere is the island (up to resolution)
    k = int(np.argmin(np.abs(t.radii - 0.9)))
    assert abs(t.sections[k].area_sr - a.area_sr) < 0.05 * a.area_sr


def test_tube_is_invariant_and_the_cone_is_not(island_and_tube):
    """Points the tube contains stay in it under f^p; points only the cone contains
    (deep in the ball, outside the island's cross-section there) leave."""
    a, t = island_and_tube
    x = _ball(20000, 3)
    cone, tube = a.contains(x), t.contains(x)
    assert tube.sum() > 100 and (cone & ~tube).sum() > 50
    y = x.copy()
    stay_t = np.ones(len(x), bool)
    stay_c = np.ones(len(x), bool)
    for _ in range(40):
        y = _fp(y, P, EPS, a.period, 0)
        stay_t &= t.contains(y)
        stay_c &= a.contains(y)
    assert stay_t[tube].mean() > 0.8
    assert stay_c[cone & ~tube].mean() < 0.1
    # on the section sphere the two agree (up to resolution)
    s = x * (0.9 / np.linalg.norm(x, axis=1))[:, None]
    assert np.mean(a.contains(s) != t.contains(s)) < 0.003


def test_tube_works_as_a_diffusion_region(island_and_tube):
    from diffusion import RegionSet

    a, t = island_and_tube
    rs = RegionSet([t])
    x = _ball(3000, 4)
    lab = rs.classify(x)
    assert np.array_equal(lab >= 0, t.contains(x))


def test_bad_tube_arguments(island_and_tube):
    a, _ = island_and_tube
    hyp = [i for i in fl.find_islands(P, EPS, max_period=3, grid=3000, boundary=False) if i.kind == "hyperbolic"]
    with pytest.raises(ValueError, match="elliptic"):
        fl.island_tube(P, EPS, hyp[0])
    with pytest.raises(TypeError, match="Island"):
        fl.island_tube(P, EPS, "A")
    for radii, match in [([0.5, 1.2], r"\(0, 1\)"), ([0.7, 0.5], "increasing"), ([0.3, 0.5, 0.6], "equally"),
                         ([float("nan")], r"\(0, 1\)")]:
        with pytest.raises(ValueError, match=match):
            fl.island_tube(P, EPS, a, radii=radii)
    with pytest.raises(ValueError, match="shape"):
        fl.island_tube(P, EPS, a, radii=[0.85, 0.9]).contains(np.zeros((2, 2)))


def test_tube_falls_back_to_the_island_section(island_and_tube):
    a, _ = island_and_tube
    t = fl.island_tube(P, EPS, a, radii=[0.3])  # the family does not reach 0.3
    assert len(t.sections) == 1 and t.sections[0] is a and t.radii[0] == pytest.approx(0.9)
    x = np.array([a.center, 0.97 * a.center, 0.8 * a.center])
    assert t.contains(x).tolist() == [True, True, False]


def test_cli_islands_tubes_json(capsys):
    import json

    from tumbler.cli import main

    assert main(["islands", "90", "90", "--eps", "0.15", "--max-period", "2", "--grid", "2000", "--json",
                 "--tubes"]) == 0
    out = json.loads(capsys.readouterr().out)
    ell = [i for i in out["islands"] if i["kind"] == "elliptic"]
    assert ell and "tube" in out["size_measure"]
    for i in ell:
        secs = i["tube"]
        assert len(secs) >= 3
        r = [s["radius"] for s in secs]
        assert r == sorted(r) and all(0 < s["area_sr"] < 2 * math.pi for s in secs)
        k = int(np.argmin([abs(x - 0.9) for x in r]))
        assert abs(secs[k]["area_sr"] - i["area_sr"]) < 0.05 * i["area_sr"]
    assert all("tube" not in i for i in out["islands"] if i["kind"] != "elliptic")


def test_end_sections_own_the_rest_only_where_the_grid_ends(island_and_tube):
    a, _ = island_and_tube
    # a grid that stops at 0.5: the 0.5 section must not own the island's own sphere
    t = fl.island_tube(P, EPS, a, radii=[0.3, 0.4, 0.5])
    assert not t.to_wall and not t.contains(a.center[None])[0]
    # a single requested radius owns a shell about it, not the whole cone
    t1 = fl.island_tube(P, EPS, a, radii=[0.9])
    assert not t1.to_wall and not t1.to_centre
    assert t1.contains(a.center[None])[0] and not t1.contains((0.5 / 0.9) * a.center[None])[0]


def test_contains_checks_its_points(island_and_tube):
    a, t = island_and_tube
    for f in (a.contains, t.contains):
        for bad, match in [([[float("nan"), -0.5, 0.0]], "NaN"), ([[0.0, 0.5, 0.0]], "half ball"),
                           ([[0.0, -2.7, 0.0]], "half ball"), (np.zeros((2, 2)), "shape")]:
            with pytest.raises(ValueError, match=match):
                f(bad)
