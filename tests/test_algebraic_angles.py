"""Algebraic angles: acos/asin/atan of real algebraic numbers, their
number fields, and exact cells at such protocols checked against float iteration."""

import json
import math
import pickle

import numpy as np
import pytest
import sympy

from pwi_geom import Protocol, find_cells, forward, parse_degrees
from pwi_geom.angles import AlgebraicAngle
from pwi_geom.field import MAX_ALGEBRAIC_DEGREE, NumberField, RealCyclotomicField, field_for_angles
from fractions import Fraction
from tumbler.cli import main

RIGHT60 = ("acos(1/3)", "acos(1/3)", 60, "right")


# -- the grammar ------------------------------------------------------------
@pytest.mark.parametrize("text, degrees", [
    ("acos(1/2)", 60), ("asin(-1/2)", -30), ("atan(1)", 45), ("acos(-1)", 180), ("acos(sqrt(2)/2)", 45),
    ("acos((sqrt(5)-1)/4)", 72), ("-asin(1)", -90), ("90-acos(1/2)", 30), ("acos(0.5)", 60),
    ("atan(sqrt(3))", 60), ("acos(-sqrt(3)/2)", 150)])
def test_rational_degrees_are_recognised_exactly(text, degrees):
    v = parse_degrees(text)
    assert isinstance(v, Fraction) and v == degrees


@pytest.mark.parametrize("text, value", [
    ("acos(1/3)", math.degrees(math.acos(1 / 3))), ("atan(2)", math.degrees(math.atan(2))),
    ("acos((3-sqrt(5))/4)", math.degrees(math.acos((3 - math.sqrt(5)) / 4))),
    ("-acos(1/3)", -math.degrees(math.acos(1 / 3))), ("asin(1/3)", math.degrees(math.asin(1 / 3))),
    ("180-atan(2)", 180 - math.degrees(math.atan(2))), ("acos(3/5)", math.degrees(math.acos(0.6)))])
def test_algebraic_values(text, value):
    v = parse_degrees(text)
    assert isinstance(v, AlgebraicAngle)
    assert float(v) == pytest.approx(value, abs=1e-12)
    c, s = (float(x) for x in (v.cos, v.sin))
    assert c == pytest.approx(math.cos(math.radians(value)), abs=1e-12)
    assert s == pytest.approx(math.sin(math.radians(value)), abs=1e-12)
    assert parse_degrees(v.text) == v  # the canonical text parses back


@pytest.mark.parametrize("text, word", [
    ("acos(2)", "-1 <= X <= 1"), ("asin(-1.5)", "-1 <= X <= 1"), ("acos(pi/4)", "'pi' is not in the grammar"),
    ("acos(1/3", "expected )"), ("acos(x)", "'x' is not in the grammar"), ("acos(1/0)", "division by zero"),
    ("acos(sqrt(-2)/4)", "sqrt of a negative"), ("acos(2**2)", "'**' is not in the grammar"),
    ("cos(1/3)", "'cos' is not in the grammar"), ("acos(1/3)+1", "unexpected"), ("45+acos(1/3)", "multiple of 90"),
    ("acos(" + "(" * 20 + "0" + ")" * 21, "nesting"), ("acos(acos(0))", "expected a number"), ("acos(" + "1" * 40 + ")", "at most 30 digits"),
    ("atan(" + "+".join(f"sqrt({r})" for r in (2, 3, 5, 6, 7, 10, 11)) + ")", "at most 6 distinct sqrt"),
    ("atan(sqrt(2+sqrt(2))+sqrt(2+sqrt(3))+sqrt(3)+sqrt(5)+sqrt(11)+sqrt(13))", "at most 6 distinct sqrt"), ("acos(__import__('os'))", "not in the grammar"),
    ("acos(" + "1+" * 120 + "1)", "at most 200 characters")])
def test_bad_algebraic_angles_one_line(text, word):
    with pytest.raises(ValueError) as e:
        parse_degrees(text, "theta_x")
    msg = str(e.value)
    assert msg.startswith("theta_x") and word in msg and "\n" not in msg and len(msg) < 400, msg


