"""Parsing protocol angles given in degrees into exact rationals.

Every protocol angle is a rational number of degrees, hence a rational
multiple of pi.  This module turns user input (int, decimal string, fraction
string, :class:`fractions.Fraction`, :class:`decimal.Decimal`, float) into an exact
:class:`fractions.Fraction` of degrees, with clear errors for bad input.

A float is read by its shortest decimal representation (``57.3`` means
``573/10`` degrees), not by its binary value.
"""

from __future__ import annotations

import decimal
import math
import numbers
from fractions import Fraction

__all__ = ["parse_degrees", "reduce_mod_180", "format_degrees"]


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
        return value
    if isinstance(value, decimal.Decimal):
        if not value.is_finite():
            raise ValueError(f"{name} {accepted}, got Decimal({str(value)!r})")
        return Fraction(value)
    if isinstance(value, numbers.Integral):
        return Fraction(int(value))
    if isinstance(value, numbers.Real) and not isinstance(value, numbers.Rational):
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f"{name} {accepted}, got {x!r}")
        return Fraction(repr(x))
    if isinstance(value, numbers.Rational):
        return Fraction(value.numerator, value.denominator)
    if isinstance(value, str):
        s = value.strip()
        try:
            f = Fraction(s)
        except (ValueError, ZeroDivisionError):
            raise ValueError(f"{name} {accepted}, got {value!r}") from None
        return f
    raise TypeError(f"{name} {accepted}, got {type(value).__name__} {value!r}")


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
