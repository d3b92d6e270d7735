"""Island boundaries and areas (flowing_layer.boundaries)."""

import math

import numpy as np
import pytest

from pwi_geom import Protocol, find_cells
import flowing_layer as fl

P = Protocol(57, 57)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_cap_limited_boundaries_are_flagged():
    """(45, 45) at eps = 0.15 has long finger islands: a 0.6 rad confinement cap cuts them
    (flagged), a 1 rad cap does not, and then the area no longer depends on the cap."""
    p = Protocol(45, 45)

    def ell(dm):
        return sorted((i for i in fl.find_islands(p, 0.15, max_period=3, grid=3000, d_max=dm, n_rays=24,
                                                  n_dist=24, iterations=150, refine=4)
                       if i.kind == "elliptic" and abs(np.linalg.norm(i.center) - 0.9) < 1e-9),
                      key=lambda i: (i.orbit, i.member))

    small, big, bigger = ell(0.6), ell(1.0), ell(1.3)
    assert len(small) == len(big) == len(bigger) >= 4
    assert all(i.capped for i in small) and not any(i.capped for i in big)
    for a, b, c in zip(small, big, bigger):
        assert b.area_sr > 1.3 * a.area_sr
        assert abs(c.area_sr - b.area_sr) < 0.05 * b.area_sr


def _mc_confined_area(protocol, eps, isl, others, n=4000, seed=1):
    """Independent estimate: uniform random seeds on a cap about the centre that excludes
    every other island centre; area = cap area x fraction whose f^p orbits stay in the cap."""
    from flowing_layer.boundaries import _confined
    from flowing_layer._geometry import cap_points, tangent_basis

    c = isl.center
    rho = np.linalg.norm(c)
    u = c / rho
    e1, e2 = tangent_basis(u)
    dmin = min(math.acos(np.clip(np.dot(_unit(o), u), -1, 1)) for o in others)
    dm = min(1.0, 0.9 * dmin)
    rng = np.random.default_rng(seed)
    d = np.arccos(rng.uniform(math.cos(dm), 1, n))
    th = rng.uniform(0, 2 * math.pi, n)
    conf, _ = _confined(rho * cap_points(u, e1, e2, d, th), u, rho, dm, 0.1, protocol, eps, isl.period, 0, 300)
    cap = 2 * math.pi * (1 - math.cos(dm))
    f = conf.mean()
    return cap * f, cap * math.sqrt(f * (1 - f) / n)


@pytest.mark.parametrize("prot, period, elongated", [((45, 45), 3, True), ((90, 90), 2, False)])
def test_island_area_agrees_with_monte_carlo(prot, period, elongated):
    """The area (boundary polygon x confined fraction) agrees with an independent Monte-Carlo
    estimate; for the elongated (45, 45) islands the polygon through the ray points alone
    misses the tips between the rays (about 20% low)."""
    p = Protocol(*prot)
    isl = [i for i in fl.find_islands(p, 0.15, max_period=period) if i.kind == "elliptic"
           and abs(np.linalg.norm(i.center) - 0.9) < 1e-9]
    assert len(isl) >= 2
    for i in isl[:2]:
        others = [j.center for j in isl if j is not i]
        mc, sd = _mc_confined_area(p, 0.15, i, others, n=12000)
        b = fl.island_boundary(p, 0.15, i.center, i.period, d_max=min(1.0, 0.9 * min(
            math.acos(np.clip(np.dot(_unit(o), _unit(i.center)), -1, 1)) for o in others)))
        assert abs(b["area"] - mc) < 3 * math.hypot(sd, b["area_error"]) + 0.02 * mc
        assert b["area_error"] < 0.05 * b["area"]
        if elongated:
            assert b["ray_area"] < mc - 2 * sd  # what the earlier ray polygon reported
            assert b["area"] > 1.1 * b["ray_area"]


def test_area_error_covers_the_exact_eps0_cells():
    """At eps = 0 the islands are the PWI cells, whose areas are known exactly: the reported
    area_error (sampling and resolution band) covers the difference."""
    cells = [c for c in find_cells(P, max_period=3, min_area=1e-3) if c.period == 3]
    exact = cells[0].area_sr
    for i in [j for j in fl.find_islands(P, 0.0, max_period=3, grid=4000) if j.kind == "elliptic"]:
        assert 0 < i.area_error_sr < 0.01 * i.area_sr and not i.below_resolution
        assert abs(i.area_sr - exact) <= 3 * i.area_error_sr
    for i in [j for j in fl.find_islands(Protocol(90, 90), 0.0, max_period=2, grid=3000) if j.kind == "elliptic"]:
        assert abs(i.area_sr - math.pi / 2) <= 3 * i.area_error_sr


def test_below_resolution_is_flagged():
    i = [j for j in fl.find_islands(P, 0.15, max_period=3, grid=3000, boundary=False) if j.kind == "elliptic"][0]
    # a centre moved off the periodic point by more than the island: no seed is confined
    b = fl.island_boundary(P, 0.15, 0.9 * _unit(i.center + np.array([0.3, 0.0, 0.0])), i.period,
                           n_rays=8, n_dist=4, iterations=50, refine=1, d_max=0.05)
    assert b["below_resolution"] and b["area"] == 0.0
    good = fl.island_boundary(P, 0.15, i.center, i.period, n_rays=8, n_dist=4, iterations=50, refine=1)
    assert not good["below_resolution"] and good["area"] > 0
