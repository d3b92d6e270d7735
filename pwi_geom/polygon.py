"""Convex spherical polygons bounded by great-circle arcs, with exact clipping.

A polygon is the intersection of half-spaces ``m_i . p >= 0`` (closed edge)
or ``m_i . p > 0`` (open edge) with inward normals ``m_i`` given in cyclic
order such that each vertex is ``v_i = m_i x m_{i+1}`` (a positive multiple).
One edge is a hemisphere, two edges a lune (antipodal vertices); three or
more edges a polygon in an open hemisphere.

Clipping by a great circle decides every vertex side with :func:`orient`
(float64 with an error bound, exact otherwise), so emptiness (of the
interior) is decided exactly: a side is empty exactly when no vertex lies
strictly on it.  Lower-dimensional leftovers (a cut along an edge or through
a vertex) are not kept as polygons; the points on them are owned, pointwise,
by the side that owns the cut.

Examples
--------
>>> from pwi_geom.field import RealCyclotomicField
>>> K = RealCyclotomicField(4)
>>> V = lambda *c: LazyVec.from_exact(tuple(K(x) for x in c))
>>> H = SphericalPolygon([V(0, -1, 0)], [True])      # lower hemisphere
>>> east, west = H.split(V(1, 0, 0))                  # x > 0 | x <= 0
>>> q, _ = east.split(V(0, 0, 1))                     # quarter x>0, z>0
>>> q.n_edges, round(q.area_sr, 12) == round(3.141592653589793 / 2, 12)
(3, True)
>>> q.area_interval()[0] < 3.141592653589793 / 2 < q.area_interval()[1]
True
>>> H.split(V(0, -1, 0))[1] is None                   # cut along the rim: nothing below
True
"""

from __future__ import annotations

import math

import numpy as np

from flint import arb

from .field import _Precision
from .predicates import (LazyVec, exact_cross, exact_dot, exact_is_zero, exact_sign, orient, orient_vertices, side,
                         vertex_crosses)
from .vocabulary import renamed

__all__ = ["SphericalPolygon", "lower_hemisphere"]


