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

import numpy as np
# re-exported: one copy of each check for every package
from pwi_geom import check_int, check_points_in, check_protocol, check_real  # noqa: F401

__all__ = ["INTERFACES", "EPS_MAX", "check_protocol", "check_eps", "check_interface", "check_points_in",
           "check_n", "check_int", "check_real",
           "check_points"]  # deprecated (0.2): check_points_in

#: The layer-interface variants: the paper's, the balanced (thinner, area-preserving)
#: and the conservative one (see :func:`flowing_layer.layer_thickness`).
INTERFACES = ("paper", "balanced", "conservative")
#: Layer thickness eps is accepted in [0, EPS_MAX).
EPS_MAX = 0.5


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


def check_points(points, name: str = "points"):
    """Deprecated: ``(check_points_in(points, "half_ball", name), np.ndim(points) == 1)``
    (:func:`pwi_geom.check_points_in`, one validator for both domains that
    returns the array; renamed in tumbler 0.2)."""
    import warnings

    warnings.warn("check_points is deprecated, use 'check_points_in' (pwi_geom.check_points_in(points, "
                  "'half_ball'), which returns the array only; renamed in tumbler 0.2)", DeprecationWarning,
                  stacklevel=2)
    a = check_points_in(points, "half_ball", name)
    return a, np.ndim(points) == 1
