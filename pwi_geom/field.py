"""Exact arithmetic in the real cyclotomic field ``Q(cos(2 pi / N))``.

All rotation matrices of a protocol whose angles are rational numbers of
degrees have entries in such a field.  An element is stored as a polynomial
with rational coefficients in the generator ``c = 2 cos(2 pi / N)``, reduced
modulo the minimal polynomial of ``c`` (python-flint's ``fmpq_poly``).

* exact zero test: the reduced polynomial is zero (the minimal polynomial is
  irreducible and the representation is canonical);
* exact sign: evaluation of the polynomial on a certified ball (``arb``)
  around ``c`` at doubling precision until the ball excludes zero (the
  algorithm of e-antic); this terminates because the element is not zero.

Elements pickle as their coefficient list (flint objects themselves do not).

Examples
--------
>>> K = RealCyclotomicField(120)          # multiples of 3 degrees
>>> K.degree
16
>>> s, c = K.sin_deg(57), K.cos_deg(57)
>>> (s * s + c * c - 1).is_zero()
True
>>> (K.cos_deg(60) - K(1) / 2).is_zero()
True
>>> K.cos_deg(57).sign(), K.cos_deg(93).sign(), K.cos_deg(90).sign()
(1, -1, 0)
"""

from __future__ import annotations

import math
import threading
from fractions import Fraction
from functools import lru_cache

from flint import arb, arb_poly, ctx, fmpq, fmpq_poly, fmpz_poly

__all__ = ["RealCyclotomicField", "FieldElement", "field_for_angles", "MAX_DEGREE"]

#: largest field degree accepted (exact arithmetic cost grows about as its square)
MAX_DEGREE = 1200


#: every ``N`` above this has ``phi(N) / 2 > MAX_DEGREE`` (see :func:`_cyclotomic_degree`)
_MAX_N = 8 * MAX_DEGREE ** 2


def _euler_phi(n: int) -> int:
    """Euler's totient by trial division (only called for ``n <= 2 * _MAX_N``)."""
    result, m, p = n, n, 2
    while p * p <= m:
        if m % p == 0:
            while m % p == 0:
                m //= p
            result -= result // p
        p += 1
    if m > 1:
        result -= result // m
    return result


