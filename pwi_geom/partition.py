"""Cut-and-shuffle: the partition of the hemisphere into the atoms of ``f^n``.

An atom is the set of points with one itinerary (the piece used at each
half step).  Atoms are kept in *original* coordinates as
:class:`~pwi_geom.polygon.SphericalPolygon`; each carries its word (one bit
per half step) and its accumulated rotation ``R`` (float, with a bound on
its error; exact on demand from the word).  Refining by a half step cuts
every atom by the pull-back ``R^T n`` of the action's cut.

Atoms whose certified area is below ``min_area`` can be dropped
(``prune_area``): a cell of area at least ``min_area`` lies inside one atom
of every ``f^n`` (its points share one itinerary), so no such cell is lost.

Examples
--------
>>> from pwi_geom import Protocol
>>> P = Partition(Protocol(90, 90))
>>> P.iterate(3)
>>> len(P.atoms), sorted(a.poly.area_sr for a in P.atoms) == [P.atoms[0].poly.area_sr] * 4
(4, True)
"""

from __future__ import annotations

import math

from .vocabulary import deprecated_alias, renamed
from .polygon import lower_hemisphere
from .predicates import LazyVec, float_side_of_all, side
from .validation import check_int

__all__ = ["Atom", "Partition", "ExactRotations"]

_EP = 1.0e-15      # bound on the error (Frobenius) of a float piece matrix
_ROUND = 2.0e-15   # rounding of a 3x3 product of rotations / a matvec
_CUT_ERR = 2.3e-16  # error of a float cut normal (<= 2 ulp(1))


def _mat_float(M):
    return tuple(float(M[i][j]) for i in range(3) for j in range(3))


def _mul(A, B):
    """Row-major 3x3 float product A B (tuples of 9)."""
    return (A[0] * B[0] + A[1] * B[3] + A[2] * B[6], A[0] * B[1] + A[1] * B[4] + A[2] * B[7],
            A[0] * B[2] + A[1] * B[5] + A[2] * B[8],
            A[3] * B[0] + A[4] * B[3] + A[5] * B[6], A[3] * B[1] + A[4] * B[4] + A[5] * B[7],
            A[3] * B[2] + A[4] * B[5] + A[5] * B[8],
            A[6] * B[0] + A[7] * B[3] + A[8] * B[6], A[6] * B[1] + A[7] * B[4] + A[8] * B[7],
            A[6] * B[2] + A[7] * B[5] + A[8] * B[8])


def _sparse_rows(M):
    """The rows of an exact matrix as ``("copy", k)`` (the unit row ``e_k``)
    or ``("sum", [(k, M[i][k]) for the nonzero entries])``."""
    rows = []
    for row in M:
        nz = [(k, x) for k, x in enumerate(row) if not x.is_zero()]
        if len(nz) == 1 and nz[0][1] == 1:
            rows.append(("copy", nz[0][0]))
        else:
            rows.append(("sum", nz))
    return tuple(rows)


def _sparse_matmul(K, rows, B):
    """``M B`` for ``rows = _sparse_rows(M)``: the zero entries of ``M`` are
    skipped, its unit rows copy a row of ``B``, and each entry is one
    :meth:`NumberField.dot` (one reduction); equal to :func:`pwi_geom.exact_linalg.matmul`."""
    out = []
    for kind, r in rows:
        if kind == "copy":
            out.append(B[r])
        else:
            xs = [x for _, x in r]
            out.append(tuple(K.dot(xs, [B[k][j] for k, _ in r]) for j in range(3)))
    return tuple(out)


