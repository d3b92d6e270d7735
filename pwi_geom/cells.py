"""Periodic cells of the piecewise isometry, found exactly.

Method
------
A cell ``C`` of period ``p`` has one itinerary ``w^inf`` with ``w`` a
primitive word of ``p`` iterations, so it lies in the atom ``A_w`` of
``f^p``, on which ``f^p`` is one rotation ``R``.  Its centre is the fixed
point ``c`` of ``R`` in the lower hemisphere, and ``c`` lies in the interior
of ``A_w``.  Conversely, if the fixed point of ``R_w`` is interior to
``A_w``, the set of points with itinerary ``w^inf`` is
``K = intersection of R^j(A_w)`` over ``j >= 0``:

* ``R`` of infinite order (angle an irrational multiple of pi): ``K`` is the
  disc about ``c`` of radius ``dist(c, boundary of A_w)``: ``sin^2 r`` is the
  minimum over the edges ``m`` of ``A_w`` of ``(m.c)^2 / (c.c)``, an element
  of the field, so ``r = asin(sqrt(X))`` exactly;
* ``R`` of finite order ``m``: ``K`` is the polygon ``cap_{j<m} R^j(A_w)``.

The partition is refined level by level up to ``max_period``; atoms of
certified area below ``min_area`` are dropped (they cannot hold a cell of
that area).  Hence the result is **complete for every cell of period
<= max_period and area >= min_area**; cells smaller than ``min_area`` that
happen to be found are reported too but are not claimed complete.  Every
combinatorial decision (containment of ``c``, finite order, which edge is
nearest) is exact or float-with-proof; the areas are certified intervals.

The ``p`` cells of an orbit have the cyclic shifts of one word: the first
one found at a level is computed from its atom as above, the others are its
images under ``f^s`` (:meth:`CellSearch._shifted_cell`), which gives the
same exact centres, rotations, radii and areas without forming their words'
rotations.

Examples
--------
>>> from pwi_geom import Protocol
>>> cs = find_cells(Protocol(90, 90), max_period=3)
>>> [(c.period, c.shape, c.rotation_order) for c in cs]
[(2, 'polygon', 3), (2, 'polygon', 3), (2, 'polygon', 3), (2, 'polygon', 3)]
>>> import math; all(abs(c.area_sr - math.pi / 2) < 1e-12 for c in cs)
True
"""

from __future__ import annotations

import math
from functools import lru_cache
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from flint import arb

from .field import _Precision
from .exact_linalg import is_identity, matmul, matpow
from .partition import Partition
from .polygon import SphericalPolygon
from .predicates import LazyVec, exact_dot, exact_sign
from .vocabulary import deprecated_alias, renamed
from .validation import check_int, check_min_area

__all__ = ["Cell", "CellSearch", "find_cells", "coverage_upper"]