class SphericalPolygon:
    """Convex spherical polygon (see module docstring).

    Parameters
    ----------
    edges : list of LazyVec
        Inward edge normals in cyclic order (``v_i = m_i x m_{i+1}``).
    closed : list of bool
        Whether each edge belongs to the polygon (ownership of its boundary).
    """

    # a polygon is never changed after construction: its float area, float
    # area enclosure and float vertex cross products are cached on first use
    __slots__ = ("edges", "closed", "_area", "_area_iv", "_crosses")

    def __init__(self, edges, closed):
        if len(edges) != len(closed) or not edges:
            raise ValueError("edges and closed must be non-empty lists of equal length")
        self.edges = list(edges)
        self.closed = list(closed)
        self._area = None
        self._area_iv = None
        self._crosses = None

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    def __repr__(self):
        return f"SphericalPolygon({self.n_edges} edges, area~{self.area_sr:.6g} sr)"

    # -- clipping -------------------------------------------------------------
    @renamed(n="normal")
    def split(self, normal: LazyVec, pos_closed: bool = False):
        """Split by the great circle of normal ``n = normal``: return ``(pos, neg)``.

        ``pos`` is the part with ``n.p > 0`` (its new edge is closed if
        ``pos_closed``), ``neg`` the part with ``n.p < 0`` (new edge normal
        ``-n``, closed unless ``pos_closed``).  A part with empty interior is
        ``None``.
        """
        return self._split(normal, pos_closed)

    def _split(self, n, pos_closed):
        k = len(self.edges)
        E = self.edges
        if k == 1:
            m = E[0]
            if _parallel(m, n):
                s = side(m, n)
                return (self, None) if s > 0 else (None, self)
            return (SphericalPolygon([m, n], [self.closed[0], pos_closed]),
                    SphericalPolygon([m, -n], [self.closed[0], not pos_closed]))
        if k == 2:
            return self._split_lune(n, pos_closed)
        s = orient_vertices(n, E, self.vertex_crosses())
        has_pos = any(x > 0 for x in s)
        has_neg = any(x < 0 for x in s)
        if not has_neg:
            return (self, None)
        if not has_pos:
            return (None, self)
        return (self._side_part(s, n, 1, pos_closed), self._side_part(s, -n, -1, not pos_closed))

    def vertex_crosses(self) -> list:
        """The float cross products of consecutive edge normals with their
        error bounds (:func:`pwi_geom.predicates.vertex_crosses`), computed
        once per polygon: a cut's float side tests reuse them."""
        if self._crosses is None:
            self._crosses = vertex_crosses(self.edges)
        return self._crosses

    def _side_part(self, s, n, sgn, closed_new):
        k = len(self.edges)
        # edge i runs from vertex i-1 to vertex i.  The part on the side sgn
        # starts with the entry edge (vertex i-1 not on the side, vertex i
        # strictly on it) and ends with the exit edge (vertex i not strictly
        # on the side); the cut closes it.
        start = next(i for i in range(k) if s[i] * sgn > 0 and s[i - 1] * sgn <= 0)
        edges, closed = [], []
        i = start
        while True:
            edges.append(self.edges[i])
            closed.append(self.closed[i])
            if s[i] * sgn <= 0:
                break
            i = (i + 1) % k
        edges.append(n)
        closed.append(closed_new)
        return SphericalPolygon(edges, closed)

    def _split_lune(self, n, pos_closed):
        m0, m1 = self.edges
        s0 = orient(n, m0, m1)  # side of vertex v0 = m0 x m1; v1 = -v0
        if s0 != 0:
            s = [s0, -s0]
            return (self._side_part(s, n, 1, pos_closed), self._side_part(s, -n, -1, not pos_closed))
        # the cut passes through both vertices: compare with the edge
        # mid-directions r0 = (m0 x m1) x m0 and r1 = (m1 x m0) x m1.
        a, b, c = m0.exact, m1.exact, n.exact
        if all(x.is_zero() for x in exact_cross(a, b)):
            raise ValueError("degenerate lune")
        v0 = exact_cross(a, b)
        r0 = exact_cross(v0, a)
        r1 = exact_cross(tuple(-x for x in v0), b)
        t0 = exact_sign(exact_dot(c, r0))
        t1 = exact_sign(exact_dot(c, r1))
        if t0 >= 0 and t1 >= 0:
            return (self, None)
        if t0 <= 0 and t1 <= 0:
            return (None, self)
        c0, c1 = self.closed
        if t0 > 0:  # edge 0 on the positive side
            return (SphericalPolygon([m0, n], [c0, pos_closed]),
                    SphericalPolygon([m1, -n], [c1, not pos_closed]))
        return (SphericalPolygon([m1, n], [c1, pos_closed]),
                SphericalPolygon([m0, -n], [c0, not pos_closed]))

    @renamed(n="normal")
    def intersect(self, normal: LazyVec, closed: bool = True):
        """The part with ``normal.p >= 0`` (``> 0`` if not ``closed``), or None."""
        return self.split(normal, pos_closed=closed)[0]

    # -- membership -----------------------------------------------------------
    def contains(self, p: LazyVec) -> bool:
        """Exact membership of a point (ray), honouring the edges' closed/open
        flags as constructed by :meth:`split`.  (When a cut only touches a
        polygon the flags are kept unchanged; for the atoms of the map, use
        :meth:`pwi_geom.Partition.locate`, which decides boundary points by
        their exact itinerary.)"""
        for m, c in zip(self.edges, self.closed):
            s = side(m, p)
            if s < 0 or (s == 0 and not c):
                return False
        return True

    def contains_strictly(self, p: LazyVec) -> bool:
        """Whether ``p`` is in the interior."""
        return all(side(m, p) > 0 for m in self.edges)

    # -- vertices ---------------------------------------------------------------
    def vertices_float(self):
        """Unit vertex vectors (float), ``[]`` for a hemisphere."""
        k = len(self.edges)
        if k == 1:
            return []
        out = []
        for i in range(k):
            a, b = self.edges[i].approx, self.edges[(i + 1) % k].approx
            v = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
            r = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
            out.append((v[0] / r, v[1] / r, v[2] / r))
        return out

    @renamed(n="points")
    def boundary_float(self, points: int = 256) -> np.ndarray:
        """About ``points`` points along the boundary (unit vectors, closed loop), for plotting.

        Each edge is walked along its great circle from its first to its
        second vertex, on the side where the polygon lies (this also handles
        lunes, whose edges join antipodal vertices, and the hemisphere).
        """
        E = [np.array(e.approx) for e in self.edges]
        k = len(E)
        if k == 1:
            m = E[0]
            u = np.cross(m, [1.0, 0.0, 0.0] if abs(m[0]) < 0.9 else [0.0, 0.0, 1.0])
            u /= np.linalg.norm(u)
            w = np.cross(m, u)
            t = np.linspace(0, 2 * np.pi, points)[:, None]
            return np.cos(t) * u + np.sin(t) * w
        V = [np.array(v) for v in self.vertices_float()]
        per = max(4, points // k)
        out = []
        for i in range(k):
            m = E[i] / np.linalg.norm(E[i])
            u, v = V[i - 1], V[i]
            best = None
            for sgn in (1.0, -1.0):
                w = sgn * np.cross(m, u)
                L = math.atan2(float(w @ v), float(u @ v)) % (2 * math.pi)
                if L < 1e-15:
                    L = 0.0
                mid = math.cos(L / 2) * u + math.sin(L / 2) * w
                worst = min(float(e @ mid) for j, e in enumerate(E) if j != i)
                if best is None or worst > best[0]:
                    best = (worst, w, L)
            _, w, L = best
            t = np.linspace(0, L, per, endpoint=False)[:, None]
            out.append(np.cos(t) * u + np.sin(t) * w)
        pts = np.concatenate(out)
        return np.concatenate([pts, pts[:1]])

    def vertices_exact(self):
        k = len(self.edges)
        if k == 1:
            return []
        return [exact_cross(self.edges[i].exact, self.edges[(i + 1) % k].exact) for i in range(k)]

    # -- area -------------------------------------------------------------------
    def area_float(self) -> float:
        """Deprecated: the property :attr:`area_sr` (renamed in tumbler 0.2)."""
        import warnings

        warnings.warn("SphericalPolygon.area_float() is deprecated, use the property 'area_sr' "
                      "(renamed in tumbler 0.2)", DeprecationWarning, stacklevel=2)
        return self.area_sr

    @property
    def area_sr(self) -> float:
        """Area in steradians (float, for plotting): ``2 pi - sum of exterior angles``."""
        if self._area is None:
            self._area = self._area_float()
        return self._area

    def _area_float(self) -> float:
        k = len(self.edges)
        if k == 1:
            return 2 * math.pi
        tot = 0.0
        for i in range(k):
            a, b = self.edges[i].approx, self.edges[(i + 1) % k].approx
            cr = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
            tot += math.atan2(math.sqrt(cr[0] ** 2 + cr[1] ** 2 + cr[2] ** 2),
                              a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        return 2 * math.pi - tot

    def area_ball(self, exact: bool = False, prec: int = 64) -> arb:
        """Certified enclosure of the area (arb ball).

        From the float normals and their error bounds (``exact=False``), or
        from the exact normals (``exact=True``).
        """
        k = len(self.edges)
        with _Precision(prec):
            if k == 1:
                return 2 * arb.pi()
            if exact:
                vecs = [[x.accurate_ball(prec - 4) for x in e.exact] for e in self.edges]
            else:
                vecs = [[arb(c, e.err) for c in e.approx] for e in self.edges]
            tot = arb(0)
            for i in range(k):
                a, b = vecs[i], vecs[(i + 1) % k]
                cr = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
                nrm = (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt()
                dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
                tot += arb.atan2(nrm, dot)
            return 2 * arb.pi() - tot

    def area_interval(self, exact: bool = False) -> tuple[float, float]:
        """Certified ``(lo, hi)`` floats enclosing the area."""
        if not exact and self._area_iv is not None:
            return self._area_iv
        b = self.area_ball(exact=exact, prec=128 if exact else 64)
        lo = float(b.lower())
        hi = float(b.upper())
        iv = (max(0.0, math.nextafter(lo, -math.inf)), math.nextafter(hi, math.inf))
        if not exact:
            self._area_iv = iv
        return iv

    def same_set(self, other: "SphericalPolygon") -> bool:
        """Exact equality of the closed polygons (same normals up to positive
        scale, same cyclic order)."""
        k = len(self.edges)
        if k != len(other.edges):
            return False
        for shift in range(k):
            if all(_same_direction(self.edges[i], other.edges[(i + shift) % k]) for i in range(k)):
                return True
        return False


def _parallel(a: LazyVec, b: LazyVec) -> bool:
    ca = a.approx
    cb = b.approx
    cr = (ca[1] * cb[2] - ca[2] * cb[1], ca[2] * cb[0] - ca[0] * cb[2], ca[0] * cb[1] - ca[1] * cb[0])
    if math.sqrt(cr[0] ** 2 + cr[1] ** 2 + cr[2] ** 2) > 3 * (a.err + b.err) + 1e-15:
        return False
    return all(exact_is_zero(x) for x in exact_cross(a.exact, b.exact))


def _same_direction(a: LazyVec, b: LazyVec) -> bool:
    return _parallel(a, b) and side(a, b) > 0


def lower_hemisphere(field) -> SphericalPolygon:
    """The closed lower hemisphere ``y <= 0`` (the bed) as a polygon."""
    K = field
    return SphericalPolygon([LazyVec((0.0, -1.0, 0.0), 0.0, exact=(K.zero, -K.one, K.zero))], [True])
