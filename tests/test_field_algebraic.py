"""Fields of algebraic angles (issue 17): the primitive elements by the norm's derivatives
against the first implementation (a gcd over the new field), and the degree bound."""

import math
from fractions import Fraction

import pytest
import sympy
from flint import arb, fmpq, fmpq_poly

from pwi_geom import field as F
from pwi_geom.angles import parse_degrees
from pwi_geom.field import NumberField, RealCyclotomicField, field_for_angles


def _gens(K0, texts):
    """The generators ``_algebraic_field`` adjoins (cos, sin of each angle, in its order)."""
    angles = [parse_degrees(t) for t in texts]
    items = sorted({a.key: a for a in angles}.items())
    out = []
    for _, a in items:
        mc, ms = a.minpolys()
        out.append((mc, (lambda p, a=a: a.balls(p)[0])))
        out.append((ms, (lambda p, a=a: a.balls(p)[1])))
    return out


def _tower(K0, gens, method):
    K, steps = K0, []
    for mp, ball in gens:
        K, alpha, beta, t = F._adjoin(K, mp, ball, method=method)
        steps.append((K, alpha, beta, t))
    return steps


@pytest.mark.parametrize("N, texts", [
    (12, ["acos((3-sqrt(5))/4)", "acos(1/3)"]),   # degree 16 over Q(cos 30 deg)
    (36, ["acos(1/3)", "atan(2)"]),               # Q(cos 10 deg) with sqrt 2 and sqrt 5: 24
    (4, ["acos(1/3)", "acos(1/4)"]),              # over Q: sqrt 2 and sqrt 15
    (20, ["acos((3-sqrt(5))/4)"]),                # cos in Q(cos 18 deg) already
])
def test_norm_path_equals_gcd_path(N, texts):
    """The same t, the same field (one cached object) and the same alpha and beta (the
    representation in the generator is canonical) by both methods, at every step."""
    K0 = RealCyclotomicField(N)
    gens = _gens(K0, texts)
    new, old = _tower(K0, gens, "norm"), _tower(K0, gens, "gcd")
    assert [s[3] for s in new] == [s[3] for s in old]
    for (L1, a1, b1, _), (L2, a2, b2, _) in zip(new, old):
        assert L1 is L2 and a1 == a2 and b1 == b2
    K = new[-1][0]
    assert K is field_for_angles(*[parse_degrees(t) for t in texts], Fraction(360, N))


@pytest.mark.parametrize("N, texts", [
    (12, ["acos((3-sqrt(5))/4)", "acos(1/3)"]),
    (36, ["acos(1/3)", "atan(2)"]),
    (4, ["acos(1/3)", "acos(1/4)"]),
    (20, ["acos((3-sqrt(5))/4)"]),
    (4, ["acos(sqrt(2)-1)", "acos((sqrt(2)+sqrt(3))/4)"]),
])
def test_sine_by_its_square_equals_the_minimal_polynomial_path(N, texts):
    """Adjoining a sine by ``s^2 = 1 - c^2`` over the field that holds its cosine
    (``_adjoin_sqrt``) gives what adjoining it by its minimal polynomial over Q gives:
    the same t, field, alpha and beta, at every sine of the tower."""
    K0 = RealCyclotomicField(N)
    gens = _gens(K0, texts)
    steps = _tower(K0, gens, "norm")
    for j in range(1, len(gens), 2):
        K, _, cos_img, _ = steps[j - 1]
        if K.degree == 1:
            continue
        w = (fmpq_poly([1]) - cos_img * cos_img) % K.minpoly
        got = F._adjoin_sqrt(K, w, gens[j][1])
        want = F._adjoin(K, gens[j][0], gens[j][1])
        assert got[3] == want[3] and got[0] is want[0] and got[1] == want[1] and got[2] == want[2]


def test_sine_in_the_field_already():
    """``s^2 = w`` with ``s`` in ``K``: ``K(s) = K`` (sqrt 3 over Q(sqrt 2 + sqrt 3))."""
    K = NumberField([1, 0, -10, 0, 1], 3)  # gamma = sqrt 2 + sqrt 3, sqrt 3 = (11 g - g^3)/2
    L, alpha, beta, t = F._adjoin_sqrt(K, fmpq_poly([3]), lambda p: arb(3).sqrt())
    assert L.degree == 4
    b = F.FieldElement(L, beta)
    assert (b * b - 3).is_zero() and b.sign() == 1


