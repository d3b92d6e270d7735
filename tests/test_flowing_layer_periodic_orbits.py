"""Periodic orbits: Newton and classification (flowing_layer.periodic_orbits)."""

import math

import numpy as np
import pytest

from pwi_geom import Protocol
import flowing_layer as fl

P = Protocol(57, 57)


def test_periodic_orbit_api():
    x, ok = fl.periodic_orbit(Protocol(90, 90), 0.1, 0.9 * np.array([1, -1, 1]) / math.sqrt(3), 2, radius=0.9)
    assert ok and abs(np.linalg.norm(x) - 0.9) < 1e-10
    with pytest.raises(ValueError, match="period"):
        fl.periodic_orbit(P, 0.1, [0.0, -0.5, 0.0], 0)


def test_classification_of_the_linearisation():
    """elliptic (rotation pair on the unit circle, with its angle), hyperbolic (a modulus > 1),
    degenerate (D f^p = I: kind None); the family eigenvalue 1 is set aside."""
    from flowing_layer.periodic_orbits import _classify

    a = math.radians(40)
    R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])
    kind, lam, rot = _classify(R, True)
    assert kind == "elliptic" and abs(rot - 40) < 1e-9 and len(lam) == 3
    kind, _, rot = _classify(np.diag([2.0, 0.5, 1.0]), True)
    assert kind == "hyperbolic" and rot is None
    assert _classify(np.eye(3), True)[0] is None
    assert _classify(np.diag([-1.0, -1.0, 1.0]), True)[:3:2] == ("elliptic", 180.0)


def test_periodic_points_are_fixed_by_f_p():
    p = Protocol(90, 90)
    x, ok = fl.periodic_orbit(p, 0.1, 0.9 * np.array([1, -1, 1]) / math.sqrt(3), 2)
    assert ok and np.linalg.norm(fl.fl_map(x, p, 0.1, 2) - x) < 1e-9
    assert np.linalg.norm(fl.fl_map(x, p, 0.1, 1) - x) > 1e-3  # period 2, not 1
