"""The piecewise isometry ``f = W o U`` on the lower hemisphere.

Two implementations of the same map:

* exact, on points given as 3-tuples of field elements (rays: any positive
  multiple represents the same point), deciding every piece by an exact sign;
* float64, vectorised over arrays of shape ``(n, 3)`` of unit vectors, for
  plotting and sampling.

Ownership: for an action with cut normal ``n``, piece 0 is ``n.p > 0`` and
piece 1 (which owns the cut) is ``n.p <= 0``.  The inverse of an action uses
the image pieces: image of piece 1 is ``m.q > 0`` and image of piece 0 is
``m.q <= 0`` with ``m = sin(theta) D - sigma cos(theta) E``; on the rim the
two halves of a chord are identified (the jump), so ``f^-1 o f`` is the
identity except on the preimages of the upstream half rim, where it returns
the identified point.

Examples
--------
>>> import numpy as np
>>> from pwi_geom import Protocol
>>> p = Protocol(90, 90)
>>> q = np.array([[1.0, -1.0, 1.0]]) / np.sqrt(3)
>>> np.round(forward(q, p, 2), 12).tolist() == np.round(q, 12).tolist()
True
"""

from __future__ import annotations

import numpy as np

from .exact_linalg import matTvec, matvec
from .vocabulary import renamed
from .predicates import sign_dot
from .validation import check_int, check_points_in

__all__ = [
    "forward", "inverse", "half_map", "action_map", "action_inverse",
    "exact_forward", "exact_inverse", "exact_half_map", "exact_action",
    "exact_action_inverse", "itinerary", "validate_points", "forward_fast",
]



def validate_points(points, name: str = "points") -> np.ndarray:
    """Deprecated name of ``check_points_in(points, "hemisphere", name)``
    (:func:`pwi_geom.check_points_in`; renamed in tumbler 0.2)."""
    import warnings

    warnings.warn("validate_points is deprecated, use 'check_points_in' (check_points_in(points, 'hemisphere'); "
                  "renamed in tumbler 0.2)", DeprecationWarning, stacklevel=2)
    return check_points_in(points, "hemisphere", name)


def _apply_action_float(act, pts):
    if act.identity:
        return pts.copy()
    s = pts @ act.cut_normal
    out = pts @ act.rotation.T
    one = s <= 0
    if np.any(one):
        out[one] = pts[one] @ act.flipped.T
    return out


def _apply_action_inverse_float(act, pts):
    if act.identity:
        return pts.copy()
    m = act.image_normal  # from the exact geometry, like the cut normal
    s = pts @ m
    out = pts @ act.rotation  # R^-1 = R^T: rows p @ R
    one = s > 0
    if np.any(one):
        out[one] = pts[one] @ act.flipped
    return out


def action_map(points, protocol, which: str = "U", *, validate: bool = True) -> np.ndarray:
    """Apply one action (``"U"`` or ``"W"``) to float points, shape ``(n, 3)``."""
    _check_protocol(protocol)
    pts = check_points_in(points, "hemisphere") if validate else np.asarray(points, float)
    return _apply_action_float(protocol.actions[_which(which)], pts)


def action_inverse(points, protocol, which: str = "U", *, validate: bool = True) -> np.ndarray:
    """Inverse of one action on float points."""
    _check_protocol(protocol)
    pts = check_points_in(points, "hemisphere") if validate else np.asarray(points, float)
    return _apply_action_inverse_float(protocol.actions[_which(which)], pts)


def _check_protocol(protocol):
    """Every map of the package takes ``(points, protocol, ...)``: points first."""
    from .protocol import check_protocol

    check_protocol(protocol)


def _which(which):
    if which not in ("U", "W"):
        raise ValueError(f"which must be 'U' or 'W', got {which!r}")
    return 0 if which == "U" else 1


def _check_n(n):
    return check_int(n, "iterations", 0)


def half_map(points, protocol) -> np.ndarray:
    """The half iteration U on float points."""
    return action_map(points, protocol, "U")


def _float_input(points, protocol, n):
    """The checked ``(points, n)`` of a map on float points."""
    _check_protocol(protocol)
    n = _check_n(n)
    return check_points_in(points, "hemisphere"), n


