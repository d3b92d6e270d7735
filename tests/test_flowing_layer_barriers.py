"""Mixing barriers (flowing_layer.barriers)."""

import numpy as np

from pwi_geom import Protocol
import flowing_layer as fl


def test_barrier_orbit_and_finder():
    p = Protocol(45, 45)
    seed = np.array([0.3, -0.7, 0.2])
    orb = fl.barrier_orbit(p, 0.15, seed, 50)
    assert orb.shape == (51, 3)
    np.testing.assert_allclose(orb[17], fl.fl_map(seed, p, 0.15, 17), atol=1e-12)
    sec = fl.poincare_section(p, 0.15, tracers=300, iterations=150)
    s, o = fl.find_barrier(sec, iterations=100)
    assert s is not None and o.shape == (101, 3)
    assert abs(np.linalg.norm(s) - 0.9) < 1e-12