class ExactRotations:
    """Exact accumulated rotation of a word (memoised by prefix)."""

    def __init__(self, protocol):
        self.protocol = protocol
        K = protocol.field
        I = ((K.one, K.zero, K.zero), (K.zero, K.one, K.zero), (K.zero, K.zero, K.one))
        self.identity = I
        acts = protocol.exact_actions
        self.pieces = [(a.rotation, a.flipped) if not a.identity else (I, I) for a in acts]
        self._rows = [tuple(_sparse_rows(M) for M in pair) for pair in self.pieces]
        self._memo: dict[tuple, tuple] = {(): I}

    def __call__(self, word: tuple) -> tuple:
        R = self._memo.get(word)
        if R is not None:
            return R
        # find the longest memoised prefix, then extend
        k = len(word) - 1
        while word[:k] not in self._memo:
            k -= 1
        R = self._memo[word[:k]]
        K = self.protocol.field
        for j in range(k, len(word)):
            R = _sparse_matmul(K, self._rows[j % 2][word[j]], R)
            self._memo[word[:j + 1]] = R
        return R

    def clear(self):
        self._memo = {(): self.identity}


class Atom:
    """One atom: polygon (original coordinates), word, float rotation + error."""

    __slots__ = ("word", "poly", "R", "eR")

    def __init__(self, word, poly, R, eR):
        self.word = word
        self.poly = poly
        self.R = R
        self.eR = eR

    @property
    def iterations(self) -> int:
        """Full iterations of the map in the atom's word."""
        return len(self.word) // 2

    n_iterations = deprecated_alias("iterations", "n_iterations")

    def __repr__(self):
        return f"Atom(word={''.join(map(str, self.word))}, {self.poly.n_edges} edges)"