@pytest.mark.slow
def test_degree_64_plane_candidate_field():
    """The plane candidate (1/10, 1/8) of the catalogue: its field has degree 64 (the sines
    adjoined by their squares; by their minimal polynomials over Q, of degree 32, the
    norm had degree 1,024 and the build did not finish in 10 minutes); cos and sin exact."""
    from tumbler.periodic import plane_candidates

    c = [x for x in plane_candidates((8, 10), ("right",)) if (str(x.alpha), str(x.beta)) == ("1/10", "1/8")][0]
    p = c.protocol()
    K = p.field
    assert K.degree == 64
    for a in (parse_degrees(c.theta), parse_degrees(c.axis_angle)):
        ca, sa = K.cos_deg(a), K.sin_deg(a)
        assert (ca * ca + sa * sa - 1).is_zero() and sa.sign() == 1
        assert abs(float(ca) - math.cos(math.radians(float(a)))) < 1e-12


def test_norm_path_skips_a_multiple_root():
    """a = sqrt 2 + sqrt 3, b = sqrt 5 - sqrt 2: a + b = sqrt 3 + sqrt 5 = a' + b' for
    (a', b') = (sqrt 3 - sqrt 2, sqrt 5 + sqrt 2), a double root of R(T, 1) whose field has
    degree 4 = max(m, n); neither method may take t = 1 (the gcd has degree 2)."""
    K = NumberField([1, 0, -10, 0, 1], 3)  # sqrt 2 + sqrt 3
    x = sympy.Symbol("x")
    mp = sympy.Poly(sympy.minimal_polynomial(sympy.sqrt(5) - sympy.sqrt(2), x), x)
    g = fmpq_poly([int(c) for c in reversed(mp.all_coeffs())])

    def ball(p):
        return arb(5).sqrt() - arb(2).sqrt()

    chi, den, _ = F._norm_data(K.minpoly, g / g.leading_coefficient(), 1)
    h = fmpq_poly([4, 0, -16, 0, 1])  # sqrt 3 + sqrt 5
    assert chi % (h * h) == 0 and den % h == 0
    L1, a1, b1, t1 = F._adjoin(K, g, ball, method="norm")
    L2, a2, b2, t2 = F._adjoin(K, g, ball, method="gcd")
    assert t1 == t2 == 2 and L1 is L2 and L1.degree == 8 and a1 == a2 and b1 == b2
    r2 = (K.gen ** 3 - 9 * K.gen) / 2  # sqrt 2 in K, then in L
    a, b = L1.from_coeffs(_fracs(a1)), L1.from_coeffs(_fracs(b1))
    r2L = (a ** 3 - 9 * a) / 2
    assert (r2L * r2L - 2).is_zero() and r2L.sign() == 1 and r2.sign() == 1
    assert ((b + r2L) ** 2 - 5).is_zero() and b.sign() == 1


def _fracs(p):
    return [Fraction(int(c.p), int(c.q)) for c in p.coeffs()]


@pytest.mark.parametrize("f, g, t", [
    ([-2, 0, 1], [-3, 0, 1], 1),
    ([1, 0, -10, 0, 1], [-5, 0, 1], 2),
    ([-1, -1, 1], [1, 3, 0, -1, 1], 3),            # golden ratio, a quartic
    ([1, 1, 1, 1, 1], [-2, 0, 0, 1], 1),            # Phi_5 and cbrt 2 (complex roots: pure algebra)
])
def test_norm_data_is_the_tensor_charpoly(f, g, t):
    f, g = fmpq_poly(f), fmpq_poly(g)
    f, g = f / f.leading_coefficient(), g / g.leading_coefficient()
    R, Rp, S = F._norm_data(f, g, t)
    assert R == F._charpoly_sum(f, g, t)
    assert Rp == R.derivative()
    # S = -dR/ds at s = t, against exact interpolation of R(T, s) in s
    n = f.degree() * g.degree()
    pts = list(range(t, t + n + 1))
    vals = [F._charpoly_sum(f, g, s) for s in pts]
    # Lagrange derivative at s = t (the first point): sum_k vals[k] * l_k'(t)
    dR = fmpq_poly([])
    for k, sk in enumerate(pts):
        others = [s for s in pts if s != sk]
        denom = 1
        for s in others:
            denom *= sk - s
        # l_k'(t) = sum_j prod_{i != j} (t - others_i) / denom
        num = 0
        for j in range(len(others)):
            prod = 1
            for i, s in enumerate(others):
                if i != j:
                    prod *= t - s
            num += prod
        dR += vals[k] * fmpq(num, denom)
    assert S == -dR


