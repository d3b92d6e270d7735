"""Parsing protocol angles: exact degrees, or inverse cosines, sines and tangents.

A protocol angle is either a rational number of degrees (a rational multiple
of pi), parsed from an int, decimal string, fraction string,
:class:`fractions.Fraction`, :class:`decimal.Decimal` or float into an exact
:class:`~fractions.Fraction`; or an :class:`AlgebraicAngle` such as
``acos(1/3)``, ``atan(2)`` or ``acos((3-sqrt(5))/4)``: ``acos``, ``asin`` or
``atan`` of a real algebraic number written with integers, decimals,
fractions, ``sqrt``, ``+ - * /`` and parentheses (a small whitelist grammar,
:class:`_Parser`; no ``eval``, no ``sympify`` of the text), optionally negated
and shifted by a multiple of 90 degrees (``180-acos(1/3)``).

A float is read by its shortest decimal representation (``57.3`` means
``573/10`` degrees), not by its binary value.

Bounds (one rule for the CLI and the Python API, checked before any exact
value is built, so that no input can hang the parser): an angle is at most
:data:`MAX_ANGLE` (10^6) degrees in absolute value, its text at most
:data:`MAX_TEXT` characters, a decimal exponent at most :data:`MAX_EXPONENT`
in absolute value, and the denominator of the exact value has at most
:data:`MAX_DIGITS` digits.  Messages abbreviate long numbers
(:func:`abbreviate`).  The algebraic grammar adds its own limits
(:data:`MAX_NESTING`, :data:`MAX_NUMBER_DIGITS`, :data:`MAX_SQRT`), and refuses in
one line, naming the parameter: an unparsable text, ``acos(2)`` (outside the
domain), ``acos(pi/4)`` (pi is not in the grammar), ``sqrt`` of a negative number.
"""

from __future__ import annotations

import decimal
import math
import numbers
import re
from fractions import Fraction

__all__ = ["parse_degrees", "reduce_mod_180", "format_degrees", "abbreviate", "AngleBoundError",
           "AlgebraicAngle", "is_algebraic_text",
           "MAX_ANGLE", "MAX_TEXT", "MAX_DIGITS", "MAX_EXPONENT"]

#: largest absolute angle accepted, in degrees (the atlas's bound, for every entry point)
MAX_ANGLE = 10 ** 6
#: longest angle text accepted (characters, after stripping blanks)
MAX_TEXT = 200
#: the denominator of an exact angle has at most MAX_DIGITS digits
MAX_DIGITS = 100
#: largest absolute decimal exponent in a text such as ``'1e-5'``
MAX_EXPONENT = 1000

class AngleBoundError(ValueError):
    """An angle outside the bounds of the parser (too large, too long, too fine)."""


_EXPONENT = re.compile(r"[eE]([+-]?[0-9_]+)$")


def abbreviate(x, keep: int = 12) -> str:
    """Short text of ``x`` for messages: long integers and texts are cut.

    Examples
    --------
    >>> abbreviate(57)
    '57'
    >>> abbreviate(-10 ** 400)
    '-100000000000...(401 digits)'
    >>> abbreviate(Fraction(1, 10 ** 30))
    '1/100000000000...(31 digits)'
    >>> abbreviate("1" * 100)
    "'111111111111...' (100 characters)"
    >>> abbreviate("57.5")
    "'57.5'"
    """
    if isinstance(x, int) and not isinstance(x, bool):
        if abs(x) < 10 ** (keep + 3):
            return str(x)
        # str() of a huge int is quadratic (and refused beyond 4300 digits): count by logs there
        digits = int(x.bit_length() * math.log10(2)) + 1
        if digits >= 4000:
            return f"{'-' if x < 0 else ''}an integer of about {digits} digits"
        s = str(abs(x))
        return f"{'-' if x < 0 else ''}{s[:keep]}...({len(s)} digits)"
    if isinstance(x, Fraction):
        if x.denominator == 1:
            return abbreviate(x.numerator, keep)
        return f"{abbreviate(x.numerator, keep)}/{abbreviate(x.denominator, keep)}"
    s = str(x)
    if len(s) <= keep + 3:
        return repr(s) if isinstance(x, str) else s
    return f"'{s[:keep]}...' ({len(s)} characters)"