class Partition:
    """The atoms of ``f^n`` (``n`` full iterations, or ``n + 1/2``).

    Parameters
    ----------
    protocol : Protocol
    min_area : float
        Atoms whose certified area (steradians) is below this are dropped
        after each full iteration (0 keeps everything).
    """

    def __init__(self, protocol, min_area: float = 0.0):
        if not (isinstance(min_area, (int, float)) and math.isfinite(min_area) and 0 <= min_area < 2 * math.pi):
            raise ValueError(f"min_area must be a number of steradians in [0, 2 pi), got {min_area!r}")
        self.protocol = protocol
        self.min_area = float(min_area)
        self.exact_rotations = ExactRotations(protocol)
        K = protocol.field
        I = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        self.atoms: list[Atom] = [Atom((), lower_hemisphere(K), I, 0.0)]
        self.half_steps = 0
        self.pruned_area = 0.0          # float estimate of the area dropped
        self.pruned_area_upper = 0.0    # certified upper bound of the area dropped
        self.n_pruned = 0
        acts = protocol.exact_actions
        self._cut_exact = [a.cut_normal for a in acts]
        self._cut_float = [tuple(float(x) for x in a.cut_normal) for a in acts]
        self._pieces_float = [(_mat_float(a.rotation), _mat_float(a.flipped)) for a in acts]
        self._identity = [a.identity for a in acts]

    # ------------------------------------------------------------------------
    def _pullback(self, atom: Atom, k: int) -> LazyVec:
        n = self._cut_float[k % 2]
        R = atom.R
        v = (R[0] * n[0] + R[3] * n[1] + R[6] * n[2],
             R[1] * n[0] + R[4] * n[1] + R[7] * n[2],
             R[2] * n[0] + R[5] * n[1] + R[8] * n[2])
        err = atom.eR + _CUT_ERR + _ROUND
        word = atom.word
        rot = self.exact_rotations
        ne = self._cut_exact[k % 2]

        def thunk():
            Rx = rot(word)
            return tuple(Rx[0][i] * ne[0] + Rx[1][i] * ne[1] + Rx[2][i] * ne[2] for i in range(3))

        return LazyVec(v, err, thunk=thunk)

    def half_step(self) -> None:
        """Refine by the next action (U on even half steps, W on odd ones)."""
        k = self.half_steps
        a = k % 2
        P0, P1 = self._pieces_float[a]
        out = []
        if self._identity[a]:
            for at in self.atoms:
                out.append(Atom(at.word + (0,), at.poly, at.R, at.eR))
        else:
            nx, ny, nz = self._cut_float[a]
            for at in self.atoms:
                poly = at.poly
                if len(poly.edges) >= 3:
                    # most atoms are not cut: prove it in floats from the polygon's cached
                    # vertex crosses before building the pulled-back cut (same floats and
                    # bounds as the split would use)
                    R = at.R
                    sgn = float_side_of_all((R[0] * nx + R[3] * ny + R[6] * nz, R[1] * nx + R[4] * ny + R[7] * nz,
                                             R[2] * nx + R[5] * ny + R[8] * nz), at.eR + _CUT_ERR + _ROUND,
                                            poly.vertex_crosses())
                    if sgn:
                        e = at.eR + _EP + _ROUND
                        if sgn > 0:
                            out.append(Atom(at.word + (0,), poly, _mul(P0, R), e))
                        else:
                            out.append(Atom(at.word + (1,), poly, _mul(P1, R), e))
                        continue
                m = self._pullback(at, k)
                pos, neg = poly._split(m, False)
                e = at.eR + _EP + _ROUND
                if pos is not None:
                    out.append(Atom(at.word + (0,), pos, _mul(P0, at.R), e))
                if neg is not None:
                    out.append(Atom(at.word + (1,), neg, _mul(P1, at.R), e))
        self.atoms = out
        self.half_steps += 1

    def step(self) -> None:
        """One full iteration (U then W), then prune small atoms."""
        self.half_step()
        self.half_step()
        if self.min_area > 0:
            self.prune()

    @renamed(n="iterations")
    def iterate(self, iterations: int, progress: bool = False) -> None:
        """``iterations`` full iterations."""
        n = check_int(iterations, "iterations", 0)
        it = range(n)
        if progress:
            from tqdm.auto import tqdm
            it = tqdm(it, desc="atoms", unit="iter")
        for _ in it:
            self.step()

    def prune(self) -> None:
        """Drop atoms whose certified area is below ``min_area``."""
        A = self.min_area
        keep = []
        for at in self.atoms:
            af = at.poly.area_sr
            if af < 2 * A:
                lo, hi = at.poly.area_interval()
                if hi < A:
                    self.pruned_area += af
                    self.pruned_area_upper += hi
                    self.n_pruned += 1
                    continue
            keep.append(at)
        self.atoms = keep

    # ------------------------------------------------------------------------
    def total_area_interval(self) -> tuple[float, float]:
        """Certified enclosure of the total area of the kept atoms."""
        lo = hi = 0.0
        for at in self.atoms:
            a, b = at.poly.area_interval()
            lo += a
            hi += b
        return (lo * (1 - 1e-15), hi * (1 + 1e-15))

    def exact_rotation(self, atom: Atom):
        return self.exact_rotations(atom.word)

    def locate(self, p) -> Atom | None:
        """The atom containing the point ``p`` (a ray: LazyVec or exact 3-tuple), exactly.

        A point interior to an atom's polygon is owned by it.  A point on the
        boundary of the polygons is owned by the atom whose word is the
        point's exact itinerary (its pieces decided by the map's ownership
        rule); if no 2-D atom has that word (the point lies on a dropped
        lower-dimensional piece), the result is None.
        """
        from .pwi_map import exact_action

        if not isinstance(p, LazyVec):
            K = self.protocol.field
            p = LazyVec.from_exact(tuple(K(x) for x in p))
        on_boundary = []
        for at in self.atoms:
            signs = [side(m, p) for m in at.poly.edges]
            if min(signs) < 0:
                continue
            if min(signs) > 0:
                return at
            on_boundary.append(at)
        if not on_boundary:
            return None
        v = p.exact
        word = []
        for k in range(self.half_steps):
            v = exact_action(v, self.protocol, "UW"[k % 2], piece=word)
        word = tuple(word)
        for at in on_boundary:
            if at.word == word:
                return at
        return None
