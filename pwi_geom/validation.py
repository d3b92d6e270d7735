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
>>> check_points_in([0.0, -1.0, 0.0], "hemisphere").tolist()
[[0.0, -1.0, 0.0]]
>>> check_points_in([[0.0, -0.5, 0.0], [0.0, 0.2, 0.0]], "half_ball", "seeds")
Traceback (most recent call last):
...
ValueError: seeds must lie in the lower half ball |p| <= 1, y <= 0 (tolerance 1e-09); point 1 has y = 0.2
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["check_int", "check_real", "check_flag", "check_min_area", "check_points_in", "POINT_DOMAINS",
           "DOMAIN_TOL"]

#: the domains of :func:`check_points_in`: the PWI's points (the lower unit
#: hemisphere, the bed's surface) and the flowing layer's (the lower half ball)
POINT_DOMAINS = ("hemisphere", "half_ball")
#: how far outside its domain a point may be and still be accepted (rounding)
DOMAIN_TOL = 1e-9
#: at least this many points are checked in one compiled pass first (the messages follow otherwise)
_FAST_CHECK_POINTS = 64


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


def check_points_in(points, domain: str, name: str = "points") -> np.ndarray:
    """``points`` as a C-contiguous float64 array of shape ``(n, 3)``, checked to lie in ``domain``.

    Parameters
    ----------
    points : array_like, shape (3,) or (n, 3)
        One point or ``n`` points; a single point gives shape ``(1, 3)``
        (``np.ndim(points) == 1`` tells a caller that returns one point).
    domain : {"hemisphere", "half_ball"}
        ``"hemisphere"``: the lower unit hemisphere ``|p| = 1``, ``y <= 0``
        (the piecewise isometry's points); ``"half_ball"``: the lower half
        ball ``|p| <= 1``, ``y <= 0`` (the flowing layer's).  Both within
        :data:`DOMAIN_TOL`.
    name : str
        The parameter as the caller knows it, in the messages.

    Raises
    ------
    TypeError
        Not real numbers (complex, text).
    ValueError
        A wrong shape, NaN or infinite coordinates, a point outside the
        domain (the message names ``name``, the domain and the first such
        point).  Nothing is clipped or projected.
    """
    if domain not in POINT_DOMAINS:
        raise ValueError(f"domain must be one of {POINT_DOMAINS}, got {domain!r}")
    if np.iscomplexobj(points):
        raise TypeError(f"{name} must be real coordinates, got a complex array")
    try:
        a = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of floats of shape (3,) or (n, 3)") from exc
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (n, 3), got {np.shape(points)}")
    a = np.ascontiguousarray(a)
    ball = domain == "half_ball"
    if ball and a.shape[0] >= _FAST_CHECK_POINTS:
        from ._kernels import make_first_outside_kernel

        if make_first_outside_kernel()(a, DOMAIN_TOL) < 0:
            return a  # one compiled pass for large inputs; the messages below otherwise
    finite = np.all(np.isfinite(a), axis=1)
    if not np.all(finite):
        i = int(np.argmin(finite))
        raise ValueError(f"{name} contains NaN or infinite coordinates (point {i})")
    if ball:
        r2 = np.einsum("ij,ij->i", a, a)
        bad = r2 > (1.0 + DOMAIN_TOL) ** 2
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ValueError(f"{name} must lie in the lower half ball |p| <= 1, y <= 0 "
                             f"(tolerance {DOMAIN_TOL}); point {i} has |p| = {math.sqrt(r2[i])!r}")
        if np.any(a[:, 1] > DOMAIN_TOL):
            i = int(np.argmax(a[:, 1]))
            raise ValueError(f"{name} must lie in the lower half ball |p| <= 1, y <= 0 "
                             f"(tolerance {DOMAIN_TOL}); point {i} has y = {float(a[i, 1])!r}")
        return a
    r = np.linalg.norm(a, axis=1)
    bad = np.abs(r - 1) > DOMAIN_TOL
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ValueError(f"{name} must lie on the unit sphere (|p| = 1 within {DOMAIN_TOL}); "
                         f"point {i} has |p| = {float(r[i])!r}")
    if np.any(a[:, 1] > DOMAIN_TOL):
        i = int(np.argmax(a[:, 1]))
        raise ValueError(f"{name} must lie in the lower hemisphere y <= 0 (the bed); "
                         f"point {i} has y = {float(a[i, 1])!r}")
    return a
