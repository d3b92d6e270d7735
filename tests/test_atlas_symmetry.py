"""The symmetries of protocol space used by the atlas: the exchange
theta_z <-> theta_x (both models, both senses, any G) and the mirrors (the
piecewise isometry only), tested on the maps and on atlas values against
direct computation."""

import math

import numpy as np
import pytest
from test_atlas import _same  # one summary comparison (tests/ is on the path)

import flowing_layer as fl
from pwi_geom import Protocol, action_map, backward_coverage, forward
from tumbler.atlas import atlas, atlas_json, orbit_keys, protocol_summary
from tumbler.atlas.core import fl_summary


def _bed(n=4000, seed=3):
    q = np.random.default_rng(seed).normal(size=(n, 3))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[:, 1] = -np.abs(q[:, 1])
    return q


def _exchange_mirror(p: Protocol) -> np.ndarray:
    """The reflection in the vertical plane that swaps the downstream ends of U and W."""
    d_u, d_w = (np.asarray(a.downstream, float) for a in p.actions)
    b = (d_u - d_w) / np.linalg.norm(d_u - d_w)
    return np.eye(3) - 2 * np.outer(b, b)


CASES = [(37, 71, 90, "paper"), (37, 71, 60, "paper"), (37, 71, 130, "right"), (80, 25, 45, "right")]


@pytest.mark.parametrize("tz, tx, G, sense", CASES)
def test_exchange_conjugates_the_pwi(tz, tx, G, sense):
    """M (W_tx o U_tz) M^-1 = U_tx o W_tz, the protocol (tx, tz) started with W."""
    p, h = Protocol(tz, tx, G, sense), Protocol(tx, tz, G, sense)
    M = _exchange_mirror(p)
    assert np.allclose(M @ np.asarray(p.actions[0].downstream, float), p.actions[1].downstream)
    q = _bed()
    lhs = forward(q @ M.T, p) @ M.T
    rhs = action_map(action_map(q, h, "W"), h, "U")
    assert np.abs(lhs - rhs).max() < 1e-12
    # the test can fail: (tx, tz) started with U is another map
    assert np.abs(lhs - forward(q, h)).max() > 0.1


@pytest.mark.parametrize("tz, tx, G, sense", CASES)
def test_exchange_conjugates_the_flowing_layer(tz, tx, G, sense):
    e = 0.15
    p, h = Protocol(tz, tx, G, sense), Protocol(tx, tz, G, sense)
    M = _exchange_mirror(p)
    q = 0.95 * _bed(2000)
    lhs = fl.flow(fl.flow(q @ M.T, p, "U", e, math.radians(tz)), p, "W", e, math.radians(tx)) @ M.T
    rhs = fl.flow(fl.flow(q, h, "W", e, math.radians(tz)), h, "U", e, math.radians(tx))
    assert np.abs(lhs - rhs).max() < 1e-6


@pytest.mark.parametrize("sense", ["paper", "right"])
def test_mirrors_conjugate_the_pwi_but_not_the_flowing_layer(sense):
    """z -> -z maps (tz, tx, G) to (tz, 180 - tx, 180 - G) in the piecewise
    isometry (a reversed action is the action by 180 - t there), not in the
    flowing layer (a half turn is not the identity): the atlas fills the
    cells and Phi by the mirrors, never the islands."""
    tz, tx, G, e = 37, 71, 60, 0.15
    p, p2 = Protocol(tz, tx, G, sense), Protocol(tz, 180 - tx, 180 - G, sense)
    Mz = np.diag([1.0, 1.0, -1.0])
    q = _bed(2000)
    assert np.abs(forward(q @ Mz, p) @ Mz - forward(q, p2)).max() < 1e-12
    q = 0.95 * q
    lhs = fl.flow(fl.flow(q @ Mz, p, "U", e, math.radians(tz)), p, "W", e, math.radians(tx)) @ Mz
    rhs = fl.flow(fl.flow(q, p2, "U", e, math.radians(tz)), p2, "W", e, math.radians(180 - tx))
    assert np.abs(lhs - rhs).max() > 0.1


def test_orbit_keys_with_the_exchange():
    keys = orbit_keys(30, 50, 90, exchange=True)
    assert len(keys) == 8 and keys[:4] == orbit_keys(30, 50, 90)
    assert set(keys) == {(90, a, b) for a, b in [(30, 50), (30, 130), (150, 50), (150, 130),
                                                 (50, 30), (130, 30), (50, 150), (130, 150)]}


