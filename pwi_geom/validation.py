"""Argument checks shared by every package of the project.

Each raises ``TypeError`` (wrong kind) or ``ValueError`` (out of range) with a
message naming the parameter and its accepted range.

>>> check_int(3, "max_period", 1, 100000)
3
>>> check_int(0, "max_period", 1, 100000)
Traceback (most recent call last):
...
ValueError: max_period must be an integer in [1, 100000], got 0
>>> check_int(2.0, "n", 0)
Traceback (most recent call last):
...
TypeError: n must be an integer >= 0, got 2.0
>>> check_real(0.5, "r", 0, 1, hi_open=False)
0.5
>>> check_flag("no", "phi")
Traceback (most recent call last):
...
TypeError: phi must be True or False, got str 'no'
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["check_int", "check_real", "check_flag", "check_min_area"]


def _int_range(lo, hi) -> str:
    if lo is not None and hi is not None:
        return f" in [{lo}, {hi}]"
    if lo is not None:
        return f" >= {lo}"
    if hi is not None:
        return f" <= {hi}"
    return ""


def check_int(value, name: str, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an ``int``: a Python or NumPy integer (not a bool) in ``[lo, hi]``.

    ``lo`` or ``hi`` None: no bound on that side.  ``name`` is the parameter
    as the caller knows it (a CLI passes its flag, ``--workers``).
    """
    rng = _int_range(lo, hi)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer{rng}, got {value!r}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ValueError(f"{name} must be an integer{rng}, got {value!r}")
    return int(value)


def check_real(value, name: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = True,
               hi_open: bool = True, what: str = "a real number", shown: str | None = None) -> float:
    """``value`` as a finite ``float`` (any ``numbers.Real`` but a bool) in the range
    ``(lo, hi)``, each bound open or closed as asked.

    ``what`` names the kind of number in the message (``"an angle in radians"``),
    ``shown`` the range as it reads best (``"(0, pi/2)"``; default from the bounds).
    """
    lb, rb = ("(" if lo_open else "["), (")" if hi_open else "]")
    if shown is None:
        shown = f"{lb}{lo}, {hi}{rb}" if (math.isfinite(lo) or math.isfinite(hi)) else ""
    rng = f" in {shown}" if shown else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be {what}{rng}, got {value!r}")
    v = float(value)
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        raise ValueError(f"{name} must be {what}{rng}, got {value!r}")
    return v


def check_flag(value, name: str) -> bool:
    """A flag takes a boolean only (``bool`` or ``numpy.bool_``): ``'no'`` is not False."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def check_min_area(min_area) -> float:
    """The completeness threshold of the cell search: steradians in ``[0, 2 pi)``."""
    return check_real(min_area, "min_area", 0.0, 2 * math.pi, lo_open=False, what="a number of steradians",
                      shown="[0, 2 pi)")