def test_exact_equality_and_hashing():
    a = parse_degrees("acos(1/3)")
    assert a == parse_degrees(" acos( 2/6 ) ") and hash(a) == hash(parse_degrees("acos(2/6)"))
    assert parse_degrees("asin(1/3)") == parse_degrees("90-acos(1/3)")
    assert parse_degrees("atan(2*sqrt(2))") == a  # tan = sin/cos = 2 sqrt 2
    assert a != parse_degrees("acos(-1/3)") and a != Fraction(70)
    assert parse_degrees("-acos(1/3)") % 180 == 180 - a
    assert Fraction(70) < a < Fraction(71) and a < parse_degrees("acos(-1/3)")


def test_protocol_prints_as_written_and_compares_by_value():
    assert Protocol("acos(1/2)", 57) == Protocol(60, 57) and hash(Protocol("acos(1/2)", 57)) == hash(Protocol(60, 57))
    assert repr(Protocol("acos(1/2)", 57)) == "Protocol('acos(1/2)', 57)"
    assert repr(Protocol("asin(-1/2)", 57)) == "Protocol(150, 57)"  # reduced modulo 180
    p = Protocol(*RIGHT60)
    assert repr(p) == "Protocol('acos(1/3)', 'acos(1/3)', axis_angle='60', sense='right')"
    d = p.to_dict()
    assert d["theta_z"] == "acos(1/3)" and d["theta_z_deg"] == pytest.approx(70.52877936550931)
    assert Protocol(sympy.acos(sympy.Rational(1, 3)), "acos(1/3)", 60, "right") == p
    q = pickle.loads(pickle.dumps(p))
    assert q == p and repr(q) == repr(p)
    assert Protocol("-acos(1/3)", 57).theta_z == 180 - parse_degrees("acos(1/3)")
    with pytest.raises(ValueError, match="axis_angle must be in the open range"):
        Protocol(57, 57, "180+acos(1/3)")
    assert float(Protocol(57, 57, "90+acos(1/3)").axis_angle) == pytest.approx(160.52877936550931)


# -- the number field -----------------------------------------------------------
def test_field_of_the_spec_example():
    p = Protocol(*RIGHT60)
    K = p.field
    assert K.degree == 4 and not K.is_cyclotomic  # Q(sqrt 2, sqrt 3)
    for row in p.exact_actions[1].rotation:
        for x in row:
            assert x.K is K
    # the generator is sqrt 2 + sqrt 3 up to scaling: its field contains both
    r2 = K.sin_deg(p.theta_z) * 3 / 2
    r3 = K.sin_deg(60) * 2
    assert (r2 * r2 - 2).is_zero() and (r3 * r3 - 3).is_zero() and r2.sign() == 1 and r3.sign() == 1
    assert sympy.simplify((r2 * r3).to_sympy() - sympy.sqrt(6)) == 0
    # float geometry agrees with the exact one
    R = np.array([[float(x) for x in row] for row in p.exact_actions[0].rotation])
    t = math.acos(1 / 3)
    assert np.allclose(R, [[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]])


def test_field_degrees_and_refusal():
    a, b = parse_degrees("acos(1/3)"), parse_degrees("atan(2)")
    assert field_for_angles(parse_degrees("acos(3/5)"), 90).degree == 1
    assert field_for_angles(a, a, 90).degree == 2
    assert field_for_angles(a, b, 90).degree == 4  # sqrt 2 and sqrt 5
    assert field_for_angles(a, 57, 90).degree == 16  # sqrt 2 = 2 cos 45 deg is in Q(cos 3 deg) already
    assert field_for_angles(a, 50, 90).degree == 12  # Q(cos 10 deg) (degree 6) does not hold sqrt 2
    with pytest.raises(ValueError, match=f"degree <= {MAX_ALGEBRAIC_DEGREE} for algebraic angles") as e:
        Protocol("acos(1/3)", "atan(2)", "1/7").field
    assert "degree up to" in str(e.value)


def test_general_field_pickles_and_embeds():
    p = Protocol(*RIGHT60)
    e = p.exact_actions[0].cut_normal[0]
    assert pickle.loads(pickle.dumps(e)) == e
    K = NumberField([-2, 0, 1], 1)
    assert K is NumberField([-4, 0, 2], 1) and (K.gen ** 2 - 2).is_zero() and K.gen.sign() == 1
    assert pickle.loads(pickle.dumps(K.gen)) == K.gen
    assert RealCyclotomicField(120).is_cyclotomic and isinstance(RealCyclotomicField(120), NumberField)


