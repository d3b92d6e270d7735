"""Periodicity of a protocol, decided exactly: certified periodic, certified
non-periodic (with a witness cell), or undecided up to a period limit.

Certified periodic
------------------
A protocol is certified periodic at level ``n`` when the cell search of
level ``n`` dropped no atom and every atom of ``f^n`` is mapped onto itself
by ``f^n``: then ``f^n`` restricted to each atom is a rotation permuting the
atom's edges, of finite order, every point is periodic, the atoms tile the
hemisphere and the coverage is exactly 0, as for (90, 90).  The atoms of
``f^n`` are then the *tiles* (:class:`Tile`); ``f`` permutes them (the atom
of the word ``w`` is carried into the atom of the word shifted by one
iteration, and the shift permutes the words of the atoms, areas being kept).

Certified non-periodic
----------------------
A disc cell of period ``p`` on which ``f^p`` is a rotation ``R`` of infinite
order: every point of the disc but its centre never returns (``f^k x = x``
would give ``R^k x = x``), a set of positive area.  *Infinite order is
proven exactly*, independently of the search's own order test
(:func:`root_of_unity_order`): ``R`` has finite order ``m`` exactly when its
angle is ``2 pi k / m`` with ``k`` prime to ``m``, that is when
``2 cos(phi) = tr R - 1`` is a root of the minimal polynomial ``Psi_m`` of
``2 cos(2 pi / m)`` (``flint.fmpz_poly.cos_minpoly``).  Then
``Q(cos 2pi/m)`` is a subfield of the protocol's field, of degree
``phi(m)/2`` (1 for ``m <= 2``) dividing the field's degree ``d``; as
``phi(m) >= sqrt(m/2)``, ``m <= 8 d^2``, so the orders possible in the field
form a finite list (:meth:`NumberField.possible_rotation_orders`; for
``Q(cos 2pi/N)`` also ``m | 2N`` or ``m in {3, 4, 6}``, by the conductor).
Every ``m`` of the list is excluded, ``Psi_m(2 cos phi)`` proven nonzero by
a certified ball or by exact evaluation in the field.

Otherwise the protocol is *undecided* up to the period limit searched.

Examples
--------
>>> from pwi_geom import CellSearch, Protocol
>>> s = CellSearch(Protocol(90, 90), max_period=2); _ = s.run()
>>> certified_periodic(s)
True
>>> v = periodicity(Protocol(90, 90), 6)
>>> v.verdict, v.level, v.pointwise_period, [t.rotation_order for t in v.tiles]
('periodic', 2, 6, [3, 3, 3, 3])
>>> v = periodicity(Protocol(57, 57), 4)
>>> v.verdict, v.witness.period, v.witness.shape, v.witness_proof["orders_compared"]
('non-periodic', 3, 'disc', 19)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache

import numpy as np

__all__ = ["certified_periodic", "periodicity", "Periodicity", "Tile", "root_of_unity_order",
           "infinite_order_proof", "VERDICTS"]

#: the three verdicts of :func:`periodicity`
VERDICTS = ("periodic", "non-periodic", "undecided")


def _returns_float(at) -> bool | None:
    """Float test with a margin far above the certified error: False when the
    atom's rotation provably does not map some edge of the atom onto an edge,
    None when the float test cannot decide (then the exact test runs)."""
    R, eR = at.R, at.eR
    if eR > 1e-9:
        return None
    normals = [np.asarray(m.approx, float) / np.linalg.norm(m.approx) for m in at.poly.edges]
    errs = [m.err for m in at.poly.edges]
    if max(errs, default=0.0) > 1e-9:
        return None
    Rm = np.array(R).reshape(3, 3)
    N = np.array(normals)
    for m in normals:
        d = np.min(np.linalg.norm(N - Rm @ m, axis=1))
        if d > 1e-6:  # errors are below 1e-8: the images differ
            return False
    return None


def _returns_exact(at, R) -> bool:
    """Exact: ``R`` maps the set of edge normals of the atom onto itself
    (each image a positive multiple of an edge normal)."""
    normals = [m.exact for m in at.poly.edges]
    for m in normals:
        rm = tuple(R[i][0] * m[0] + R[i][1] * m[1] + R[i][2] * m[2] for i in range(3))
        ok = False
        for q in normals:
            cr = (rm[1] * q[2] - rm[2] * q[1], rm[2] * q[0] - rm[0] * q[2], rm[0] * q[1] - rm[1] * q[0])
            if all(c.is_zero() for c in cr) and (rm[0] * q[0] + rm[1] * q[1] + rm[2] * q[2]).sign() > 0:
                ok = True
                break
        if not ok:
            return False
    return True


def certified_periodic(search) -> bool:
    """Exact test at the search's current level ``n``: no atom was dropped and
    every atom of ``f^n`` is mapped onto itself by ``f^n`` (a rotation
    permuting its edges, hence of finite order).  Then every point is
    periodic, the atoms tile the hemisphere and the coverage is exactly 0.
    The float pre-test only rejects (with a margin 100 times the certified
    error); acceptance is always exact."""
    part = search.partition
    if part.n_pruned or not part.atoms or search.level == 0:
        return False
    for at in part.atoms:
        if len(at.poly.edges) >= 2 and _returns_float(at) is False:
            return False
    for at in part.atoms:
        R = part.exact_rotation(at)
        if len(at.poly.edges) < 2:  # the whole hemisphere: periodic only if f^n is the identity
            if not all((R[i][j] - (1 if i == j else 0)).is_zero() for i in range(3) for j in range(3)):
                return False
        elif not _returns_exact(at, R):
            return False
    return True


# -- exact orders ------------------------------------------------------------------
def _psi_vanishes(m: int, x2) -> bool:
    """Exact: ``Psi_m(x2) == 0`` (``x2 = 2 cos(phi)`` in the field).  A
    certified ball excluding zero proves it nonzero; otherwise the polynomial
    is evaluated exactly in the field (Horner) and tested for zero."""
    from flint import arb_poly, fmpz_poly

    from .field import _Precision

    psi = fmpz_poly.cos_minpoly(m)
    with _Precision(192):
        b = arb_poly([int(c) for c in psi.coeffs()])(x2.ball(192))
    if not b.contains(0):
        return False
    acc = x2.K.zero
    for c in reversed(psi.coeffs()):
        acc = acc * x2 + int(c)
    return acc.is_zero()


def root_of_unity_order(cos_value) -> tuple[int | None, int]:
    """Exact: ``(m, n)`` where ``m`` is the order of a rotation whose angle has
    the cosine ``cos_value`` (an element of a field ``K``), None for infinite
    order (the angle not a rational multiple of pi), and ``n`` is the number of
    orders compared.

    The angle is ``2 pi k/m`` with ``k`` prime to ``m`` exactly when
    ``2 cos`` is a root of ``Psi_m`` (``flint.fmpz_poly.cos_minpoly(m)``, the
    minimal polynomial of ``2 cos(2 pi/m)``).  Then ``Q(cos 2pi/m)`` is a subfield
    of ``K``, so ``m`` is in :meth:`NumberField.possible_rotation_orders` (a
    complete list: ``phi(m)/2`` divides the degree ``d``, hence ``m <= 8 d^2``
    as ``phi(m) >= sqrt(m/2)``; for ``Q(cos 2pi/N)`` also ``m | 2N`` or
    ``m in {3, 4, 6}``).  Every ``m`` of that list is tested: ``Psi_m(2 cos)``
    is proven nonzero by a certified ball or is evaluated exactly
    (:func:`_psi_vanishes`).  No tolerance decides.

    >>> from pwi_geom import RealCyclotomicField
    >>> K = RealCyclotomicField(120)
    >>> root_of_unity_order(K.cos_deg(72))[0], root_of_unity_order(K(Fraction(1, 3)))[0]
    (5, None)
    """
    orders = cos_value.K.possible_rotation_orders()
    x2 = cos_value * 2
    for m in orders:
        if _psi_vanishes(m, x2):
            return m, len(orders)
    return None, len(orders)


def _least_order(R, I, candidates):
    """The least ``m`` in ``candidates`` (ascending) with ``R^m = I`` exactly, else None."""
    from .exact_linalg import is_identity, matpow

    for m in candidates:
        if is_identity(matpow(R, m, I)):
            return m
    return None


def _divisors(n: int) -> list[int]:
    return [d for d in range(1, n + 1) if n % d == 0]


# -- the verdict ---------------------------------------------------------------------
@dataclass(eq=False)
class Tile:
    """One tile of a certified periodic protocol: an atom of ``f^n`` (``n`` the
    least certified level), mapped onto itself by ``f^n``.

    Attributes
    ----------
    word : tuple of int
        Itinerary of ``n`` iterations (piece of each half step).
    polygon : SphericalPolygon
        The tile (exact edge normals); ``n_vertices`` its vertices (1 edge:
        the whole hemisphere, 2: a lune).
    area_interval_sr : (float, float)
        Certified enclosure of the area (steradians).
    area_turns : Fraction or None
        The area as a multiple of pi when every interior angle is a rational
        multiple of pi (decided exactly), else None.
    rotation_order : int
        Order of the rotation ``f^n`` on the tile.
    orbit : int
        Label of the orbit of the tile under ``f`` (the tiles of one orbit are congruent).
    orbit_length : int
        Number of tiles in its orbit: the least ``l`` with ``f^l`` mapping the tile onto itself.
    return_order : int
        Order of the rotation ``f^l`` on the tile.
    period : int
        Least period of every point of the tile but a null set: ``l * return_order``.
    """

    word: tuple
    polygon: object
    area_interval_sr: tuple
    area_turns: Fraction | None
    rotation_order: int
    orbit: int
    orbit_length: int
    return_order: int
    period: int
    center_float: np.ndarray = field(repr=False, default=None)

    @property
    def area_sr(self) -> float:
        """Area (steradians): the midpoint of :attr:`area_interval_sr`."""
        return 0.5 * (self.area_interval_sr[0] + self.area_interval_sr[1])

    @property
    def n_vertices(self) -> int:
        return self.polygon.n_edges

    @property
    def shape(self) -> str:
        k = self.n_vertices
        return "hemisphere" if k == 1 else "lune" if k == 2 else f"{k}-gon"

    def sympy_area(self):
        """The area in closed form (sympy): ``area_turns * pi`` when known, else
        ``2 pi`` minus the sum of the exterior angles (``acos`` of field elements)."""
        import sympy

        if self.area_turns is not None:
            return sympy.Rational(self.area_turns.numerator, self.area_turns.denominator) * sympy.pi
        from .predicates import exact_dot

        E = [e.exact for e in self.polygon.edges]
        tot = 0
        for i in range(len(E)):
            a, b = E[i], E[(i + 1) % len(E)]
            tot += sympy.acos(exact_dot(a, b).to_sympy()
                              / sympy.sqrt(exact_dot(a, a).to_sympy() * exact_dot(b, b).to_sympy()))
        return 2 * sympy.pi - tot

    def to_dict(self) -> dict:
        lo, hi = self.area_interval_sr
        return {"word": "".join(map(str, self.word)), "orbit": self.orbit, "shape": self.shape,
                "n_vertices": self.n_vertices, "area_sr": 0.5 * (lo + hi), "area_interval_sr": [lo, hi],
                "area": None if self.area_turns is None else _pi_text(self.area_turns),
                "rotation_order": self.rotation_order, "orbit_length": self.orbit_length,
                "return_order": self.return_order, "period": self.period,
                "center": None if self.center_float is None else [float(x) for x in self.center_float]}


def _pi_text(q: Fraction) -> str:
    if q == 0:
        return "0"
    num = "" if q.numerator == 1 else f"{q.numerator}*"
    return f"{num}pi" if q.denominator == 1 else f"{num}pi/{q.denominator}"


@dataclass(eq=False)
class Periodicity:
    """The verdict of :func:`periodicity`.

    Attributes
    ----------
    verdict : {"periodic", "non-periodic", "undecided"}
    level : int
        Periodic: the least certified level ``n`` (0 otherwise).
    searched : int
        Levels searched (the period limit reached).
    tiles : list of Tile or None
        Periodic: the atoms of ``f^n`` (when asked for).
    pointwise_period : int or None
        Periodic (with tiles): the order of ``f`` on the tiling, the lcm of the
        tiles' periods: the least ``N`` with ``f^N`` the identity (but on a null set).
    witness : Cell or None
        Non-periodic: a disc cell on which ``f^p`` is a rotation of infinite order.
    witness_proof : dict or None
        Why the witness's rotation has infinite order (the minimal polynomial of
        ``2 cos`` of its angle and the reason it is no ``Psi_m``).
    """

    verdict: str
    level: int
    searched: int
    tiles: list | None = None
    pointwise_period: int | None = None
    witness: object = None
    witness_proof: dict | None = None

    @property
    def periodic(self) -> bool:
        return self.verdict == "periodic"

    def to_dict(self, tiles: bool = True) -> dict:
        out = {"verdict": self.verdict, "periodic": self.periodic, "periodic_period": self.level,
               "searched_period": self.searched, "pointwise_period": self.pointwise_period}
        if self.tiles is not None:
            out["n_tiles"] = len(self.tiles)
            out["n_tile_orbits"] = len({t.orbit for t in self.tiles})
            if tiles:
                out["tiles"] = [t.to_dict() for t in self.tiles]
        if self.witness is not None:
            w = self.witness.to_dict()
            out["witness"] = {"period": w["period"], "word": w["word"], "shape": w["shape"],
                              "center": w["center"], "radius_deg": w["radius_deg"],
                              "rotation_deg": w["rotation_deg"], "area_interval_sr": w["area_interval_sr"],
                              **(self.witness_proof or {})}
        return out


def infinite_order_proof(cell) -> dict | None:
    """For a disc cell with an irrational rotation: the exact proof that the
    rotation of ``f^p`` has infinite order (a dict), or None when it has a
    finite order after all (cannot happen for a cell of the search)."""
    m, n = root_of_unity_order(cell.rotation_cos)
    if m is not None:
        return None
    K = cell.rotation_cos.K
    return {"infinite_order": f"2 cos(phi) is a root of no Psi_m for the {n} orders m possible in the "
                              f"field of degree {K.degree} (each excluded by a certified ball or exactly)",
            "orders_compared": n}


def periodicity(search, max_period: int | None = None, *, min_area: float = 0.0, stop: bool = True,
                tiles: bool = True) -> Periodicity:
    """Decide exactly whether a protocol is periodic, running a cell search
    level by level.

    Parameters
    ----------
    search : CellSearch or Protocol
        A search (possibly already run to some level; it is continued), or a
        protocol (a new search with ``min_area``; a search that drops atoms
        can never certify periodicity, only non-periodicity).
    max_period : int, optional
        Last level searched (default: the search's ``max_period``).
    stop : bool
        Stop at the first verdict (the search is then at that level); False
        runs to ``max_period`` anyway (all cells of the search) and keeps the
        least periodic level and the first witness.
    tiles : bool
        Periodic: describe the tiles (atoms of ``f^n``) and the pointwise period.

    Returns
    -------
    Periodicity
        ``"periodic"`` at the least level ``n <= max_period`` at which
        :func:`certified_periodic` holds (:attr:`CellSearch.periodic_level`);
        ``"non-periodic"`` with a disc cell of infinite-order rotation
        (:func:`infinite_order_proof`); else ``"undecided"``.
    """
    from .cells import CellSearch

    if not isinstance(search, CellSearch):
        search = CellSearch(search, max_period=max_period or 12, min_area=min_area)
    top = search.max_period if max_period is None else max_period
    if isinstance(top, bool) or not isinstance(top, (int, np.integer)) or not 1 <= top <= 100000:
        raise ValueError(f"max_period must be an integer in [1, 100000], got {max_period!r}")
    witness = proof = None

    def find_witness(cells):
        for c in cells:
            if c.shape == "disc" and c.rotation_order is None:
                pr = infinite_order_proof(c)
                if pr is not None:
                    return c, pr
        return None, None

    witness, proof = find_witness(search.cells)  # an already-run search: its cells first
    while search.level < top and not (stop and (search.periodic_level or witness is not None)):
        new = search.run_level()
        if witness is None:
            witness, proof = find_witness(new)
    level = search.periodic_level
    if level and witness is not None:  # pragma: no cover - a contradiction: every point periodic
        raise ArithmeticError(f"{search.protocol!r}: certified periodic at level {level} and a cell of "
                              f"infinite order (period {witness.period}): a bug")
    tile_list = pointwise = None
    if level and tiles:
        part = search.partition
        if search.level != level:  # the search went on: the atoms of f^n again (few: they tile)
            from .partition import Partition

            part = Partition(search.protocol)
            part.iterate(level)
        tile_list, pointwise = _tiles(part, level)
    verdict = "periodic" if level else "non-periodic" if witness is not None else "undecided"
    return Periodicity(verdict, level, search.level, tile_list, pointwise, witness, proof)


def _tiles(part, n):
    """The tiles of a partition certified periodic at level ``n``, and the pointwise period."""
    rot = part.exact_rotations
    I = rot.identity
    orbit_of: dict[tuple, int] = {}
    out = []
    for at in part.atoms:
        w = at.word
        ell = n
        for q in _divisors(n):  # least shift (whole iterations) fixing the word
            if w[2 * q:] + w[:2 * q] == w:
                ell = q
                break
        key = min(w[2 * i:] + w[:2 * i] for i in range(n))
        orbit = orbit_of.setdefault(key, len(orbit_of))
        R = part.exact_rotation(at)
        k = at.poly.n_edges
        cands = _divisors(k) if k >= 3 else [1, 2]
        o = _least_order(R, I, cands)
        if o is None:  # pragma: no cover - a certified tile's rotation permutes its edges
            raise ArithmeticError(f"tile {w} of a certified periodic protocol has no finite order")
        Q = rot(w[:2 * ell])
        r = _least_order(Q, I, _divisors((n // ell) * o))
        area = at.poly.area_interval(exact=True)
        turns = _area_turns(at.poly) if k >= 2 else Fraction(2)
        c = None
        if k >= 3:
            c = np.sum(np.asarray(at.poly.vertices_float(), float), axis=0)
            c = c / np.linalg.norm(c)
        out.append(Tile(w, at.poly, area, turns, o, orbit, ell, r, ell * r, c))
    order = math.lcm(*(t.period for t in out)) if out else None
    return out, order


def _area_turns(poly) -> Fraction | None:
    """The area of a convex polygon as a multiple of pi when every interior
    angle is a rational multiple of pi (exact), else None.  The interior angle
    ``a`` at a vertex is ``pi`` minus the angle between the two edge normals;
    ``cos 2a = 2 cos^2 a - 1`` lies in the field, and ``2a`` is a rational
    multiple of ``2 pi`` exactly when it is a root-of-unity angle
    (:func:`root_of_unity_order`); the float value then pins the numerator."""
    from .predicates import exact_dot

    E = [e.exact for e in poly.edges]
    k = len(E)
    total = Fraction(0)
    for i in range(k):
        a, b = E[i], E[(i + 1) % k]
        d, na, nb = exact_dot(a, b), exact_dot(a, a), exact_dot(b, b)
        cos2 = d * d / (na * nb)  # cos^2 of the angle between the normals
        c2 = cos2 * 2 - 1          # cos of twice that angle
        m, _ = root_of_unity_order(c2)
        if m is None:
            return None
        ext = math.acos(max(-1.0, min(1.0, float(d) / math.sqrt(float(na) * float(nb)))))  # in [0, pi]
        j = round(2 * ext / (2 * math.pi) * m)  # 2 ext = 2 pi j / m, j in [0, m]
        if abs(2 * ext - 2 * math.pi * j / m) > 1e-6:  # pragma: no cover - the exact test said rational
            return None
        total += Fraction(j, 2 * m) * 2  # ext / pi = j / m
    # area = 2 pi - sum of exterior angles
    return Fraction(2) - total