def test_degree_48_field():
    """The field of acos((3 - sqrt 5)/4), acos(1/3) at G = 50 (over Q(cos 10 deg), degree 6):
    degree 48, the bound; cos and sin exact."""
    a, b = parse_degrees("acos((3-sqrt(5))/4)"), parse_degrees("acos(1/3)")
    K = field_for_angles(a, b, 50)
    assert K.degree == 48 == RealCyclotomicField(36).degree * F._degree_bound([a, b], [4, 2])
    ca, sa, cb, sb = K.cos_deg(a), K.sin_deg(a), K.cos_deg(b), K.sin_deg(b)
    assert ((ca * 4 - 3) ** 2 - 5).is_zero() and (ca * 4 - 3).sign() == -1
    assert (sa * sa + ca * ca - 1).is_zero() and sa.sign() == 1
    assert cb == K(1) / 3 and (sb * sb * 9 - 8).is_zero() and sb.sign() == 1
    assert (K.cos_deg(50) - K.embed(RealCyclotomicField(36).cos_deg(50))).is_zero()


CATALOGUE_1_10_1_4 = ("acos((-sqrt(2)/2+sqrt(sqrt(5)/8+5/8))/(-sqrt(sqrt(5)/8+5/8)-sqrt(2)/2+2))",
                      "acos(-sqrt(sqrt(5)/8+5/8)-sqrt(2)/2+1)")


def test_degree_bound_counts_shared_square_roots():
    """The catalogue's plane candidate (1/10, 1/4): both cosines lie in Q(sqrt 2, sqrt 5,
    sqrt(5/8 + sqrt 5/8)) of degree 8, so the bound is 2^5 = 32, while the product of the
    angles' own bounds (cos of degree 8, sin of degree 16: 16 each, checked by the slow test
    below) is 256, over the limit."""
    a, g = (parse_degrees(t) for t in CATALOGUE_1_10_1_4)
    assert F._degree_bound([a, g], [16, 16]) == 32 < F.MAX_ALGEBRAIC_DEGREE < 256
    assert F._degree_bound([a], [16]) == 16  # the per-angle bound is never beaten by 2^4
    assert F._degree_bound([a, a], [16, 16]) == 16  # (a repeated angle shares every node)


@pytest.mark.slow
def test_catalogue_field_has_the_bound_degree():
    """The field of that candidate is built and has degree 32, the bound (and the texts'
    minimal polynomials are sympy's, which take about a minute for the first text)."""
    from pwi_geom.angles import _minpoly

    from pwi_geom import Protocol

    a, g = (parse_degrees(t) for t in CATALOGUE_1_10_1_4)
    per = [min(2 * mc.degree(), 2 * ms.degree(), mc.degree() * ms.degree())
           for mc, ms in (x.minpolys() for x in (a, g))]
    assert per == [16, 16]
    assert [x.minpolys() for x in (a, g)] == [(_minpoly(x.cos), _minpoly(x.sin)) for x in (a, g)]
    K = Protocol(CATALOGUE_1_10_1_4[0], CATALOGUE_1_10_1_4[0], CATALOGUE_1_10_1_4[1]).field
    assert K.degree == 32 == F._degree_bound([a, g], per)
    ca, sa = K.cos_deg(a), K.sin_deg(a)
    assert (ca * ca + sa * sa - 1).is_zero() and sa.sign() == 1


