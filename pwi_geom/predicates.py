"""Geometric predicates: float64 with a rigorous error bound, exact fallback.

Vectors (points as rays, great circles as normals) are :class:`LazyVec`: a
float64 approximation of the *unit* vector, a bound ``err`` on the Euclidean
norm of its error, and a way to obtain the exact vector over the protocol's
field (computed on first need and cached).  A predicate first evaluates in
float64; if the magnitude exceeds the error bound (input errors propagated
through the multilinear form plus the rounding of the evaluation) the sign is
proven and returned.  Otherwise the exact vectors are formed and the sign is
decided exactly.  The counts of both paths are in :func:`predicate_stats`.

>>> from pwi_geom.field import RealCyclotomicField
>>> K = RealCyclotomicField(4)
>>> x = LazyVec.from_exact((K(1), K(0), K(0)))
>>> y = LazyVec.from_exact((K(0), K(1), K(0)))
>>> orient(x, y, LazyVec.from_exact((K(0), K(0), K(1))))
1
>>> orient(x, y, LazyVec.from_exact((K(1), K(1), K(0))))   # degenerate: exact zero
0
"""

from __future__ import annotations

import math

from .exact_linalg import cross as exact_cross
from .exact_linalg import det as exact_det
from .exact_linalg import dot as exact_dot

__all__ = [
    "LazyVec", "orient", "orient_vertices", "vertex_crosses", "float_side_of_all", "side", "sign_dot",
    "predicate_stats", "reset_predicate_stats",
    "exact_dot", "exact_cross", "exact_det", "exact_sign", "exact_is_zero",
]

_U = 2.0 ** -53
# rounding of a 3x3 determinant (cross then dot) of vectors of norm <= 1+d:
# at most gamma_4 times the sum of the six |triple products|, each <= (1+d)^3.
_DET_ROUND = 6 * 4.5 * _U
_DOT_ROUND = 3 * 3.5 * _U

_STATS = {"float": 0, "exact": 0}


def _det_bound(e: float) -> float:
    """Bound on the float error of ``det(a, b, c)`` for unit approximations
    whose errors sum to ``e`` (input errors through the trilinear form, plus
    the rounding of its evaluation)."""
    g = 1.0 + e
    return e * g * g * 1.01 + _DET_ROUND * g * g * g


def predicate_stats() -> dict:
    """Counts of predicate evaluations decided in float64 and exactly.

    Returns a dict with ``float``, ``exact``, ``total`` and ``exact_share``.
    """
    tot = _STATS["float"] + _STATS["exact"]
    return {"float": _STATS["float"], "exact": _STATS["exact"], "total": tot,
            "exact_share": (_STATS["exact"] / tot) if tot else 0.0}


def reset_predicate_stats() -> None:
    _STATS["float"] = 0
    _STATS["exact"] = 0




def exact_sign(x) -> int:
    """Exact sign of a field element, counted as an exact predicate."""
    _STATS["exact"] += 1
    return x.sign()


def exact_is_zero(x) -> bool:
    """Exact zero test, counted as an exact predicate."""
    _STATS["exact"] += 1
    return x.is_zero()


def sign_dot(a, b) -> int:
    """Exact sign of ``a . b`` for exact 3-vectors (counted as exact)."""
    _STATS["exact"] += 1
    return exact_dot(a, b).sign()


class LazyVec:
    """A direction with a float64 unit approximation and a lazy exact value.

    Parameters
    ----------
    approx : tuple of 3 floats
        Approximation of the unit vector in the direction of the exact vector.
    err : float
        Bound on ``|approx - exact/|exact||`` (Euclidean).
    thunk : callable returning a 3-tuple of field elements, or None
        Computes the exact vector (any positive multiple).
    exact : 3-tuple of field elements, optional
        Exact value if already known.
    """

    __slots__ = ("approx", "err", "_thunk", "_exact")

    def __init__(self, approx, err, thunk=None, exact=None):
        self.approx = approx
        self.err = err
        self._thunk = thunk
        self._exact = exact

    @classmethod
    def from_exact(cls, v) -> "LazyVec":
        """Build from an exact vector; the float part is certified with arb."""
        balls = [x.accurate_ball(60) for x in v]
        mids = [float(b.mid()) for b in balls]
        n = math.sqrt(mids[0] ** 2 + mids[1] ** 2 + mids[2] ** 2)
        if n == 0.0:
            raise ValueError("zero vector")
        rad = math.sqrt(sum(float(b.rad()) ** 2 for b in balls))
        # error of normalising an approximation with absolute error rad:
        # |u - v/|v|| <= 2 |u|v| - v| / |v|, plus rounding.
        approx = (mids[0] / n, mids[1] / n, mids[2] / n)
        err = 2.0 * (rad + 4 * _U * n) / max(n - rad, 1e-300) + 8 * _U
        return cls(approx, err, exact=tuple(v))

    @property
    def exact(self):
        if self._exact is None:
            self._exact = self._thunk()
            self._thunk = None
        return self._exact

    def __neg__(self):
        a = self.approx
        ex = self._exact
        if ex is not None:
            return LazyVec((-a[0], -a[1], -a[2]), self.err, exact=tuple(-x for x in ex))
        return LazyVec((-a[0], -a[1], -a[2]), self.err, thunk=lambda: tuple(-x for x in self.exact))

    def __repr__(self):
        return f"LazyVec(({self.approx[0]:.6g}, {self.approx[1]:.6g}, {self.approx[2]:.6g}), err={self.err:.2g})"