def _bounded(f: Fraction, name: str, shown: str) -> Fraction:
    """``f`` if within the bounds of the module docstring, else ValueError."""
    if abs(f.numerator) > MAX_ANGLE * f.denominator:
        raise AngleBoundError(f"{name} must be in [-{MAX_ANGLE}, {MAX_ANGLE}] degrees (angles are taken "
                              f"modulo 180), got {shown}")
    if f.denominator >= 10 ** MAX_DIGITS:
        raise AngleBoundError(f"{name} must have a denominator of at most {MAX_DIGITS} digits, got {shown}")
    return f


def _fraction_of_text(s: str, name: str, value, accepted: str) -> Fraction:
    """``Fraction(s)`` with the text and the exponent bounded first."""
    if len(s) > MAX_TEXT:
        raise AngleBoundError(f"{name} must be at most {MAX_TEXT} characters, got {abbreviate(s)}")
    m = _EXPONENT.search(s)
    if m:
        try:
            e = int(m.group(1))
        except ValueError:
            raise ValueError(f"{name} {accepted}, got {value!r}") from None
        if abs(e) > MAX_EXPONENT:
            raise AngleBoundError(f"{name} must have a decimal exponent of at most {MAX_EXPONENT} in absolute "
                             f"value (angles are at most 10^6 degrees), got {abbreviate(value)}")
    try:
        f = Fraction(s)
    except (ValueError, ZeroDivisionError):
        raise ValueError(f"{name} {accepted}, got {abbreviate(value)}") from None
    return _bounded(f, name, abbreviate(value))


def parse_degrees(value, name: str = "angle"):
    """Return ``value`` (degrees) as an exact :class:`~fractions.Fraction`, or an
    :class:`AlgebraicAngle` for ``acos``/``asin``/``atan`` of an algebraic number.

    Parameters
    ----------
    value : int, float, str, Fraction, Decimal or sympy expression
        ``57``, ``57.5``, ``"57.5"``, ``"115/2"``, ``Fraction(115, 2)``,
        ``Decimal("57.5")`` (read exactly); ``"acos(1/3)"``, ``"-atan(2)"``,
        ``"acos((3-sqrt(5))/4)"``, ``"90-asin(1/3)"`` (the grammar of
        :class:`_Parser`; no ``eval``) or the sympy ``acos(Rational(1, 3))``.
        An algebraic angle that is a rational number of degrees is that
        Fraction (``acos(1/2)`` is 60).
    name : str
        Parameter name used in error messages.

    Examples
    --------
    >>> parse_degrees(57)
    Fraction(57, 1)
    >>> parse_degrees("115/2")
    Fraction(115, 2)
    >>> parse_degrees(57.3)
    Fraction(573, 10)
    >>> from decimal import Decimal
    >>> parse_degrees(Decimal("57.5"))
    Fraction(115, 2)
    >>> parse_degrees("acos(1/2)"), parse_degrees("asin(-1/2)")
    (Fraction(60, 1), Fraction(-30, 1))
    >>> parse_degrees("acos(1/3)")
    AlgebraicAngle('acos(1/3)')
    >>> parse_degrees("acos(2)", "theta_z")
    Traceback (most recent call last):
    ...
    ValueError: theta_z: acos(X) needs -1 <= X <= 1, got X = 2 (about 2)
    >>> parse_degrees(float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: angle must be a finite number of degrees (an integer, decimal or fraction such as 57, '57.5' or '115/2'), got nan
    """
    accepted = ("must be a finite number of degrees (an integer, decimal or "
                "fraction such as 57, '57.5' or '115/2')")
    if isinstance(value, bool):
        raise TypeError(f"{name} {accepted}, got the boolean {value!r}")
    if isinstance(value, Fraction):
        return _bounded(value, name, abbreviate(value))
    if isinstance(value, decimal.Decimal):
        if not value.is_finite():
            raise ValueError(f"{name} {accepted}, got Decimal({str(value)!r})")
        shown = f"Decimal({abbreviate(str(value))})"
        if value and value.adjusted() > 7:  # Fraction(Decimal('1e10000000')) builds 10**10000000
            return _bounded(Fraction(10 ** 8), name, shown)
        if value and value.as_tuple().exponent < -MAX_DIGITS and value.normalize().as_tuple().exponent < -MAX_DIGITS:
            return _bounded(Fraction(1, 10 ** MAX_DIGITS), name, shown)
        return _bounded(Fraction(value), name, shown)
    if isinstance(value, numbers.Integral):
        return _bounded(Fraction(int(value)), name, abbreviate(int(value)))
    if isinstance(value, numbers.Real) and not isinstance(value, numbers.Rational):
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f"{name} {accepted}, got {x!r}")
        return _fraction_of_text(repr(x), name, x, accepted)
    if isinstance(value, numbers.Rational):
        return _bounded(Fraction(value.numerator, value.denominator), name, abbreviate(value))
    if isinstance(value, str):
        if is_algebraic_text(value):
            return _parse_algebraic(value.strip(), name)
        return _fraction_of_text(value.strip(), name, value, accepted)
    if isinstance(value, AlgebraicAngle):
        return value
    if type(value).__module__.startswith("sympy"):
        # a sympy expression such as acos(Rational(1, 3)): its text through the same grammar
        return _parse_algebraic(str(value), name)
    raise TypeError(f"{name} {accepted}, got {type(value).__name__} {abbreviate(repr(value))}")