# -- exact cells at algebraic protocols, against float iteration -----------------------
def test_spec_example_tiles_the_hemisphere():
    p = Protocol(*RIGHT60)
    cells = find_cells(p, max_period=6, min_area=0.0)
    lo = sum(c.area_interval_sr[0] for c in cells)
    hi = sum(c.area_interval_sr[1] for c in cells)
    assert lo <= 2 * math.pi <= hi and hi - lo < 1e-9
    assert all(c.shape == "polygon" for c in cells)
    # every cell returns under f^period (independent float iteration of its centre and nearby points)
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(2000, 3))
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    pts[:, 1] = -np.abs(pts[:, 1])
    back = forward(pts, p, 6)
    assert np.mean(np.linalg.norm(back - pts, axis=1) < 1e-9) > 0.999  # f^6 = identity (spec)
    q = Protocol("acos(1/3)", "acos(1/3)", 61, "right")
    back = forward(pts, q, 6)
    assert np.mean(np.linalg.norm(back - pts, axis=1) < 1e-9) < 0.9


def test_cli_cells_json_algebraic(capsys):
    assert main(["cells", "acos(1/3)", "acos(1/3)", "--axis-angle", "60", "--sense", "right", "--json",
                 "--max-period", "6", "--min-area", "0"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["protocol"]["theta_z"] == "acos(1/3)"
    lo = sum(c["area_interval_sr"][0] for c in d["cells"])
    hi = sum(c["area_interval_sr"][1] for c in d["cells"])
    assert lo <= 2 * math.pi <= hi


def test_cli_errors_one_line(capsys):
    for args in (["cells", "acos(2)", "57"], ["cells", "57", "acos(pi/4)"], ["pwi", "acos(1/3", "57"]):
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len([line for line in err if "error" in line]) == 1
    assert main(["cells", "-acos(1/3)", "57", "--max-period", "1"]) == 0
    assert "reduced modulo 180 to 180-acos(1/3)" in capsys.readouterr().err


@pytest.mark.parametrize("G, periodic", [("60", True), ("61", False)])
def test_atlas_certifies_periodicity_at_algebraic_angles(G, periodic, capsys):
    assert main(["atlas", "--theta-z", "acos(1/3)", "--theta-x", "acos(1/3)", "--axis-angle", G, "--sense",
                 "right", "--max-period", "12", "--json", "--no-progress"]) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["protocols"]
    # the exact angles as typed beside their floats in degrees
    assert out["grid_exact"] == {"theta_z": ["acos(1/3)"], "theta_x": ["acos(1/3)"], "axis_angle": [G]}
    assert out["grid"]["theta_z"] == [pytest.approx(math.degrees(math.acos(1 / 3)), abs=1e-12)]
    assert row["periodic"] is periodic
    if periodic:
        assert row["periodic_period"] == 6 and row["coverage_upper"] == 0.0
    else:
        assert row["largest"]["shape"] == "disc"  # a rotation of infinite order: not periodic


def test_sqrt_limit_counts_distinct_radicands():
    """The degree bound 2^k counts distinct sqrt(...): a repeated sqrt(2) adds
    no degree, so seven of them parse (X = 7 sqrt 2, degree 2), and the
    nested sqrt(2+sqrt(2)) counts as two (itself and sqrt(2))."""
    v = parse_degrees("atan(" + "+".join(["sqrt(2)"] * 7) + ")")
    assert float(v) == pytest.approx(math.degrees(math.atan(7 * math.sqrt(2))), abs=1e-12)
    assert v == parse_degrees("atan(7*sqrt(2))")
    ok = "acos((sqrt(2+sqrt(2))-sqrt(2))/2+sqrt(2)/4)"  # two distinct: sqrt(2+sqrt(2)) and sqrt(2)
    assert float(parse_degrees(ok)) == pytest.approx(math.degrees(math.acos(
        (math.sqrt(2 + math.sqrt(2)) - math.sqrt(2)) / 2 + math.sqrt(2) / 4)), abs=1e-12)
    with pytest.raises(ValueError, match="at most 6 distinct sqrt"):
        parse_degrees("acos((sqrt(2+sqrt(2))+sqrt(3)+sqrt(5)+sqrt(7)+sqrt(11)+sqrt(13))/40)")
