"""Input checks of the flowing-layer model, shared by its functions and by the
packages built on it (``diffusion``, ``tumbler``).

Each raises ``TypeError`` (wrong kind) or ``ValueError`` (out of range) with a
message naming the parameter and its accepted range.

>>> check_eps(0.15)
0.15
>>> check_eps(0.5)
Traceback (most recent call last):
...
ValueError: eps (layer thickness) must be in [0, 0.5), got 0.5
>>> check_interface("balanced")
1
"""

from __future__ import annotations

import math
import numbers

import numba as nb
import numpy as np
# re-exported: one copy of each check for every package
from pwi_geom import check_int, check_protocol, check_real  # noqa: F401

__all__ = ["INTERFACES", "EPS_MAX", "check_protocol", "check_eps", "check_interface", "check_points",
           "check_n", "check_int", "check_real"]

#: The layer-interface variants: the paper's, the balanced (thinner, area-preserving)
#: and the conservative one (see :func:`flowing_layer.layer_thickness`).
INTERFACES = ("paper", "balanced", "conservative")
#: Layer thickness eps is accepted in [0, EPS_MAX).
EPS_MAX = 0.5
DOMAIN_TOL = 1e-9


def check_eps(eps, name: str = "eps") -> float:
    if isinstance(eps, bool) or not isinstance(eps, numbers.Real):
        raise TypeError(f"{name} (layer thickness) must be a real number in [0, 0.5), got {eps!r}")
    e = float(eps)
    if not math.isfinite(e) or not 0.0 <= e < 0.5:
        raise ValueError(f"{name} (layer thickness) must be in [0, 0.5), got {eps!r}")
    return e


def check_interface(interface) -> int:
    if interface not in INTERFACES:
        raise ValueError(f"interface must be one of {INTERFACES}, got {interface!r}")
    return INTERFACES.index(interface)


def check_action(action) -> int:
    if action not in ("U", "W"):
        raise ValueError(f"action must be 'U' or 'W', got {action!r}")
    return 0 if action == "U" else 1


def check_duration(duration, name: str = "duration") -> float:
    if isinstance(duration, bool) or not isinstance(duration, numbers.Real):
        raise TypeError(f"{name} must be a real number >= 0 (time in units of 1/omega), got {duration!r}")
    d = float(duration)
    if not math.isfinite(d) or d < 0:
        raise ValueError(f"{name} must be a finite number >= 0 (time in units of 1/omega), got {duration!r}")
    return d


def check_n(n, name: str = "iterations") -> int:
    """A number of iterations: an integer >= 0."""
    return check_int(n, name, 0)


@nb.njit(cache=True)
def _first_bad(a, tol):
    """Index of the first point that is not finite or outside the half ball, or -1."""
    lim = (1.0 + tol) ** 2
    for i in range(a.shape[0]):
        x = a[i, 0]
        y = a[i, 1]
        z = a[i, 2]
        r2 = x * x + y * y + z * z
        if not (r2 <= lim and y <= tol):  # also catches NaN
            return i
    return -1


def check_points(points, name: str = "points"):
    """Float64 (n, 3) array of points of the lower half ball.

    Returns ``(array, was_1d)``.  Accepts ``|p| <= 1`` and ``y <= 0`` within
    ``DOMAIN_TOL``; raises otherwise (nothing is clipped).
    """
    if np.iscomplexobj(points):
        raise TypeError(f"{name} must be real coordinates, got a complex array")
    try:
        a = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of floats of shape (3,) or (n, 3)") from exc
    was_1d = a.ndim == 1
    if was_1d:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (n, 3), got {np.shape(points)}")
    a = np.ascontiguousarray(a)
    if a.shape[0] >= 64 and _first_bad(a, DOMAIN_TOL) < 0:
        return a, was_1d  # one compiled pass for large inputs; the messages below otherwise
    if not np.all(np.isfinite(a)):
        i = int(np.argmax(~np.all(np.isfinite(a), axis=1)))
        raise ValueError(f"{name} contains NaN or infinite coordinates (point {i})")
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
    return np.ascontiguousarray(a), was_1d