@dataclass(eq=False, repr=False)
class Cell:
    """A periodic cell.

    Attributes
    ----------
    period : int
        Least ``p`` with ``f^p(C) = C``.
    orbit : int
        Label shared by the cells of one orbit (``0, 1, ...``).
    word : tuple of int
        Itinerary over one period (piece of each half step).
    center : tuple of FieldElement
        Exact periodic point (a ray; any positive multiple).
    center_float : ndarray (3,)
        Unit vector of the periodic point.
    rotation_cos : FieldElement
        Exact ``cos`` of the rotation angle of ``f^p`` about the centre.
    rotation_deg : float
        Rotation angle (degrees, in ``(-180, 180]``, right-handed about the
        centre as an outward vector).
    rotation_fraction : Fraction or None
        Angle as a fraction of a full turn when it is a rational multiple of
        pi (finite order), else None.
    rotation_order : int or None
        Order of ``f^p`` on the cell (None for irrational rotations).
    shape : str
        ``"disc"`` or ``"polygon"``.
    radius_sin2 : FieldElement or None
        Discs: ``sin^2`` of the angular radius (exact; computed on first use
        from ``radius_sin2_ratio``).
    radius_sin2_ratio : (FieldElement, FieldElement) or None
        Discs: numerator and denominator of ``sin^2 r``.
    radius_rad : float or None
        Discs: angular radius in radians.
    polygon : SphericalPolygon or None
        Polygons: the cell (exact normals).
    area_interval_sr : (float, float)
        Certified enclosure of the area (steradians).
    """

    period: int
    orbit: int
    word: tuple
    center: tuple
    center_float: np.ndarray
    rotation_cos: object
    rotation_deg: float
    rotation_fraction: Fraction | None
    rotation_order: int | None
    shape: str
    radius_sin2_ratio: object = None
    radius_rad: float | None = None
    polygon: SphericalPolygon | None = None
    area_interval_sr: tuple = (0.0, 0.0)
    radius_interval: tuple | None = None
    _sin_sign: int = field(default=1, repr=False)

    def __repr__(self):
        """Period, shape, size and centre as floats; the exact forms are one
        call away (:meth:`to_sympy`, ``center``)."""
        r = "" if self.radius_deg is None else f", radius_deg={self.radius_deg:.6g}"
        c = ", ".join(f"{v:+.5f}" for v in self.center_float)
        return (f"Cell(period={self.period}, orbit={self.orbit}, {self.shape}{r}, area_sr={self.area_sr:.6g}, "
                f"rotation_deg={self.rotation_deg:.6g}, center=({c}))")

    @property
    def radius_sin2(self):
        if self.radius_sin2_ratio is None:
            return None
        num, den = self.radius_sin2_ratio
        return num / den

    area_float = deprecated_alias("area_sr", "area_float")
    area_interval = deprecated_alias("area_interval_sr", "area_interval")
    radius_float = deprecated_alias("radius_rad", "radius_float")

    @property
    def radius_deg(self) -> float | None:
        """Angular radius of a disc cell (degrees); ``None`` for a polygon."""
        return None if self.radius_rad is None else math.degrees(self.radius_rad)

    @property
    def area_sr(self) -> float:
        """Area (steradians): the midpoint of the certified :attr:`area_interval_sr`."""
        lo, hi = self.area_interval_sr
        return 0.5 * (lo + hi)

    @property
    def member(self) -> None:
        """Cells are not ordered along their orbit (see :class:`pwi_geom.Region`)."""
        return None

    def vertices_float(self) -> np.ndarray:
        """Polygon vertices (unit vectors), empty for discs."""
        if self.polygon is None:
            return np.zeros((0, 3))
        return np.array(self.polygon.vertices_float())

    def contains(self, points, *, validate: bool = True) -> np.ndarray:
        """Vectorised float membership test for points ``(n, 3)`` of the ball
        (only their direction matters): interior of the cell, for sampling and
        tracer bookkeeping.  ``validate=False`` skips the shape/finiteness check."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if validate:
            if pts.ndim != 2 or pts.shape[-1] != 3:
                raise ValueError(f"points must have shape (n, 3), got {np.shape(points)}")
            if not np.all(np.isfinite(pts)):
                raise ValueError("points must be finite (found NaN or infinity)")
        nrm = np.linalg.norm(pts, axis=1)
        u = pts / np.where(nrm > 0, nrm, 1)[:, None]
        if self.shape == "disc":
            return u @ self.center_float > math.cos(self.radius_rad)
        N = np.array([e.approx for e in self.polygon.edges])
        return np.all(u @ N.T > 0, axis=1)

    @renamed(n="points")
    def boundary_float(self, points: int = 256) -> np.ndarray:
        """Points on the boundary (unit vectors), for plotting."""
        if self.shape == "disc":
            c = self.center_float
            a = np.cross(c, [0.0, 1.0, 0.0] if abs(c[1]) < 0.9 else [1.0, 0.0, 0.0])
            a /= np.linalg.norm(a)
            b = np.cross(c, a)
            t = np.linspace(0, 2 * np.pi, points)
            r = self.radius_rad
            return (np.cos(r) * c[None, :] + np.sin(r) * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b))
        return self.polygon.boundary_float(points)

    # -- symbolic ------------------------------------------------------------------
    def sympy_center(self):
        """Periodic point as a sympy unit vector (Matrix)."""
        import sympy

        v = sympy.Matrix([x.to_sympy() for x in self.center])
        return v / sympy.sqrt(sum(x ** 2 for x in v))

    def sympy_rotation_angle(self):
        """Rotation angle of ``f^p`` about the centre (sympy)."""
        import sympy

        if self.rotation_fraction is not None:
            return 2 * sympy.pi * sympy.Rational(self.rotation_fraction.numerator,
                                                 self.rotation_fraction.denominator)
        return self._sin_sign * sympy.acos(self.rotation_cos.to_sympy())

    def sympy_area(self):
        """Area (steradians) in closed form (sympy)."""
        import sympy

        if self.shape == "disc":
            num, den = self.radius_sin2_ratio
            X = num.to_sympy() / den.to_sympy()
            return 2 * sympy.pi * (1 - sympy.sqrt(1 - X))
        E = [e.exact for e in self.polygon.edges]
        k = len(E)
        tot = 0
        for i in range(k):
            a, b = E[i], E[(i + 1) % k]
            d = exact_dot(a, b).to_sympy()
            na = exact_dot(a, a).to_sympy()
            nb = exact_dot(b, b).to_sympy()
            tot += sympy.acos(d / sympy.sqrt(na * nb))
        return sympy.simplify(2 * sympy.pi - tot)

    def sympy_radius(self):
        import sympy

        if self.shape != "disc":
            return None
        num, den = self.radius_sin2_ratio
        return sympy.asin(sympy.sqrt(num.to_sympy() / den.to_sympy()))

    def to_sympy(self) -> dict:
        """Closed forms (sympy) of the periodic point, rotation angle, radius
        (discs) and area; see :meth:`FieldElement.to_sympy` for the form."""
        return {"center": self.sympy_center(), "rotation_angle": self.sympy_rotation_angle(),
                "radius_rad": self.sympy_radius(), "area_sr": self.sympy_area()}

    def to_dict(self) -> dict:
        """JSON-friendly description."""
        lo, hi = self.area_interval_sr
        return {
            "period": self.period,
            "orbit": self.orbit,
            "word": "".join(map(str, self.word)),
            "center": [float(x) for x in self.center_float],
            "shape": self.shape,
            "radius_deg": self.radius_deg,
            "area_sr": self.area_sr,
            "area_interval_sr": [lo, hi],
            "rotation_deg": self.rotation_deg,
            "rotation_order": self.rotation_order,
            "rotation_turns": (None if self.rotation_fraction is None else
                               f"{self.rotation_fraction.numerator}/{self.rotation_fraction.denominator}"),
            "n_vertices": None if self.polygon is None else self.polygon.n_edges,
        }


def _possible_orders(N, degree):
    """Orders ``m`` a rotation with cosine in ``Q(cos 2pi/N)`` can have (see
    :meth:`pwi_geom.field.RealCyclotomicField.possible_rotation_orders`)."""
    from .field import _cyclotomic_orders

    return _cyclotomic_orders(N, degree)


def rotation_axis(R):
    """Exact axis of a rotation matrix (rows of field elements).

    Returns ``(kind, v)``: ``("identity", None)``; ``("halfturn", v)`` with
    ``v`` a nonzero column of ``R + I = 2 a a^T``; or ``("generic", w)`` with
    ``w = 2 sin(phi) a`` the skew part, for the rotation by ``phi`` about ``a``.
    """
    w = (R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1])
    if not all(x.is_zero() for x in w):
        return "generic", w
    if is_identity(R):
        return "identity", None
    cols = [tuple(R[i][j] + (1 if i == j else 0) for i in range(3)) for j in range(3)]
    return "halfturn", next(col for col in cols if not all(x.is_zero() for x in col))


@lru_cache(maxsize=None)
def _proper_divisors(p):
    return tuple(q for q in range(1, p) if p % q == 0)


def _primitive_period(word):
    """Least number of iterations q such that the word is (w[:2q])^(p/q).

    >>> _primitive_period((0, 1) * 6), _primitive_period((0, 1, 1, 0) * 3), _primitive_period((0, 1, 1, 0))
    (1, 2, 2)
    """
    p = len(word) // 2
    for q in _proper_divisors(p):
        if word == word[:2 * q] * (p // q):
            return q
    return p


def _canonical_rotation(word):
    p = len(word) // 2
    return min(word[2 * i:] + word[:2 * i] for i in range(p))



class CellSearch:
    """Level-by-level cell search (see module docstring).

    Parameters
    ----------
    protocol : Protocol
    max_period : int
        Find cells of period ``1 .. max_period``.
    min_area : float
        Completeness threshold in steradians (atoms below it are dropped).
    """

    #: carry the first cell of an orbit to the orbit's other cells (:meth:`_shifted_cell`)
    #: instead of computing each from its atom (False: the direct computation, for tests)
    _carry_orbits = True

    def __init__(self, protocol, max_period: int = 10, min_area: float = 0.0):
        from .protocol import check_protocol

        check_protocol(protocol)
        max_period = check_int(max_period, "max_period", 1, 100000)
        min_area = check_min_area(min_area)
        self.protocol = protocol
        self.max_period = int(max_period)
        self.min_area = float(min_area)
        self.partition = Partition(protocol, min_area=self.min_area)
        self.cells: list[Cell] = []
        self._orbits: dict[tuple, int] = {}
        self.level = 0
        self._orders = protocol.field.possible_rotation_orders()
        self.candidates_exact = 0
        #: cells carried from the first cell of their orbit (:meth:`_shifted_cell`)
        self.cells_shifted = 0
        #: coverage convergence: (period, cells so far, certified coverage upper bound)
        self.history: list[tuple[int, int, float]] = []
        #: the least level n searched at which the protocol is certified periodic
        #: (:func:`pwi_geom.certified_periodic`), 0 until then
        self.periodic_level = 0

    def run(self, progress: bool = False) -> list[Cell]:
        it = range(self.level + 1, self.max_period + 1)
        if progress:
            from tqdm.auto import tqdm
            it = tqdm(it, desc="cells", unit="period")
        for p in it:
            self.run_level()
            if progress:
                it.set_postfix(atoms=len(self.partition.atoms), cells=len(self.cells))
        return self.cells

    def run_level(self) -> list[Cell]:
        """Search one more level: refine the partition to the atoms of
        ``f^(level + 1)`` and find the cells of that period; returns them.
        (The level may exceed ``max_period``, which only bounds :meth:`run`.)"""
        p = self.level + 1
        k = len(self.cells)
        self.partition.step()
        self.level = p
        self._scan_level(p)
        self.history.append((p, len(self.cells), coverage_upper(self.cells)))
        if not self.periodic_level:
            from .periodic import certified_periodic

            if certified_periodic(self):
                self.periodic_level = p
        return self.cells[k:]

    def periodicity(self, max_period: int | None = None, *, stop: bool = True, tiles: bool = True):
        """The exact periodicity verdict, running the search level by level up
        to ``max_period`` (default :attr:`max_period`): see
        :func:`pwi_geom.periodicity`."""
        from .periodic import periodicity

        return periodicity(self, max_period, stop=stop, tiles=tiles)

    def sorted_cells(self, *, above_min_area: bool = False) -> list[Cell]:
        """The cells found so far, sorted by period, orbit and word.

        ``above_min_area``: only those whose certified area upper bound is
        ``>= min_area``, the list the search certifies complete (a smaller
        cell may be found too, but others of its size may be missing).
        """
        cells = sorted(self.cells, key=lambda c: (c.period, c.orbit, c.word))
        if above_min_area:
            cells = [c for c in cells if c.area_interval_sr[1] >= self.min_area]
        return cells

    # ---------------------------------------------------------------------------
    def _scan_level(self, p):
        first = {}  # orbit key -> the first cell found of that orbit at this level
        for at in self.partition.atoms:
            if _primitive_period(at.word) != p:
                continue
            if self._float_excludes(at):
                continue
            key = _canonical_rotation(at.word)
            rep = first.get(key)
            if rep is not None and rep.rotation_order != 1 and self._carry_orbits:
                cell = self._shifted_cell(rep, at.word)
            else:
                cell = self._exact_cell(at, p)
            if cell is not None:
                self.cells.append(cell)
                first.setdefault(key, cell)

    def _shifted_cell(self, rep, word):
        """The cell of ``word``, a cyclic shift of ``rep.word`` by ``s``
        iterations: the image of ``rep`` under ``f^s``, on which ``f^s`` is the
        exact rotation ``B`` of the word's first ``s`` iterations.

        The points of ``rep`` have the itinerary ``rep.word^inf``; ``f^s`` maps
        them isometrically onto the points of itinerary ``word^inf`` (each
        point of itinerary ``word^inf`` is ``f^s`` of its ``f^(p-s)``, whose
        itinerary is ``rep.word^inf``), so the cell of ``word`` is ``B(rep)``:
        the same rotation angle about the centre ``B c`` (``B`` conjugates
        ``f^p``, and the skew part of ``B R B^T`` is ``B`` times that of
        ``R``: the same exact centre as the fixed-point computation), the same
        radius and area, the polygon's normals carried by ``B``.  Its centre
        is interior to the atom of ``word`` (``B`` is an isometry near the
        interior point ``c``).  ``B`` is the memoised rotation of a prefix of
        ``rep.word``; the search finds the orbit's other cells this way
        without forming their rotations (cells with ``f^p`` the identity,
        whose centre is chosen in the atom, are computed directly).
        """
        self.cells_shifted += 1
        K = self.protocol.field
        p = len(word) // 2
        s = next(j for j in range(p) if rep.word[2 * j:] + rep.word[:2 * j] == word)
        B = self.partition.exact_rotations(rep.word[:2 * s])
        c = tuple(K.dot(B[i], rep.center) for i in range(3))
        cv = LazyVec.from_exact(c)
        polygon = None
        if rep.polygon is not None:
            polygon = SphericalPolygon([LazyVec.from_exact(tuple(K.dot(B[i], e.exact) for i in range(3)))
                                        for e in rep.polygon.edges], [False] * rep.polygon.n_edges)
        return Cell(period=rep.period, orbit=rep.orbit, word=word, center=c, center_float=np.array(cv.approx),
                    rotation_cos=rep.rotation_cos, rotation_deg=rep.rotation_deg,
                    rotation_fraction=rep.rotation_fraction, rotation_order=rep.rotation_order, shape=rep.shape,
                    radius_sin2_ratio=rep.radius_sin2_ratio, radius_rad=rep.radius_rad, polygon=polygon,
                    area_interval_sr=rep.area_interval_sr, radius_interval=rep.radius_interval,
                    _sin_sign=rep._sin_sign)

    def _float_excludes(self, at) -> bool:
        """True when a float computation with an error bound proves that the
        fixed point of the atom's rotation is not interior to the atom."""
        R = at.R
        w = (R[7] - R[5], R[2] - R[6], R[3] - R[1])
        nw = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
        ew = 2 * math.sqrt(2) * (at.eR + 1e-15)
        if nw < 1e-6 or nw <= 4 * ew:
            return False
        ea = 2 * ew / (nw - ew) + 1e-15
        c = (w[0] / nw, w[1] / nw, w[2] / nw)
        if abs(c[1]) <= ea:
            return False
        if c[1] > 0:
            c = (-c[0], -c[1], -c[2])
        for m in at.poly.edges:
            d = m.approx[0] * c[0] + m.approx[1] * c[1] + m.approx[2] * c[2]
            if d < -(m.err + ea + 1e-15):
                return True
        return False

    def _exact_cell(self, at, p):
        self.candidates_exact += 1
        K = self.protocol.field
        R = self.partition.exact_rotation(at)
        I = self.partition.exact_rotations.identity
        kind, c = rotation_axis(R)
        w = (R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1])
        identity = kind == "identity"
        if identity:
            # f^p is the identity on the atom: any interior point serves as centre
            E = [m.exact for m in at.poly.edges]
            if len(E) == 1:      # the whole hemisphere
                c = (K.zero, -K.one, K.zero)
            elif len(E) == 2:    # a lune: the sum of the inward normals is interior
                c = tuple(E[0][i] + E[1][i] for i in range(3))
            else:                # a polygon in an open hemisphere: sum of its vertices
                c = tuple(sum((v[i] for v in at.poly.vertices_exact()), K.zero) for i in range(3))
        sy = exact_sign(c[1])
        if sy == 0:
            return None  # fixed points on the rim: never interior to an atom
        sin_sign = 1
        if sy > 0:
            c = tuple(-x for x in c)
            sin_sign = -1
        cv = LazyVec.from_exact(c)
        if not at.poly.contains_strictly(cv):
            return None
        # -- rotation ---------------------------------------------------------
        cosphi = (R[0][0] + R[1][1] + R[2][2] - 1) / 2
        if identity:
            order, frac, sin_sign = 1, Fraction(0), 1
        elif all(x.is_zero() for x in w):
            order, frac = 2, Fraction(1, 2)
        else:
            order, frac = self._finite_order(R, I, cosphi, sin_sign, w)
        if identity or all(x.is_zero() for x in w):
            phi = 0.0 if identity else math.pi
        else:
            s = math.sqrt(float(exact_dot(w, w))) / 2
            phi = math.atan2(sin_sign * s, float(cosphi))
        # -- shape --------------------------------------------------------------
        if order is None:
            # sin^2 r = min over edges of (m.c)^2 / ((m.m)(c.c)); compared exactly
            # by cross-multiplication (no field division)
            vals = [(exact_dot(m.exact, c) ** 2, exact_dot(m.exact, m.exact)) for m in at.poly.edges]
            best_n, best_d = vals[0]
            for vn, vd in vals[1:]:
                if exact_sign(vn * best_d - best_n * vd) < 0:
                    best_n, best_d = vn, vd
            best = best_n
            den = exact_dot(c, c) * best_d
            X = (best, den)  # sin^2 r = best / den; the division is done on demand
            with _Precision(128):
                xb = best.accurate_ball(100) / den.accurate_ball(100)
                rb = xb.sqrt().asin()
                ab = 2 * arb.pi() * (1 - (1 - xb).sqrt())
            r = float(rb.mid())
            area = (max(0.0, math.nextafter(float(ab.lower()), -math.inf)),
                    math.nextafter(float(ab.upper()), math.inf))
            rad_iv = (math.nextafter(float(rb.lower()), -math.inf), math.nextafter(float(rb.upper()), math.inf))
            shape, polygon, X_, r_ = "disc", None, X, r
        else:
            polygon = at.poly
            if order > 1:
                Rj = I
                normals = [m.exact for m in at.poly.edges]
                for _ in range(order - 1):
                    Rj = matmul(R, Rj)
                    for m in normals:
                        mj = tuple(Rj[i][0] * m[0] + Rj[i][1] * m[1] + Rj[i][2] * m[2] for i in range(3))
                        polygon = polygon.intersect(LazyVec.from_exact(mj), closed=False)
                        if polygon is None:  # cannot happen: c is interior to all
                            raise ArithmeticError("empty polygon cell around an interior fixed point")
            polygon = SphericalPolygon([LazyVec.from_exact(e.exact) for e in polygon.edges],
                                       [False] * polygon.n_edges)
            area = polygon.area_interval(exact=True)
            shape, X_, r_, rad_iv = "polygon", None, None, None
        key = _canonical_rotation(at.word)
        orbit = self._orbits.setdefault(key, len(self._orbits))
        return Cell(period=p, orbit=orbit, word=at.word, center=c,
                    center_float=np.array(cv.approx), rotation_cos=cosphi,
                    rotation_deg=math.degrees(phi), rotation_fraction=frac, rotation_order=order,
                    shape=shape, radius_sin2_ratio=X_, radius_rad=r_, polygon=polygon,
                    area_interval_sr=area, radius_interval=rad_iv, _sin_sign=sin_sign)

    def _finite_order(self, R, I, cosphi, sin_sign, w):
        """Exact decision: the least m with R^m = I among the orders possible
        in this field, or (None, None) for an irrational rotation."""
        cb = float(cosphi)
        s = math.sqrt(max(0.0, float(exact_dot(w, w)))) / 2
        phi = math.atan2(s, cb)  # in [0, pi]
        t = phi / (2 * math.pi)
        for m in self._orders:
            if m == 1:
                continue
            x = m * t
            if abs(x - round(x)) > 1e-9 * m + 1e-12:
                continue  # float proves cos(m phi) != 1 (phi error < 1e-13)
            if is_identity(matpow(R, m, I)):
                k = round(x) % m
                frac = Fraction(k, m) * sin_sign
                return m, frac
        return None, None


def find_cells(protocol, max_period: int = 10, min_area: float = 0.0, progress: bool = False) -> list[Cell]:
    """All periodic cells of period ``<= max_period`` (complete for area
    ``>= min_area`` steradians), sorted by period then orbit.

    See :mod:`pwi_geom.cells` for the method and guarantees.
    """
    search = CellSearch(protocol, max_period=max_period, min_area=min_area)
    search.run(progress=progress)
    return search.sorted_cells()


def coverage_upper(cells, total: float = 2 * math.pi) -> float:
    """Certified upper bound on the coverage ``1 - (area of all cells)/2 pi``
    from a subset of the cells (their certified lower area bounds), in
    ``[0, 1]`` (the coverage is a share: with no cell the bound is exactly 1)."""
    lo = sum(c.area_interval_sr[0] for c in cells)
    return min(1.0, max(0.0, math.nextafter(1 - lo * (1 - 1e-15) / total, math.inf)))