def orient(a: LazyVec, b: LazyVec, c: LazyVec) -> int:
    """Sign of ``det(a, b, c) = a . (b x c)`` (exact)."""
    ax, ay, az = a.approx
    bx, by, bz = b.approx
    cx, cy, cz = c.approx
    d = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    bound = _det_bound(a.err + b.err + c.err)
    if d > bound:
        _STATS["float"] += 1
        return 1
    if d < -bound:
        _STATS["float"] += 1
        return -1
    _STATS["exact"] += 1
    return exact_det(a.exact, b.exact, c.exact).sign()


def vertex_crosses(edges) -> list:
    """Float cross products ``b x c`` of the consecutive normals
    ``b = edges[i]``, ``c = edges[i + 1]`` (cyclically), with the two error
    bounds: the terms :func:`orient_vertices` reuses for every cut.

    >>> from pwi_geom.field import RealCyclotomicField
    >>> K = RealCyclotomicField(4)
    >>> E = [LazyVec.from_exact(tuple(K(x) for x in v)) for v in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
    >>> [c[:3] for c in vertex_crosses(E)]
    [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
    """
    k = len(edges)
    out = []
    for i in range(k):
        b, c = edges[i], edges[(i + 1) % k]
        bx, by, bz = b.approx
        cx, cy, cz = c.approx
        out.append((by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx, b.err, c.err))
    return out


def orient_vertices(a: LazyVec, edges, crosses) -> list:
    """``[orient(a, edges[i], edges[i + 1]) for i in range(k)]`` (cyclically)
    from the cached :func:`vertex_crosses` of ``edges``: the same floats, the
    same error bound and the same exact fallback as :func:`orient`, so the
    same signs and counts.

    >>> from pwi_geom.field import RealCyclotomicField
    >>> K = RealCyclotomicField(4)
    >>> V = lambda *c: LazyVec.from_exact(tuple(K(x) for x in c))
    >>> E = [V(1, 0, 0), V(0, 1, 0), V(0, 0, 1)]
    >>> n = V(1, 1, 0)        # the vertices are e_z, e_x, e_y; the cut passes through e_z
    >>> orient_vertices(n, E, vertex_crosses(E)) == [orient(n, E[i], E[(i + 1) % 3]) for i in range(3)]
    True
    >>> orient_vertices(n, E, vertex_crosses(E))   # n . e_z = 0 exactly: decided exactly
    [0, 1, 1]
    """
    ax, ay, az = a.approx
    ea = a.err
    out = []
    nf = 0
    k = len(crosses)
    for i in range(k):
        X, Y, Z, eb, ec = crosses[i]
        d = ax * X + ay * Y + az * Z
        bound = _det_bound(ea + eb + ec)
        if d > bound:
            nf += 1
            out.append(1)
        elif d < -bound:
            nf += 1
            out.append(-1)
        else:
            _STATS["exact"] += 1
            out.append(exact_det(a.exact, edges[i].exact, edges[(i + 1) % k].exact).sign())
    _STATS["float"] += nf
    return out


def float_side_of_all(approx, err, crosses) -> int:
    """``1`` (``-1``) when float64 with the error bound of :func:`orient`
    proves every vertex of the polygon of :func:`vertex_crosses` ``crosses``
    strictly on the positive (negative) side of the great circle of normal
    ``approx`` (error ``err``), else ``0``: then the caller decides with
    :func:`orient_vertices`.  The decisions are counted as
    :func:`orient_vertices` counts them (only when they are all proven).

    >>> from pwi_geom.field import RealCyclotomicField
    >>> K = RealCyclotomicField(4)
    >>> E = [LazyVec.from_exact(tuple(K(x) for x in v)) for v in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
    >>> X = vertex_crosses(E)
    >>> float_side_of_all((1.0, 1.0, 1.0), 0.0, X), float_side_of_all((-1.0, -1.0, -1.0), 0.0, X)
    (1, -1)
    >>> float_side_of_all((1.0, -1.0, 0.0), 0.0, X), float_side_of_all((1.0, 1.0, 0.0), 0.0, X)
    (0, 0)
    """
    ax, ay, az = approx
    sgn = 0
    for X, Y, Z, eb, ec in crosses:
        d = ax * X + ay * Y + az * Z
        bound = _det_bound(err + eb + ec)
        if d > bound:
            if sgn < 0:
                return 0
            sgn = 1
        elif d < -bound:
            if sgn > 0:
                return 0
            sgn = -1
        else:
            return 0
    _STATS["float"] += len(crosses)
    return sgn


def side(n: LazyVec, p: LazyVec) -> int:
    """Sign of ``n . p`` (exact)."""
    ax, ay, az = n.approx
    bx, by, bz = p.approx
    d = ax * bx + ay * by + az * bz
    e = n.err + p.err
    bound = e * (1.0 + e) * 1.01 + _DOT_ROUND * (1.0 + e) ** 2
    if d > bound:
        _STATS["float"] += 1
        return 1
    if d < -bound:
        _STATS["float"] += 1
        return -1
    _STATS["exact"] += 1
    return exact_dot(n.exact, p.exact).sign()