@renamed(n="iterations")
def forward(points, protocol, iterations: int = 1) -> np.ndarray:
    """``f^n`` (``n = iterations``) on float points of shape ``(3,)`` or ``(n, 3)``."""
    pts, n = _float_input(points, protocol, iterations)
    U, W = protocol.actions
    for _ in range(n):
        pts = _apply_action_float(W, _apply_action_float(U, pts))
    return pts


@renamed(n="iterations")
def forward_fast(points, protocol, iterations: int = 1, parallel: bool = True) -> np.ndarray:
    """``f^n`` on float points with a compiled (numba) kernel, parallel over
    points; same results as :func:`forward` (identical arithmetic)."""
    from ._kernels import forward_arrays, make_forward_kernel

    pts, n = _float_input(points, protocol, iterations)
    return make_forward_kernel(bool(parallel))(np.ascontiguousarray(pts), n, *forward_arrays(protocol))


@renamed(n="iterations")
def inverse(points, protocol, iterations: int = 1) -> np.ndarray:
    """``f^-n`` on float points."""
    pts, n = _float_input(points, protocol, iterations)
    U, W = protocol.actions
    for _ in range(n):
        pts = _apply_action_inverse_float(U, _apply_action_inverse_float(W, pts))
    return pts


# -- exact ------------------------------------------------------------------
def _exact_point(protocol, p):
    _check_protocol(protocol)
    K = protocol.field
    if len(p) != 3:
        raise ValueError(f"an exact point must have 3 coordinates, got {len(p)}")
    v = tuple(K(x) for x in p)
    if all(x.is_zero() for x in v):
        raise ValueError("an exact point (ray) must not be the zero vector")
    if v[1].sign() > 0:
        raise ValueError("an exact point must lie in the lower hemisphere y <= 0 (the bed)")
    return v


def exact_action(p, protocol, which: str = "U", *, piece: list | None = None):
    """Apply one action exactly to a ray ``p`` (3 field elements).

    If ``piece`` is a list, the piece index used (0 or 1) is appended.
    """
    act = protocol.exact_actions[_which(which)]
    if act.identity:
        if piece is not None:
            piece.append(0)
        return tuple(p)
    s = sign_dot(act.cut_normal, p)
    k = 0 if s > 0 else 1
    if piece is not None:
        piece.append(k)
    return matvec(act.rotation if k == 0 else act.flipped, p)


def exact_action_inverse(p, protocol, which: str = "U"):
    act = protocol.exact_actions[_which(which)]
    if act.identity:
        return tuple(p)
    K = protocol.field
    st, ct = K.sin_deg(act.theta_deg), K.cos_deg(act.theta_deg)
    m = tuple(st * act.downstream[i] - act.sigma * ct * act.E[i] for i in range(3))
    s = sign_dot(m, p)
    return matTvec(act.flipped if s > 0 else act.rotation, p)


def exact_half_map(p, protocol):
    """U exactly on one ray."""
    return exact_action(_exact_point(protocol, p), protocol, "U")


def _exact_iterate(p, protocol, n, step):
    """``n`` times ``v = step(v)`` from the checked exact ray ``p``."""
    n = _check_n(n)
    v = _exact_point(protocol, p)
    for _ in range(n):
        v = step(v)
    return v


@renamed(n="iterations")
def exact_forward(p, protocol, iterations: int = 1):
    """``f^n`` exactly on one ray ``p`` (coordinates: ints, Fractions or field elements)."""
    return _exact_iterate(p, protocol, iterations,
                          lambda v: exact_action(exact_action(v, protocol, "U"), protocol, "W"))


@renamed(n="iterations")
def exact_inverse(p, protocol, iterations: int = 1):
    """``f^-n`` exactly on one ray."""
    return _exact_iterate(p, protocol, iterations,
                          lambda v: exact_action_inverse(exact_action_inverse(v, protocol, "W"), protocol, "U"))


@renamed(n="iterations")
def itinerary(p, protocol, iterations: int) -> tuple[int, ...]:
    """Exact itinerary of a ray over ``iterations`` iterations: the piece
    (0/1) of each half step, length ``2 * iterations``."""
    n = iterations
    word: list[int] = []
    _exact_iterate(p, protocol, n, lambda v: exact_action(exact_action(v, protocol, "U", piece=word), protocol,
                                                           "W", piece=word))
    return tuple(word)