@pytest.mark.parametrize("G, sense", [(60, "paper"), (60, "right"), (90, "paper")])
def test_exchange_filled_cells_equal_direct_computation(G, sense):
    P, A = 5, 1e-3
    angles = [40, 65, 140]
    ds = atlas(angles, angles, [G], sense=sense, max_period=P, min_area=A)
    d = {(p["theta_z"], p["theta_x"]): p for p in atlas_json(ds)["protocols"]}
    # (65, 40) is the exchange image of (40, 65) and is not computed
    assert d[(40.0, 65.0)]["computed"] and not d[(65.0, 40.0)]["computed"]
    n_classes = len({min(orbit_keys(a, b, G, exchange=True)) for a in angles for b in angles})
    assert int(ds.computed.sum()) == n_classes < 9
    for (a, b), p in d.items():
        _same(p, protocol_summary(Protocol(a, b, G, sense), P, A))
    # the test can fail: the exchanged protocol is not simply any other protocol
    a, b = (protocol_summary(Protocol(x, y, G, sense), P, A) for x, y in [(40, 65), (40, 140)])
    assert (a["n_cells"], a["coverage_upper"]) != (b["n_cells"], b["coverage_upper"])


def test_exchange_halves_the_g90_domain():
    ds = atlas(range(0, 91, 30), range(0, 91, 30), [90], max_period=2, min_area=1e-2)
    assert int(ds.computed.sum()) == 10  # the triangle theta_z <= theta_x of a 4 x 4 grid
    c = ds.computed.sel(axis_angle=90).values
    assert np.array_equal(c, np.triu(np.ones((4, 4), bool)))


def test_phi_uses_the_mirrors_not_the_exchange():
    settings = {"phi_surface_distance": 0.02, "phi_iterations": 5, "phi_pixels": 40}
    ds = atlas([40, 65, 140], [65], [90], max_period=2, min_area=1e-2, phi=True, **settings)
    d = {p["theta_z"]: p for p in atlas_json(ds)["protocols"]}
    assert d[140.0]["phi_computed"] is False and d[140.0]["computed"] is False  # mirror of (40, 65)
    assert d[65.0]["phi_computed"] is True
    for tz, p in d.items():
        assert p["phi"] == backward_coverage(Protocol(tz, 65), 0.02, 5, 40)  # mirror images: exactly
    ds2 = atlas([40, 65], [40, 65], [90], max_period=2, min_area=1e-2, phi=True, **settings)
    got = atlas_json(ds2)["protocols"]
    swapped = next(p for p in got if (p["theta_z"], p["theta_x"]) == (65.0, 40.0))
    assert swapped["computed"] is False and swapped["phi_computed"] is True
    assert swapped["phi"] == backward_coverage(Protocol(65, 40), 0.02, 5, 40)


def test_islands_are_computed_at_every_point():
    opts = {"grid": 300, "boundary": False}
    ds = atlas([30, 150], [45], [90], max_period=2, min_area=1e-2, eps=[0.15], fl_max_period=2,
               fl_options=opts)
    assert ds.computed.values.ravel().tolist() == [True, False]  # the cells are filled
    for i, tz in enumerate([30, 150]):
        ref = fl_summary(Protocol(tz, 45), 0.15, 2, **opts)
        assert int(ds.fl_n_orbits.values[i, 0, 0, 0]) == ref["n_orbits"]
        assert float(ds.fl_island_area_sr.values[i, 0, 0, 0]) == ref["island_area_sr"]


def test_single_axis_islands_are_missing_not_invented():
    """One axis: the flowing-layer map is integrable; the finder would report
    overlapping 'islands' summing to more than the section (31.7 sr were seen
    at (0, 50)); the atlas leaves the values missing instead."""
    ds = atlas([0], [57], [90], max_period=2, min_area=1e-2, eps=[0.15])
    fl_entry = atlas_json(ds)["protocols"][0]["fl"][0]
    assert fl_entry == {"eps": 0.15, "island_area_sr": None, "n_orbits": None, "largest": None}
    assert int(ds.fl_n_orbits.values.ravel()[0]) == -1


@pytest.mark.parametrize("tz, tx, G", [(37, 71, 60), (1, 2, 100), ("57.5", 123, 90), (89, 91, 45)])
def test_phi_is_exactly_mirror_invariant(tz, tx, G):
    """The pixel grid is mirror symmetric and the cut normals are the exact
    geometry rounded once, so the three mirror images count the same pixels."""
    from fractions import Fraction

    a, b = Fraction(tz), Fraction(tx)
    ref = backward_coverage(Protocol(a, b, G), 0.01, 40, 51)
    for p in [(a, 180 - b, 180 - G), (180 - a, b, 180 - G), (180 - a, 180 - b, G)]:
        assert backward_coverage(Protocol(*p), 0.01, 40, 51) == ref
