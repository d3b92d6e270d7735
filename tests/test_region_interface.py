"""One region interface (pwi_geom.Region) for cells, islands, island tubes and discs."""

import json
import math

import numpy as np
import pytest

import flowing_layer as fl
from diffusion import DiscRegion
from pwi_geom import Protocol, Region, cap_radius_deg, find_cells


def _strict(d):
    def refuse(tok):
        raise AssertionError(f"non-strict JSON token {tok}")
    return json.loads(json.dumps(d, allow_nan=False), parse_constant=refuse)


@pytest.fixture(scope="module")
def regions():
    p = Protocol(57, 57)
    cells = find_cells(p, max_period=3, min_area=1e-3)
    isl = [i for i in fl.find_islands(p, 0.15, max_period=3, grid=3000) if i.kind == "elliptic"]
    tube = fl.island_tube(p, 0.15, isl[0], radii=[0.7, 0.8, 0.9])
    disc = DiscRegion([0.5, -0.8, 0.3], 0.2, period=1, orbit="A")
    return {"cell": cells[0], "island": isl[0], "tube": tube, "disc": disc}


@pytest.mark.parametrize("kind", ["cell", "island", "tube", "disc"])
def test_every_region_has_the_interface(regions, kind):
    r = regions[kind]
    assert isinstance(r, Region)
    c = np.asarray(r.center_float)
    assert c.shape == (3,) and math.isclose(np.linalg.norm(c), 1.0, rel_tol=1e-12)
    assert r.area_sr > 0 and isinstance(r.period, int) and r.period >= 1
    assert r.radius_deg is not None and 0 < r.radius_deg < 90
    d = _strict(r.to_dict())
    assert d["period"] == r.period
    assert math.isclose(d["area_sr"], r.area_sr) and math.isclose(d["radius_deg"], r.radius_deg)
    # the centre, a little inside the ball, is in the region; the antipode of a bed point is not
    inside = 0.9 * c[None, :]
    assert r.contains(inside)[0] and r.contains(inside, validate=False)[0]
    far = 0.9 * np.array([[-c[0], c[1], -c[2]]])
    assert not r.contains(far)[0]


@pytest.mark.parametrize("kind", ["island", "disc", "cell"])
def test_radius_is_that_of_the_cap_of_equal_area(regions, kind):
    r = regions[kind]
    assert math.isclose(cap_radius_deg(r.area_sr), r.radius_deg, rel_tol=1e-6)


@pytest.mark.parametrize("kind", ["cell", "island", "tube", "disc"])
def test_contains_validates(regions, kind):
    with pytest.raises((ValueError, TypeError)):
        regions[kind].contains(np.array([[np.nan, -0.5, 0.0]]))
    with pytest.raises((ValueError, TypeError)):
        regions[kind].contains(np.zeros((2, 2)))


def test_hyperbolic_island_radius_is_null():
    hyp = [i for i in fl.find_islands(Protocol(57, 57), 0.15, max_period=3, grid=3000) if i.kind != "elliptic"]
    assert hyp and all(h.radius_deg is None for h in hyp)
    assert all(_strict(h.to_dict())["radius_deg"] is None for h in hyp)