def reduce_mod_180(deg):
    """Reduce an angle in degrees (a Fraction or an :class:`AlgebraicAngle`) to ``[0, 180)``.

    >>> reduce_mod_180(Fraction(237))
    Fraction(57, 1)
    >>> reduce_mod_180(Fraction(-30))
    Fraction(150, 1)
    >>> reduce_mod_180(Fraction(180))
    Fraction(0, 1)
    """
    return deg - 180 * (deg // 180)


def format_degrees(deg) -> str:
    """Short exact text for an angle: ``'57'``, ``'115/2'``, ``'acos(1/3)'``."""
    if isinstance(deg, AlgebraicAngle):
        return deg.text
    deg = Fraction(deg)
    return str(deg.numerator) if deg.denominator == 1 else f"{deg.numerator}/{deg.denominator}"


# ---------------------------------------------------------------------------
# Algebraic angles: acos(X), asin(X), atan(X) with X a real algebraic number
# ---------------------------------------------------------------------------
#: limits of the algebraic grammar, all checked before any exact value is built
MAX_NESTING = 12      # parentheses and sqrt nested at most this deep
MAX_NUMBER_DIGITS = 30  # digits of every number in X
MAX_SQRT = 6          # distinct sqrt(...) subexpressions of X (its degree is at most 2**MAX_SQRT)

_FUNCS = ("acos", "asin", "atan")
_TOKEN = re.compile(r"\s*(?:(\d+(?:\.\d*)?|\.\d+)|([A-Za-z_][A-Za-z_0-9]*)|(\*\*|[-+*/()^,]))")
_GRAMMAR = ("integers, decimals, fractions, sqrt(...), + - * / and parentheses, "
            "for example acos(1/3), atan(2), acos((3-sqrt(5))/4)")


def is_algebraic_text(text) -> bool:
    """True when ``text`` is meant as an algebraic angle (a parenthesis or a
    function name of the grammar, or ``pi``): it is parsed by the grammar.

    >>> is_algebraic_text("acos(1/3)"), is_algebraic_text("57.5"), is_algebraic_text("inf")
    (True, False, False)
    """
    return isinstance(text, str) and re.search(r"\(|acos|asin|atan|sqrt|pi", text) is not None


class _Parser:
    """Recursive descent over a whitelist grammar (no eval, no sympify)::

        angle   := [INT ('+'|'-')] ['+'|'-'] FUNC '(' expr ')'     FUNC: acos asin atan
        expr    := term (('+'|'-') term)*
        term    := unary (('*'|'/') unary)*
        unary   := ('+'|'-') unary | primary
        primary := NUMBER | 'sqrt' '(' expr ')' | '(' expr ')'

    The optional integer in front is a multiple of 90 degrees.  Nodes:
    ``('num', Fraction)``, ``('sqrt', a)``, ``('neg', a)``, ``(op, a, b)``.
    """

    def __init__(self, text: str, name: str):
        self.name, self.text = name, text
        self.toks, pos = [], 0
        while pos < len(text):
            m = _TOKEN.match(text, pos)
            if not m or m.end() == pos:
                if text[pos:].strip() == "":
                    break
                self.fail(f"unexpected character {text[pos:].strip()[0]!r}")
            num, ident, op = m.groups()
            if num is not None:
                if len(num.replace(".", "")) > MAX_NUMBER_DIGITS:
                    self.fail(f"numbers have at most {MAX_NUMBER_DIGITS} digits")
                self.toks.append(("num", num))
            elif ident is not None:
                if ident not in _FUNCS + ("sqrt",):
                    hint = " (pi is transcendental: X must be algebraic)" if ident.lower() == "pi" else ""
                    self.fail(f"{ident!r} is not in the grammar{hint}")
                self.toks.append(("id", ident))
            else:
                if op in ("**", "^", ","):
                    self.fail(f"{op!r} is not in the grammar")
                self.toks.append(("op", op))
            pos = m.end()
        self.i, self.depth, self.sqrts = 0, 0, set()

    def fail(self, why: str):
        raise ValueError(f"{self.name} must be degrees or acos/asin/atan of a real algebraic number written "
                         f"with {_GRAMMAR}; {why} in {abbreviate(self.text)}")

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else (None, None)

    def take(self, kind=None, value=None):
        tok = self.peek()
        if tok[0] is None or (kind and tok[0] != kind) or (value and tok[1] != value):
            self.fail(f"expected {value or kind} at token {self.i + 1}")
        self.i += 1
        return tok

    def angle(self):
        offset, sign = 0, 1
        if self.peek()[0] == "num":
            t = self.take("num")[1]
            if "." in t or int(t) % 90:
                self.fail("only a multiple of 90 degrees may be added to acos/asin/atan")
            offset = int(t)
            if self.peek() not in (("op", "+"), ("op", "-")):
                self.fail("expected + or - after the multiple of 90")
        while self.peek() in (("op", "+"), ("op", "-")):
            sign *= -1 if self.take()[1] == "-" else 1
        func = self.take("id")[1]
        if func not in _FUNCS:
            self.fail(f"expected acos, asin or atan, got {func}")
        X = self.paren()
        if self.peek()[0] is not None:
            self.fail(f"unexpected {self.peek()[1]!r} after {func}(...)")
        return offset, sign, func, X

    def paren(self):
        self.take("op", "(")
        self.depth += 1
        if self.depth > MAX_NESTING:
            self.fail(f"nesting deeper than {MAX_NESTING}")
        e = self.expr()
        self.take("op", ")")
        self.depth -= 1
        return e

    def expr(self):
        e = self.term()
        while self.peek() in (("op", "+"), ("op", "-")):
            op = "add" if self.take()[1] == "+" else "sub"
            e = (op, e, self.term())
        return e

    def term(self):
        e = self.unary()
        while self.peek() in (("op", "*"), ("op", "/")):
            op = "mul" if self.take()[1] == "*" else "div"
            e = (op, e, self.unary())
        return e

    def unary(self):
        if self.peek() in (("op", "+"), ("op", "-")):
            neg = self.take()[1] == "-"
            self.depth += 1
            if self.depth > MAX_NESTING:
                self.fail(f"nesting deeper than {MAX_NESTING}")
            e = self.unary()
            self.depth -= 1
            return ("neg", e) if neg else e
        tok = self.peek()
        if tok[0] == "num":
            return ("num", Fraction(self.take()[1]))
        if tok == ("id", "sqrt"):
            # X lies in Q(sqrt r_1, ..., sqrt r_k), r_i the distinct radicands (each in the field
            # of the sqrt inside it), a tower of k quadratic steps: degree <= 2^k.  A repeated
            # sqrt(2) adds nothing; the text limit bounds the repeats.
            self.take()
            node = ("sqrt", self.paren())
            self.sqrts.add(node)
            if len(self.sqrts) > MAX_SQRT:
                self.fail(f"at most {MAX_SQRT} distinct sqrt(...)")
            return node
        if tok == ("op", "("):
            return self.paren()
        self.fail("expected a number, sqrt(...) or (" + (f" at {tok[1]!r}" if tok[1] else " at the end"))


def _arb(node, prec):
    """Certified ball of an expression node at ``prec`` bits (under the caller's precision)."""
    from flint import arb

    kind = node[0]
    if kind == "num":
        return arb(node[1].numerator) / node[1].denominator
    if kind == "neg":
        return -_arb(node[1], prec)
    if kind == "sqrt":
        return _arb(node[1], prec).sqrt()
    a, b = _arb(node[1], prec), _arb(node[2], prec)
    return {"add": a + b, "sub": a - b, "mul": a * b}.get(kind) if kind != "div" else a / b


def _sympy(node):
    import sympy

    kind = node[0]
    if kind == "num":
        return sympy.Rational(node[1].numerator, node[1].denominator)
    if kind == "neg":
        return -_sympy(node[1])
    if kind == "sqrt":
        return sympy.sqrt(_sympy(node[1]))
    a, b = _sympy(node[1]), _sympy(node[2])
    return {"add": lambda: a + b, "sub": lambda: a - b, "mul": lambda: a * b, "div": lambda: a / b}[kind]()


def _with_prec(prec, fn):
    from .field import _Precision

    with _Precision(prec):
        return fn()


def _exact_sign(node, expr=None) -> int:
    """Exact sign of a real algebraic expression node: balls of doubling
    precision; a ball still holding 0 at 256 bits is tested for zero exactly
    (its minimal polynomial is x)."""
    prec = 64
    while True:
        b = _with_prec(prec, lambda: _arb(node, prec))
        if b > 0:
            return 1
        if b < 0:
            return -1
        if prec == 256:
            import sympy

            x = sympy.Symbol("x")
            e = _sympy(node) if expr is None else expr
            if sympy.minimal_polynomial(e, x) == x:
                return 0
        prec *= 2
        if prec > 1 << 16:  # pragma: no cover - a nonzero algebraic number separates
            raise ArithmeticError("sign evaluation did not terminate")


def _check_domain(node, name, text):
    """Refuse sqrt of a negative number and division by zero (exactly)."""
    kind = node[0]
    for child in node[1:]:
        if isinstance(child, tuple):
            _check_domain(child, name, text)
    if kind == "sqrt" and _exact_sign(node[1]) < 0:
        raise ValueError(f"{name}: sqrt of a negative number in {abbreviate(text)} (X must be real)")
    if kind == "div" and _exact_sign(node[2]) == 0:
        raise ValueError(f"{name}: division by zero in {abbreviate(text)}")


class AlgebraicAngle:
    """An exact angle ``k*90 + s*f(X)`` degrees, ``f`` in acos, asin, atan, whose
    cosine and sine are real algebraic numbers but which is not a rational
    number of degrees (those are :class:`~fractions.Fraction`).

    Made by :func:`parse_degrees` from a text such as ``'acos(1/3)'``.
    Equality and hashing go by exact value; ``float()`` gives degrees; the
    arithmetic supported is the one of the angle reduction: adding multiples
    of 90 degrees, negation, ``// 180`` and ``% 180``.

    Examples
    --------
    >>> a = parse_degrees("acos(1/3)")
    >>> a, round(float(a), 4)
    (AlgebraicAngle('acos(1/3)'), 70.5288)
    >>> a.cos, a.sin
    (1/3, 2*sqrt(2)/3)
    >>> b = parse_degrees("-acos(1/3)") % 180
    >>> b, round(float(b), 4), b == 180 - a
    (AlgebraicAngle('180-acos(1/3)'), 109.4712, True)
    >>> parse_degrees("asin(1/3)") == parse_degrees("90-acos(1/3)")
    True
    """

    __slots__ = ("offset", "sign", "func", "X", "_cache")

    def __init__(self, offset: int, sign: int, func: str, X):
        self.offset, self.sign, self.func, self.X = int(offset), int(sign), func, X
        self._cache = {}

    # -- text ---------------------------------------------------------------
    @property
    def text(self) -> str:
        """Canonical text, e.g. ``'180-acos(1/3)'`` (parsed back to the same angle)."""
        return self._cache.setdefault("text", _text(self))

    def __repr__(self):
        return f"AlgebraicAngle({self.text!r})"

    def __str__(self):
        return self.text

    def __reduce__(self):
        return (parse_degrees, (self.text,))

    # -- exact value ----------------------------------------------------------
    def _base(self):
        """sympy ``(cos, sin)`` of ``s*f(X)`` and their arb counterparts (a function of prec)."""
        import sympy

        X = _sympy(self.X)
        if self.func == "acos":
            c, s = X, sympy.sqrt(1 - X ** 2)
        elif self.func == "asin":
            c, s = sympy.sqrt(1 - X ** 2), X
        else:
            r = sympy.sqrt(1 + X ** 2)
            c, s = 1 / r, X / r
        return c, self.sign * s

    def _base_balls(self, prec):
        def f():
            X = _arb(self.X, prec)
            if self.func == "acos":
                c, s = X, (1 - X * X).sqrt()
            elif self.func == "asin":
                c, s = (1 - X * X).sqrt(), X
            else:
                r = (1 + X * X).sqrt()
                c, s = 1 / r, X / r
            return c, self.sign * s
        return _with_prec(prec, f)

    @staticmethod
    def _rotate(k, c, s):
        return [(c, s), (-s, c), (-c, -s), (s, -c)][k % 4]

    @property
    def cos(self):
        """The cosine as a sympy expression (radicals)."""
        if "cs" not in self._cache:
            import sympy

            c, s = self._rotate(self.offset // 90, *self._base())
            self._cache["cs"] = (sympy.radsimp(c), sympy.radsimp(s))
        return self._cache["cs"][0]

    @property
    def sin(self):
        """The sine as a sympy expression (radicals)."""
        self.cos
        return self._cache["cs"][1]

    def balls(self, prec: int):
        """Certified ``arb`` balls ``(cos, sin)`` at ``prec`` bits."""
        c, s = self._base_balls(prec)
        return self._rotate(self.offset // 90, c, s)

    def degrees_ball(self, prec: int = 64):
        """Certified ``arb`` ball of the angle in degrees."""
        def f():
            from flint import arb

            X = _arb(self.X, prec)
            base = {"acos": X.acos, "asin": X.asin, "atan": X.atan}[self.func]()
            return arb(self.offset) + self.sign * base * 180 / arb.pi()
        return _with_prec(prec, f)

    def __float__(self):
        return float(self.degrees_ball(80).mid())

    def minpolys(self):
        """Minimal polynomials (python-flint ``fmpq_poly``) of ``(cos, sin)``.

        Computed from the expression of ``X`` (:func:`_node_minpoly`: norms over Q and
        factoring in flint), not by sympy's ``minimal_polynomial`` (the same monic
        polynomials, minutes faster on nested square roots)."""
        if "mp" not in self._cache:
            X, one = self.X, ("num", Fraction(1))
            if self.func == "acos":
                c, s = X, ("sqrt", ("sub", one, ("mul", X, X)))
            elif self.func == "asin":
                c, s = ("sqrt", ("sub", one, ("mul", X, X))), X
            else:
                r = ("sqrt", ("add", one, ("mul", X, X)))
                c, s = ("div", one, r), ("div", X, r)
            if self.sign < 0:
                s = ("neg", s)
            c, s = [(c, s), (("neg", s), c), (("neg", c), ("neg", s)), (s, ("neg", c))][(self.offset // 90) % 4]
            memo: dict = {}
            self._cache["mp"] = (_node_minpoly(c, memo), _node_minpoly(s, memo))
        return self._cache["mp"]

    @property
    def key(self):
        """Exact identity: ``(minimal polynomial of cos, its root index, minimal polynomial of sin,
        its root index)``: cos and sin fix the angle modulo 360 degrees; the turn count
        ``floor(angle/360)`` completes it."""
        if "key" not in self._cache:
            mc, ms = self.minpolys()
            ic = _root_index(mc, lambda p: self.balls(p)[0])
            is_ = _root_index(ms, lambda p: self.balls(p)[1])
            turns = _floor_ball(lambda p: self.degrees_ball(p) / 360)
            self._cache["key"] = (tuple(map(str, mc.coeffs())), ic, tuple(map(str, ms.coeffs())), is_, turns)
        return self._cache["key"]

    def __eq__(self, other):
        if isinstance(other, AlgebraicAngle):
            return self.key == other.key
        if isinstance(other, (int, Fraction)) and not isinstance(other, bool):
            return False  # never a rational number of degrees
        return NotImplemented

    def __hash__(self):
        return hash(self.key)

    def _cmp(self, other) -> int:
        if isinstance(other, AlgebraicAngle) and self == other:
            return 0
        if not isinstance(other, (AlgebraicAngle, int, Fraction)) or isinstance(other, bool):
            raise TypeError(f"cannot compare an angle with {type(other).__name__}")
        prec = 64
        while True:
            a = self.degrees_ball(prec)
            b = other.degrees_ball(prec) if isinstance(other, AlgebraicAngle) else Fraction(other)
            if not isinstance(b, Fraction):
                d = a - b
            else:
                d = _with_prec(prec, lambda: a - __import__("flint").arb(b.numerator) / b.denominator)
            if d > 0:
                return 1
            if d < 0:
                return -1
            prec *= 2
            if prec > 1 << 14:  # pragma: no cover
                raise ArithmeticError("comparison did not terminate")

    def __lt__(self, other):
        return self._cmp(other) < 0

    def __le__(self, other):
        return self._cmp(other) <= 0

    def __gt__(self, other):
        return self._cmp(other) > 0

    def __ge__(self, other):
        return self._cmp(other) >= 0

    # -- the arithmetic of the reduction ---------------------------------------
    def _shift(self, k):
        k = Fraction(k)
        if k.denominator != 1 or k.numerator % 90:
            raise TypeError("only multiples of 90 degrees can be added to an algebraic angle")
        return AlgebraicAngle(self.offset + int(k), self.sign, self.func, self.X)

    def __add__(self, other):
        return self._shift(other) if isinstance(other, (int, Fraction)) else NotImplemented

    __radd__ = __add__

    def __sub__(self, other):
        return self._shift(-Fraction(other)) if isinstance(other, (int, Fraction)) else NotImplemented

    def __rsub__(self, other):
        return (-self)._shift(other) if isinstance(other, (int, Fraction)) else NotImplemented

    def __neg__(self):
        return AlgebraicAngle(-self.offset, -self.sign, self.func, self.X)

    def __abs__(self):
        return -self if self < 0 else self

    def __floordiv__(self, other):
        if other != 180:
            return NotImplemented
        return _floor_ball(lambda p: self.degrees_ball(p) / 180)

    def __mod__(self, other):
        if other != 180:
            return NotImplemented
        return self - 180 * (self // 180)


def _node_text(node, parent_prec=0) -> str:
    kind = node[0]
    if kind == "num":
        return str(node[1]) if node[1].denominator == 1 or parent_prec < 2 else f"({node[1]})"
    if kind == "sqrt":
        return f"sqrt({_node_text(node[1])})"
    if kind == "neg":
        s = "-" + _node_text(node[1], 3)
        return f"({s})" if parent_prec >= 2 else s
    prec = {"add": 1, "sub": 1, "mul": 2, "div": 2}[kind]
    op = {"add": "+", "sub": "-", "mul": "*", "div": "/"}[kind]
    right_prec = prec + 1 if kind in ("sub", "div") else prec
    s = f"{_node_text(node[1], prec)}{op}{_node_text(node[2], right_prec)}"
    return f"({s})" if parent_prec > prec else s


def _text(a: AlgebraicAngle) -> str:
    core = f"{a.func}({_node_text(a.X)})"
    if a.offset == 0:
        return core if a.sign > 0 else "-" + core
    return f"{a.offset}{'+' if a.sign > 0 else '-'}{core}"


def _node_minpoly(node, memo=None):
    """The minimal polynomial (monic ``fmpq_poly``) of the real number of an expression node.

    Bottom up: a sum's (or product's) roots are among the ``a_i + b_j`` (``a_i b_j``) of its
    operands' minimal polynomials (:func:`pwi_geom.field._sum_polynomial`, an exact norm),
    ``sqrt(a)`` is a root of ``p_a(x^2)``, ``-a`` and ``1/b`` of ``p(-x)`` and the reversed
    ``p``; the minimal polynomial is the irreducible factor vanishing at the node's value,
    the others excluded by certified balls (:func:`pwi_geom.field._pick`).  Division by zero
    and square roots of negative numbers are refused before (:func:`_check_domain`).

    >>> P = _Parser("acos((3-sqrt(5))/4)", "x")
    >>> _node_minpoly(P.angle()[3])
    x^2 + (-3/2)*x + 1/4
    """
    from flint import fmpq, fmpq_poly

    from .field import _pick, _product_polynomial, _sum_polynomial

    if memo is None:
        memo = {}
    if node in memo:
        return memo[node]
    X = fmpq_poly([0, 1])
    kind = node[0]

    def monic(p):
        return p / p.leading_coefficient()

    def pick(p):
        facs = [monic(q) for q, _ in p.factor()[1]]
        if len(facs) == 1:
            return facs[0]
        return _pick(facs, lambda prec: _arb(node, prec))

    if kind == "num":
        out = fmpq_poly([-fmpq(node[1].numerator, node[1].denominator), 1])
    elif kind == "neg":
        out = monic(_node_minpoly(node[1], memo)(-X))
    elif kind == "sqrt":
        pa = _node_minpoly(node[1], memo)
        out = X if pa == X else pick(pa(X * X))  # sqrt(0) = 0 (its ball would be nan)
    else:
        pa, pb = _node_minpoly(node[1], memo), _node_minpoly(node[2], memo)
        if kind == "sub":
            pb = monic(pb(-X))
        elif kind == "div":
            pb = monic(fmpq_poly(list(reversed(pb.coeffs()))))  # 1/b, b != 0
        if kind in ("add", "sub"):
            out = pick(_sum_polynomial(pa, pb))
        elif pa == X or pb == X:  # a product with a factor 0
            out = X
        else:
            out = pick(_product_polynomial(pa, pb))
    memo[node] = out
    return out


def _minpoly(expr):
    import sympy
    from flint import fmpq, fmpq_poly

    x = sympy.Symbol("x")
    p = sympy.Poly(sympy.minimal_polynomial(expr, x), x)
    cs = [sympy.Rational(c) for c in reversed(p.all_coeffs())]
    q = fmpq_poly([fmpq(int(c.p), int(c.q)) for c in cs])
    return q / q.leading_coefficient()


def _root_index(poly, ball_fn) -> int:
    """Index (ascending) of the real root of ``poly`` enclosed by ``ball_fn(prec)``."""
    prec = 64
    while True:
        def f():
            reals = [r.real for r, _ in poly.complex_roots() if r.imag == 0]
            b = ball_fn(prec)
            return [i for i, r in enumerate(reals) if r.overlaps(b)]
        hits = _with_prec(prec, f)
        if len(hits) == 1:
            return hits[0]
        prec *= 2
        if prec > 1 << 14:  # pragma: no cover
            raise ArithmeticError("root isolation did not terminate")


def _floor_ball(ball_fn) -> int:
    """``floor`` of an irrational real given by certified balls."""
    prec = 64
    while True:
        b = ball_fn(prec)
        lo, hi = b.lower().floor(), b.upper().floor()
        if lo == hi:
            return int(lo.unique_fmpz())
        prec *= 2
        if prec > 1 << 14:  # pragma: no cover
            raise ArithmeticError("floor did not terminate")


def _rational_degrees(a: AlgebraicAngle):
    """The angle as a Fraction of degrees if it is one, else None.

    ``2 cos`` of the angle is an algebraic integer all of whose
    conjugates lie in [-2, 2] exactly when the angle is a rational multiple of pi
    (Kronecker); then it is a root of ``cos_minpoly(n)``, ``phi(n)/2`` its degree."""
    from flint import fmpz_poly

    from flint import arb

    r = a  # cos(a) = cos(2 pi k/n) means a/360 = +-k/n + an integer: test the angle itself
    mc = r.minpolys()[0]
    d = mc.degree()
    q = [c * (2 ** (d - i)) for i, c in enumerate(mc.coeffs())]  # the monic polynomial of 2 cos
    if any(c.q != 1 for c in q):
        return None  # 2 cos is not an algebraic integer
    zq = fmpz_poly([int(c.p) for c in q])
    nmax = 8 * d * d if d > 1 else 6  # phi(n) >= sqrt(n/2) and phi(n)/2 = d
    bits = 2 * nmax.bit_length() + 96
    t = r.degrees_ball(bits) / 360  # a rational j/n if anything
    cand = Fraction(_with_prec(bits, lambda: t.mid().str(bits // 3, radius=False))).limit_denominator(nmax)
    n, j = cand.denominator, cand.numerator
    same_poly = fmpz_poly.cos_minpoly(n) == zq
    # zq = cos_minpoly(n): 2 cos = 2 cos(2 pi j'/n) for some j'; the ball of t (radius far below
    # 1/(2n)) holding j/n proves j' = j
    if same_poly and _with_prec(bits, lambda: t.overlaps(arb(j) / n)):
        return 360 * cand
    return None


def _parse_algebraic(text: str, name: str):
    """``Fraction`` (rational degrees) or :class:`AlgebraicAngle` of an algebraic angle text."""
    if len(text) > MAX_TEXT:
        raise AngleBoundError(f"{name} must be at most {MAX_TEXT} characters, got {abbreviate(text)}")
    P = _Parser(text, name)
    offset, sign, func, X = P.angle()
    if abs(offset) > MAX_ANGLE:
        raise AngleBoundError(f"{name} must be in [-{MAX_ANGLE}, {MAX_ANGLE}] degrees, got {abbreviate(text)}")
    _check_domain(X, name, text)
    if func in ("acos", "asin"):
        one = ("num", Fraction(1))
        if _exact_sign(("sub", one, X)) < 0 or _exact_sign(("add", one, X)) < 0:
            raise ValueError(f"{name}: {func}(X) needs -1 <= X <= 1, got X = {_node_text(X)} "
                             f"(about {float(_with_prec(64, lambda: _arb(X, 64)).mid()):.6g})")
    a = AlgebraicAngle(offset, sign, func, X)
    rat = _rational_degrees(a)
    return a if rat is None else rat
