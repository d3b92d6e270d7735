"""Parsing protocol angles given in degrees into exact rationals.

Every protocol angle is a rational number of degrees, hence a rational
multiple of pi.  This module turns user input (int, decimal string, fraction
string, :class:`fractions.Fraction`, :class:`decimal.Decimal`, float) into an exact
:class:`fractions.Fraction` of degrees, with clear errors for bad input.

A float is read by its shortest decimal representation (``57.3`` means
``573/10`` degrees), not by its binary value.

Bounds (one rule for the CLI and the Python API, checked before any exact
value is built, so that no input can hang the parser): an angle is at most
:data:`MAX_ANGLE` (10^6) degrees in absolute value, its text at most
:data:`MAX_TEXT` characters, a decimal exponent at most :data:`MAX_EXPONENT`
in absolute value, and the denominator of the exact value has at most
:data:`MAX_DIGITS` digits.  Messages abbreviate long numbers
(:func:`abbreviate`).
"""

from __future__ import annotations

import decimal
import math
import numbers
import re
from fractions import Fraction

__all__ = ["parse_degrees", "reduce_mod_180", "format_degrees", "abbreviate", "AngleBoundError",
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


def parse_degrees(value, name: str = "angle") -> Fraction:
    """Return ``value`` (degrees) as an exact :class:`~fractions.Fraction`.

    Parameters
    ----------
    value : int, float, str, Fraction or Decimal
        ``57``, ``57.5``, ``"57.5"``, ``"115/2"``, ``Fraction(115, 2)``,
        ``Decimal("57.5")`` (read exactly).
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
        return _fraction_of_text(value.strip(), name, value, accepted)
    raise TypeError(f"{name} {accepted}, got {type(value).__name__} {abbreviate(repr(value))}")


def reduce_mod_180(deg: Fraction) -> Fraction:
    """Reduce an angle in degrees to ``[0, 180)``.

    >>> reduce_mod_180(Fraction(237))
    Fraction(57, 1)
    >>> reduce_mod_180(Fraction(-30))
    Fraction(150, 1)
    >>> reduce_mod_180(Fraction(180))
    Fraction(0, 1)
    """
    return deg - 180 * (deg // 180)


def format_degrees(deg: Fraction) -> str:
    """Short exact text for an angle: ``'57'``, ``'115/2'``."""
    deg = Fraction(deg)
    return str(deg.numerator) if deg.denominator == 1 else f"{deg.numerator}/{deg.denominator}"
