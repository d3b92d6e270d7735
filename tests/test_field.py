"""Field arithmetic: exact zero, signs beyond float64, agreement with arb/sympy oracles."""

import math
import pickle
import random
from fractions import Fraction

import pytest
import sympy
from hypothesis import given, settings, strategies as st

from pwi_geom.field import RealCyclotomicField, field_for_angles


@pytest.fixture(scope="module")
def K120():
    return RealCyclotomicField(120)


def test_degrees_of_fields():
    assert RealCyclotomicField(120).degree == 16
    assert RealCyclotomicField(360).degree == 48
    assert RealCyclotomicField(4).degree == 1
    assert field_for_angles(57, 57).N == 120
    assert field_for_angles("115/2", 90).N == 144


def test_trig_identities_exact(K120):
    K = K120
    for d in range(0, 360, 3):
        s, c = K.sin_deg(d), K.cos_deg(d)
        assert (s * s + c * c - 1).is_zero()
        # addition theorem
        s3, c3 = K.sin_deg(3), K.cos_deg(3)
        assert (K.sin_deg(d + 3) - (s * c3 + c * s3)).is_zero()
    assert (K.cos_deg(60) - Fraction(1, 2)).is_zero()
    assert (K.sin_deg(30) * 2 - 1).is_zero()
    assert (K.cos_deg(45) ** 2 * 2 - 1).is_zero()
    assert not (K.cos_deg(57) - K.cos_deg(54)).is_zero()


def test_signs_of_known_values(K120):
    K = K120
    for d in range(0, 360, 3):
        expect = 0 if d in (90, 270) else (1 if math.cos(math.radians(d)) > 0 else -1)
        assert K.cos_deg(d).sign() == expect, d


def test_sign_of_element_float_rounds_to_zero(K120):
    K = K120
    c = K.cos_deg(57)
    exact = sympy.cos(sympy.pi * 57 / 180)
    # a 60-digit rational approximation: c - approx is ~1e-60, invisible to float64
    approx = Fraction(str(sympy.N(exact, 60)))
    d = c - approx
    assert float(c) == float(approx)
    assert abs(float(d)) < 1e-50
    oracle = sympy.N(exact - sympy.Rational(approx.numerator, approx.denominator), 200)
    assert d.sign() == (1 if oracle > 0 else -1)
    assert (-d).sign() == -d.sign()
    # shift by 1e-70 keeps the sign, by exactly -d gives zero
    assert (d + Fraction(d.sign(), 10 ** 70)).sign() == d.sign()
    assert (d - d).sign() == 0 and (d - d).is_zero()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(-20, 20), min_size=1, max_size=16), st.integers(1, 30))
def test_random_elements_against_sympy(coeffs, den):
    K = RealCyclotomicField(120)
    x = K.from_coeffs([Fraction(a, den) for a in coeffs])
    c = 2 * sympy.cos(2 * sympy.pi / 120)
    val = sympy.N(sum(sympy.Rational(a, den) * c ** i for i, a in enumerate(coeffs)), 80)
    if x.is_zero():
        assert abs(val) < 1e-60
    else:
        assert x.sign() == (1 if val > 0 else -1)
        assert math.isclose(float(x), float(val), rel_tol=1e-12, abs_tol=1e-12)


def test_inverse_and_division(K120):
    K = K120
    rng = random.Random(1)
    for _ in range(20):
        x = K.from_coeffs([Fraction(rng.randint(-9, 9), rng.randint(1, 9)) for _ in range(16)])
        if x.is_zero():
            continue
        assert (x * x.inverse() - 1).is_zero()
        assert ((x / 7) * 7 - x).is_zero()


def test_pickle_roundtrip(K120):
    x = K120.cos_deg(57) * 3 + K120.sin_deg(21)
    y = pickle.loads(pickle.dumps(x))
    assert y == x and y.K is x.K


def test_embedding_of_subfield():
    K4, K120 = RealCyclotomicField(12), RealCyclotomicField(120)
    x = K4.cos_deg(30)
    assert (K120.embed(x) - K120.cos_deg(30)).is_zero()


def test_bad_inputs(K120):
    with pytest.raises(ValueError):
        RealCyclotomicField(0)
    with pytest.raises(ValueError):
        K120.cos_deg(1)  # not a multiple of 3 degrees
    with pytest.raises(ValueError):
        K120.cos_deg(3) + RealCyclotomicField(60).cos_deg(6)


def test_field_degree_guard_and_hash():
    with pytest.raises(ValueError, match="degree"):
        field_for_angles("57.01")
    K = RealCyclotomicField(120)
    assert hash(K(1)) == hash(1) and K(1) == 1
    assert {K(Fraction(1, 2)): 1}[K.cos_deg(60)] == 1


def test_dickson_ladder_large_k():
    K = RealCyclotomicField(360)
    for k in (1, 7, 89, 179, 181, 359):
        c = K.cos_turn(k)
        assert math.isclose(float(c), math.cos(2 * math.pi * k / 360), abs_tol=1e-14)
        assert ((2 * c) ** 2 - 2 - 2 * K.cos_turn(2 * k)).is_zero()