@pytest.mark.parametrize("texts, G", [
    (["acos(1/3)", "atan(2)"], 90), (["acos(1/3)", "acos(1/4)"], 45),
    (["acos((3-sqrt(5))/4)", "asin(sqrt(5)/4)"], 90), (["acos((3-sqrt(5))/4)", "acos(1/3)"], 72),
    (["acos(sqrt(2)-1)", "acos((sqrt(2)+sqrt(3))/4)"], 30),
])
def test_degree_bound_is_above_the_true_degree(texts, G):
    angles = [parse_degrees(t) for t in texts]
    per = [min(2 * mc.degree(), 2 * ms.degree(), mc.degree() * ms.degree())
           for mc, ms in (x.minpolys() for x in angles)]
    K = field_for_angles(*angles, G)
    K0 = field_for_angles(G)
    assert K.degree <= K0.degree * F._degree_bound(angles, per) <= K0.degree * per[0] * per[1]


# -- minimal polynomials of the angles' texts (flint norms) against sympy ------------------
@pytest.mark.parametrize("text", [
    "acos(1/3)", "asin(1/3)", "atan(2)", "90-acos(1/3)", "180-asin(2/7)", "-atan(3/4)", "270+acos(-1/5)",
    "acos((3-sqrt(5))/4)", "acos(sqrt(2)-1)", "acos((sqrt(2)+sqrt(3))/4)", "acos((1+sqrt(2)*sqrt(3))/5)",
    "atan(sqrt(2)/sqrt(3))", "asin(1/(1+sqrt(2)))", "acos(sqrt(sqrt(2)-1))", "acos(sqrt(2)*sqrt(2)/3)",
    "acos((sqrt(3)-sqrt(2))*(sqrt(3)+sqrt(2))/7)",
    "acos(-sqrt(sqrt(5)/8+5/8)-sqrt(2)/2+1)", "90+atan(sqrt(5)-2*sqrt(3)/3)",
])
def test_minpolys_agree_with_sympy(text):
    """The same monic minimal polynomials as sympy's minimal_polynomial of the closed forms
    (including values that are rational or zero written with square roots)."""
    from pwi_geom.angles import _minpoly

    a = parse_degrees(text)
    if not hasattr(a, "minpolys"):  # a rational number of degrees (decided from the minpolys)
        return
    assert a.minpolys() == (_minpoly(a.cos), _minpoly(a.sin))


def test_node_minpoly_of_zero_and_rational_values():
    from pwi_geom.angles import _Parser, _node_minpoly

    def mp(text):
        return _node_minpoly(_Parser(f"acos({text})", "x").angle()[3])

    x = fmpq_poly([0, 1])
    assert mp("sqrt(2)*sqrt(2)-2") == x
    assert mp("sqrt(sqrt(2)*sqrt(2)-2)") == x           # sqrt of an exact 0
    assert mp("(sqrt(3)-sqrt(2))*(sqrt(3)+sqrt(2))/2") == x - fmpq(1, 2)
    assert mp("1/(sqrt(2)+1)-sqrt(2)") == x + 1
    assert mp("sqrt(3/4)") == x * x - fmpq(3, 4)


@pytest.mark.slow
def test_every_plane_candidate_is_within_the_degree_limit():
    """All 132 plane candidates of denominators up to 12 (52 of them over the limit by the
    product bound) have a degree bound of at most 64 (parsing the 264 texts: about a minute)."""
    import math

    from tumbler.periodic import plane_candidates

    worst, old_refused = 0, 0
    for c in plane_candidates((2, 3, 4, 5, 6, 8, 10, 12), ("right",)):
        angs = [parse_degrees(c.theta), parse_degrees(c.axis_angle)]
        alg = [a for _, a in sorted({a.key: a for a in angs if hasattr(a, "key")}.items())]
        rat = [a for a in angs if not hasattr(a, "key")]
        K0 = field_for_angles(*rat) if rat else RealCyclotomicField(4)
        per = [min(2 * mc.degree(), 2 * ms.degree(), mc.degree() * ms.degree())
               for mc, ms in (a.minpolys() for a in alg)]
        old_refused += K0.degree * math.prod(per) > F.MAX_ALGEBRAIC_DEGREE
        worst = max(worst, K0.degree * F._degree_bound(alg, per))
    assert worst == 64 and old_refused == 52
