"""Symbolic (sympy) output of cells."""

import sympy

from pwi_geom import Protocol, find_cells


def test_9090_closed_forms():
    d = find_cells(Protocol(90, 90), max_period=2)[0].to_sympy()
    assert d["area_sr"] == sympy.pi / 2
    assert sympy.Abs(d["rotation_angle"]) == 2 * sympy.pi / 3
    assert d["radius_rad"] is None
    assert all(sympy.simplify(sympy.Abs(x) - sympy.sqrt(3) / 3) == 0 for x in d["center"])


def test_6060_disc_radius_is_an_arcsine_of_a_surd():
    cells = find_cells(Protocol(60, 60), max_period=3)
    c = [c for c in cells if c.period == 3][0]
    r = sympy.simplify(c.to_sympy()["radius_rad"])
    # asin(sqrt(231)/77) = asin(sqrt(3/77)): a closed form with certified value
    assert sympy.simplify(sympy.sin(r) ** 2 - sympy.Rational(3, 77)) == 0
    lo, hi = c.radius_interval
    assert lo <= float(sympy.N(r, 30)) <= hi


def test_5757_expressions_evaluate_to_certified_values():
    c = find_cells(Protocol(57, 57), max_period=3)[0]
    d = c.to_sympy()
    lo, hi = c.area_interval_sr
    assert lo <= float(sympy.N(d["area_sr"], 40)) <= hi
    ang = float(sympy.N(d["rotation_angle"], 30))
    assert abs(ang - __import__("math").radians(c.rotation_deg)) < 1e-12