def _cyclotomic_degree(N: int) -> tuple[int, bool]:
    """``(degree, exact)`` of ``Q(cos 2pi/N)``: ``phi(N)/2`` (1 for ``N <= 2``) when
    ``N <= 8 MAX_DEGREE^2``; otherwise a lower bound over the limit, found without
    factoring ``N``: ``phi(n) >= sqrt(n/2)`` for every ``n >= 1``, so the degree is at
    least ``ceil(sqrt(N/2)/2) > MAX_DEGREE``.

    >>> _cyclotomic_degree(120), _cyclotomic_degree(2)
    ((16, True), (1, True))
    >>> _cyclotomic_degree(10 ** 20 + 39)
    (3535533906, False)
    """
    if N <= 2:
        return 1, True
    if N <= _MAX_N:
        return _euler_phi(N) // 2, True
    k = math.isqrt(N // 8)  # the least k with 8 k^2 >= N is ceil(sqrt(N/2)/2)
    return (k if 8 * k * k >= N else k + 1), False


_prec_lock = threading.RLock()


class _Precision:
    """Context manager setting flint's global working precision (bits)."""

    def __init__(self, bits: int):
        self.bits = bits

    def __enter__(self):
        _prec_lock.acquire()
        self.old = ctx.prec
        ctx.prec = self.bits
        return self

    def __exit__(self, *exc):
        ctx.prec = self.old
        _prec_lock.release()
        return False


def _to_fmpq(x) -> fmpq:
    if isinstance(x, fmpq):
        return x
    if isinstance(x, bool):
        raise TypeError("booleans are not field elements")
    if isinstance(x, int):
        return fmpq(x)
    if isinstance(x, Fraction):
        return fmpq(x.numerator, x.denominator)
    raise TypeError(f"cannot convert {type(x).__name__} to an exact rational")


class RealCyclotomicField:
    """The field ``Q(cos(2 pi / N))`` of degree ``phi(N)/2`` (1 for ``N <= 2``).

    Fields are cached per ``N``: ``RealCyclotomicField(120) is
    RealCyclotomicField(120)``.  ``sin`` of angles is available when ``N`` is a
    multiple of 4 (``sin x = cos(x - pi/2)``).
    """

    _cache: dict[int, "RealCyclotomicField"] = {}

    def __new__(cls, N: int):
        if isinstance(N, bool) or not isinstance(N, int) or N < 1:
            raise ValueError(f"N must be a positive integer, got {N!r}")
        try:
            return cls._cache[N]
        except KeyError:
            pass
        self = super().__new__(cls)
        self.N = N
        deg, exact = _cyclotomic_degree(N)
        if deg > MAX_DEGREE:
            from .angles import abbreviate

            raise ValueError(
                f"the angles need the field Q(cos 2pi/N) with N = {abbreviate(N)}, of degree "
                f"{'' if exact else 'at least '}{abbreviate(deg)}; tumbler supports degree "
                f"<= {MAX_DEGREE} (angles to about 0.1 degree, e.g. 57.3); give coarser angles")
        if N <= 2:
            self.minpoly = fmpq_poly([-2 if N == 1 else 2, 1])  # c = 2 or -2
        else:
            self.minpoly = fmpq_poly(fmpz_poly.cos_minpoly(N).coeffs())
        self.degree = self.minpoly.degree()
        self._cos_cache: dict[int, FieldElement] = {}
        self._gen_balls: dict[int, arb] = {}
        self.zero = FieldElement(self, fmpq_poly([]))
        self.one = FieldElement(self, fmpq_poly([1]))
        self.gen = FieldElement(self, fmpq_poly([0, 1]) % self.minpoly)
        cls._cache[N] = self
        return self

    def __reduce__(self):
        return (RealCyclotomicField, (self.N,))

    def __repr__(self):
        return f"RealCyclotomicField({self.N})"

    # -- construction -------------------------------------------------------
    def __call__(self, x) -> "FieldElement":
        """Embed an int, Fraction, fmpq or element of this field."""
        if isinstance(x, FieldElement):
            if x.K is self:
                return x
            return self.embed(x)
        return FieldElement(self, fmpq_poly([_to_fmpq(x)]))

    def from_coeffs(self, coeffs) -> "FieldElement":
        """Element ``sum coeffs[i] * c**i`` (reduced); coefficients rational."""
        p = fmpq_poly([_to_fmpq(Fraction(a) if isinstance(a, str) else a) for a in coeffs])
        return FieldElement(self, p % self.minpoly)

    def cos_turn(self, k: int) -> "FieldElement":
        """``cos(2 pi k / N)`` exactly."""
        k %= self.N
        e = self._cos_cache.get(k)
        if e is None:
            # Dickson polynomials D_j(c) = 2 cos(j * 2 pi / N): D_0 = 2, D_1 = c,
            # D_{2j} = D_j^2 - 2, D_{2j+1} = D_j D_{j+1} - c (binary ladder).
            M = self.minpoly
            c = fmpq_poly([0, 1]) % M
            a, b = fmpq_poly([2]), c  # (D_j, D_{j+1}) with j = 0
            for bit in bin(k)[2:]:
                if bit == "1":
                    a, b = (a * b - c) % M, (b * b - 2) % M
                else:
                    a, b = (a * a - 2) % M, (a * b - c) % M
            e = FieldElement(self, a / 2)
            self._cos_cache[k] = e
        return e

    def _turns(self, deg) -> int:
        t = Fraction(deg) * self.N / 360
        if t.denominator != 1:
            raise ValueError(
                f"angle {deg} degrees is not a multiple of 360/{self.N} degrees; "
                f"use field_for_angles to choose the field")
        return int(t)

    def cos_deg(self, deg) -> "FieldElement":
        """``cos(deg degrees)`` exactly; ``deg`` must be a multiple of ``360/N``."""
        return self.cos_turn(self._turns(deg))

    def sin_deg(self, deg) -> "FieldElement":
        """``sin(deg degrees)`` exactly; needs ``N`` divisible by 4."""
        if self.N % 4:
            raise ValueError(f"sin needs N divisible by 4, field has N = {self.N}")
        return self.cos_turn(self._turns(Fraction(deg) - 90))

    def embed(self, x: "FieldElement") -> "FieldElement":
        """Embed an element of a subfield ``Q(cos 2pi/M)`` with ``M | N``."""
        M = x.K.N
        if self.N % M:
            raise ValueError(f"cannot embed Q(cos 2pi/{M}) into Q(cos 2pi/{self.N})")
        c_small = self.cos_turn(self.N // M) * 2
        acc = self.zero
        for a in reversed(x.coeffs()):
            acc = acc * c_small + self(a)
        return acc

    # -- numerics -------------------------------------------------------------
    def gen_ball(self, prec: int) -> arb:
        """Certified ball around ``2 cos(2 pi / N)`` at ``prec`` bits."""
        b = self._gen_balls.get(prec)
        if b is None:
            with _Precision(prec):
                b = 2 * (2 * arb.pi() / self.N).cos()
            self._gen_balls[prec] = b
        return b


class FieldElement:
    """An element of a :class:`RealCyclotomicField`; immutable."""

    __slots__ = ("K", "p")

    def __init__(self, K: RealCyclotomicField, p: fmpq_poly):
        self.K = K
        self.p = p

    # -- pickling: flint objects do not pickle, send coefficients ------------
    def __reduce__(self):
        return (_rebuild, (self.K.N, [(int(a.p), int(a.q)) for a in self.p.coeffs()]))

    def coeffs(self) -> list[Fraction]:
        """Rational coefficients in powers of ``c = 2 cos(2 pi/N)``."""
        return [Fraction(int(a.p), int(a.q)) for a in self.p.coeffs()]

    def _coerce(self, other):
        if isinstance(other, FieldElement):
            if other.K is not self.K:
                raise ValueError(f"elements of different fields: {self.K} and {other.K}")
            return other.p
        if isinstance(other, (int, Fraction, fmpq)) and not isinstance(other, bool):
            return fmpq_poly([_to_fmpq(other)])
        return None

    def __add__(self, other):
        q = self._coerce(other)
        if q is None:
            return NotImplemented
        return FieldElement(self.K, self.p + q)

    __radd__ = __add__

    def __sub__(self, other):
        q = self._coerce(other)
        if q is None:
            return NotImplemented
        return FieldElement(self.K, self.p - q)

    def __rsub__(self, other):
        q = self._coerce(other)
        if q is None:
            return NotImplemented
        return FieldElement(self.K, q - self.p)

    def __mul__(self, other):
        if isinstance(other, FieldElement):
            if other.K is not self.K:
                raise ValueError(f"elements of different fields: {self.K} and {other.K}")
            return FieldElement(self.K, (self.p * other.p) % self.K.minpoly)
        q = self._coerce(other)
        if q is None:
            return NotImplemented
        return FieldElement(self.K, self.p * q)

    __rmul__ = __mul__

    def __neg__(self):
        return FieldElement(self.K, -self.p)

    def __pos__(self):
        return self

    def inverse(self) -> "FieldElement":
        """Multiplicative inverse (extended Euclid against the minimal polynomial)."""
        if self.p == 0:
            raise ZeroDivisionError("inverse of zero in the field")
        g, s, _ = self.p.xgcd(self.K.minpoly)
        # g is a nonzero constant because the minimal polynomial is irreducible
        return FieldElement(self.K, (s / g[0]) % self.K.minpoly)

    def __truediv__(self, other):
        if isinstance(other, FieldElement):
            return self * other.inverse()
        q = self._coerce(other)
        if q is None:
            return NotImplemented
        if q == 0:
            raise ZeroDivisionError("division by zero in the field")
        return FieldElement(self.K, self.p / q[0])

    def __rtruediv__(self, other):
        return self.K(other) * self.inverse()

    def __pow__(self, n: int):
        if not isinstance(n, int) or n < 0:
            if isinstance(n, int):
                return self.inverse() ** (-n)
            return NotImplemented
        result, base = self.K.one, self
        while n:
            if n & 1:
                result = result * base
            base = base * base
            n >>= 1
        return result

    def __eq__(self, other):
        q = self._coerce(other)
        if q is None:
            return NotImplemented
        return self.p == q

    def __hash__(self):
        if self.p.degree() <= 0:  # rationals hash like Fractions (K(1) == 1)
            c = self.coeffs()
            return hash(c[0] if c else Fraction(0))
        return hash((self.K.N, tuple(str(a) for a in self.p.coeffs())))

    def is_zero(self) -> bool:
        """Exact zero test."""
        return self.p == 0

    def is_rational(self) -> bool:
        return self.p.degree() <= 0

    # -- sign and numerics -----------------------------------------------------
    def ball(self, prec: int = 64) -> arb:
        """Certified ``arb`` enclosure at ``prec`` bits of working precision."""
        with _Precision(prec):
            poly = arb_poly(self.p.coeffs())
            return poly(self.K.gen_ball(prec))

    def sign(self) -> int:
        """Exact sign (-1, 0 or 1).

        Zero is decided exactly; otherwise the element is evaluated on balls
        of doubling precision until the ball excludes zero.
        """
        if self.p == 0:
            return 0
        prec = 64
        while True:
            b = self.ball(prec)
            if b > 0:
                return 1
            if b < 0:
                return -1
            prec *= 2
            if prec > 1 << 20:  # pragma: no cover - mathematically impossible
                raise ArithmeticError("sign evaluation did not terminate")

    def accurate_ball(self, bits: int = 60) -> arb:
        """A ball whose radius is below ``2**-bits`` times its magnitude (or
        below ``2**-bits`` absolutely for tiny values); precision is doubled
        until it is.  The representation in powers of ``c`` cancels heavily,
        so a 64-bit evaluation can be far less accurate than 64 bits."""
        prec = 64 + 4 * self.p.degree() if self.p.degree() > 0 else 64
        while True:
            b = self.ball(prec)
            m = abs(float(b.mid()))
            r = float(b.rad())
            if r <= 2.0 ** -bits * max(m, 2.0 ** -1000) or self.p == 0:
                return b
            prec *= 2
            if prec > 1 << 16:
                return b

    def __float__(self) -> float:
        return float(self.accurate_ball(60).mid())

    def enclosure(self, prec: int = 64) -> tuple[float, float]:
        """A float interval ``[lo, hi]`` certified to contain the value."""
        b = self.accurate_ball(prec)
        return (math.nextafter(float(b.lower()), -math.inf),
                math.nextafter(float(b.upper()), math.inf))

    def __lt__(self, other):
        return (self - other).sign() < 0

    def __le__(self, other):
        return (self - other).sign() <= 0

    def __gt__(self, other):
        return (self - other).sign() > 0

    def __ge__(self, other):
        return (self - other).sign() >= 0

    def __abs__(self):
        return -self if self.sign() < 0 else self

    def to_sympy(self, form: str = "auto"):
        """The element as a sympy expression.

        ``form="auto"``: rationals stay rational, and for ``N <= 12`` (angles
        that are multiples of 30 or 45 degrees) sympy's closed radicals are
        used; otherwise a polynomial in the unevaluated ``cos(2 pi / N)``.
        ``form="cos"`` always gives the polynomial, ``form="radicals"`` asks
        sympy to rewrite the cosine (can be very long).

        >>> K = RealCyclotomicField(12)
        >>> K.cos_deg(30).to_sympy()
        sqrt(3)/2
        """
        import sympy

        if form not in ("auto", "cos", "radicals"):
            raise ValueError(f"form must be 'auto', 'cos' or 'radicals', got {form!r}")
        coeffs = self.coeffs()
        if len(coeffs) <= 1:
            a = coeffs[0] if coeffs else Fraction(0)
            return sympy.Rational(a.numerator, a.denominator)
        arg = sympy.Rational(2, self.K.N) * sympy.pi
        if form == "radicals" or (form == "auto" and self.K.N <= 12):
            c = 2 * sympy.cos(arg)
        else:
            c = 2 * sympy.cos(arg, evaluate=False)
        expr = sum((sympy.Rational(a.numerator, a.denominator) * c ** i
                    for i, a in enumerate(coeffs)), sympy.Integer(0))
        if form == "radicals" or (form == "auto" and self.K.N <= 12):
            expr = sympy.nsimplify(sympy.simplify(expr))
        return expr

    def __repr__(self):
        return f"FieldElement(N={self.K.N}, {self.p.str(var='c')})"

    def __str__(self):
        return self.p.str(var="c")


def _rebuild(N, coeffs):
    K = RealCyclotomicField(N)
    return FieldElement(K, fmpq_poly([fmpq(a, b) for a, b in coeffs]))


@lru_cache(maxsize=None)
def _field_N(*turn_denominators: int) -> int:
    N = 4
    for d in turn_denominators:
        N = N * d // math.gcd(N, d)
    return N


def field_for_angles(*degrees) -> RealCyclotomicField:
    """Smallest field ``Q(cos 2pi/N)``, ``4 | N``, holding cos and sin of the angles.

    >>> field_for_angles(57, 57, 90).N
    120
    >>> field_for_angles(90, 90).N
    4
    """
    dens = tuple(sorted({(Fraction(d) / 360).denominator for d in degrees}))
    return RealCyclotomicField(_field_N(*dens))
