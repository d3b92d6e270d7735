"""The sampled coverage Phi of the field's backward pixel method.

The literature measures mixing of the biaxial tumbler by sampling: the
bottom view of the bed is divided into Lambert equal-area pixels, each pixel
centre is iterated *backward*, and a pixel counts as covered when its backward
orbit comes within ``eps`` (angular distance) of the free surface ``y = 0``
after some half iteration within ``iterations`` iterations.  The free surface
is where every action's cut lands (the image of the cut under the bulk
rotation is the great circle ``y = 0``), so the covered pixels are those
within about ``eps`` of the first images of the cuts, i.e. of the exceptional
set.  ``Phi`` is the covered share of the pixels in the disc.

This is a resolution-dependent estimate (it depends on ``eps``, the number
of iterations and of pixels).  The exact counterpart is the certified bound
:func:`pwi_geom.coverage_upper` from the periodic cells.
:func:`sampled_coverage` is ``Phi`` restricted to the pixels outside given
certified cells (which need no iteration), the lower side of
:func:`pwi_geom.converged_coverage`.

Pixels: an ``n x n`` grid over the square ``[-1, 1]^2`` around the unit disc
of the Lambert azimuthal equal-area view centred on the bottom point
``(0, -1, 0)``, normalised to the unit disc: ``(X, Z) = (x, z) / sqrt(1 - y)``,
inverse ``y = X^2 + Z^2 - 1``, ``(x, z) = (X, Z) sqrt(2 - X^2 - Z^2)``.
Pixels of equal size in this view have equal area on the hemisphere, so
the pixel share is an area share.  Only pixels whose centre lies in the
open disc are counted.

Examples
--------
>>> from pwi_geom import Protocol
>>> phi = backward_coverage(Protocol(90, 90), surface_distance=0.05, iterations=10, pixels=100)
>>> 0.1 < phi < 0.2
True
"""

from __future__ import annotations

import math

import numpy as np

from .vocabulary import renamed
from .validation import check_int, check_real

__all__ = ["backward_coverage", "lambert_pixels", "backward_hits", "check_settings", "BackwardSampler",
           "sampled_coverage", "inside_cells"]

METHODS = ("numba", "numpy")


def check_settings(eps, iterations, pixels):
    """Validate ``(eps, iterations, pixels)``; returns them as (float, int, int)."""
    eps = check_real(eps, "surface_distance", 0.0, math.pi / 2, what="an angle in radians", shown="(0, pi/2)")
    return eps, check_int(iterations, "iterations", 1, 10 ** 7), check_int(pixels, "pixels", 2, 20000)


def lambert_pixels(pixels: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Centres of the pixels of the ``pixels x pixels`` Lambert grid inside the disc.

    Returns ``(points, index)``: unit vectors ``(m, 3)`` on the lower
    hemisphere and their flat indices in the ``pixels x pixels`` image (row
    ``Z``, column ``X``).
    """
    check_settings(0.1, 1, pixels)
    c = (np.arange(pixels) + 0.5) / pixels * 2 - 1
    X, Z = np.meshgrid(c, c)
    r2 = X * X + Z * Z
    inside = r2 < 1
    s = np.sqrt(2 - r2[inside])
    pts = np.stack([X[inside] * s, r2[inside] - 1, Z[inside] * s], axis=1)
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    return pts, np.flatnonzero(inside.ravel())


def _inverse_arrays(protocol):
    """Image-piece normals and inverse piece matrices of U and W (see pwi_geom.pwi_map)."""
    normals, mats, ident = [], [], []
    for act in protocol.actions:
        normals.append(act.image_normal)  # exact geometry rounded once: mirror images round alike
        mats.append([act.rotation.T, act.flipped.T])
        ident.append(act.identity)
    return (np.ascontiguousarray(normals, dtype=float), np.ascontiguousarray(mats, dtype=float),
            np.array(ident, dtype=np.bool_))


def _run_numpy(state, hit_at, todo, start, n_iter, sin_eps, normals, mats, ident):
    """The numpy reference of the kernel (same arguments as
    :func:`pwi_geom._coverage_kernels.make_backward_kernel`, the plain geometry
    instead of the packed one); returns the pixel-iterations done."""
    active = np.asarray(todo, dtype=np.int64)
    x = state[active]
    work = 0
    for t in range(start + 1, n_iter + 1):
        if active.size == 0:
            break
        work += active.size
        for a in (1, 0):
            y = x
            if not ident[a]:
                one = y @ normals[a] > 0.0
                z = y @ mats[a, 0].T
                z[one] = y[one] @ mats[a, 1].T
                y = z
            h = np.abs(y[:, 1]) < sin_eps
            hit_at[active[h]] = t
            active, x = active[~h], y[~h]
    state[active] = x
    return work


class BackwardSampler:
    """The backward pixel method on one pixel grid, resumable.

    Holds, for every pixel of :func:`lambert_pixels`, the iteration of its
    first hit (``hit_at``, 1-based, 0 while it has none) and, for the pixels
    not hit yet, their point after :attr:`iterations` backward iterations, so
    :meth:`run` continues to more iterations with the same result as one
    run (tested).  Pixels marked by :meth:`skip` are never iterated again.

    Parameters
    ----------
    protocol : Protocol
    eps, pixels : as :func:`backward_coverage`
    method : {"numba", "numpy"}
    parallel : bool
        The compiled kernel on numba threads (same result).
    """

    @renamed(eps="surface_distance")
    def __init__(self, protocol, surface_distance: float = 1e-3, pixels: int = 400, *, method: str = "numba",
                 parallel: bool = False):
        eps = surface_distance
        from .pwi_map import _check_protocol

        _check_protocol(protocol)
        eps, _, pixels = check_settings(eps, 1, pixels)
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        self.protocol, self.eps, self.pixels, self.method = protocol, eps, pixels, method
        self.parallel = bool(parallel)
        self.points, self.index = lambert_pixels(pixels)
        self.state = np.ascontiguousarray(self.points.copy())
        self.hit_at = np.zeros(len(self.points), dtype=np.int32)
        self.skipped = np.zeros(len(self.points), dtype=bool)
        self.iterations = 0
        #: pixel-iterations done so far
        self.work = 0
        self._arrays = _inverse_arrays(protocol)
        self._sin_eps = math.sin(eps)

    @property
    def n_pixels(self) -> int:
        """Pixels (centres) inside the disc."""
        return len(self.points)

    def skip(self, mask) -> None:
        """Never iterate the pixels where ``mask`` (over :attr:`points`) is true."""
        self.skipped |= np.asarray(mask, dtype=bool)

    def todo(self) -> np.ndarray:
        return np.flatnonzero((self.hit_at == 0) & ~self.skipped)

    def run(self, iterations: int) -> "BackwardSampler":
        """Continue every pixel not hit and not skipped to ``iterations`` iterations."""
        _, iterations, _ = check_settings(self.eps, iterations, self.pixels)
        if iterations <= self.iterations:
            return self
        todo = self.todo()
        if self.method == "numba":
            from ._coverage_kernels import is_aligned, make_backward_kernel, pack_actions

            nchunks = max(1, min(len(todo), 256 if self.parallel else 1))
            packed = pack_actions(*self._arrays)
            kernel = make_backward_kernel(self.parallel, aligned=is_aligned(packed[0], packed[1]))
            w = kernel(self.state, self.hit_at, todo, self.iterations, iterations, self._sin_eps, *packed, nchunks)
        else:
            w = _run_numpy(self.state, self.hit_at, todo, self.iterations, iterations, self._sin_eps,
                           *self._arrays)
        self.work += int(w)
        self.iterations = iterations
        return self

    def hits(self, iterations: int | None = None) -> np.ndarray:
        """Pixels (over :attr:`points`) hit within ``iterations`` (default: all done so far)."""
        n = self.iterations if iterations is None else int(iterations)
        if n > self.iterations:
            raise ValueError(f"iterations must be at most the {self.iterations} done, got {iterations}")
        return (self.hit_at > 0) & (self.hit_at <= n)

    def image(self, mask) -> np.ndarray:
        """A mask over :attr:`points` as the ``(pixels, pixels)`` image (row ``Z``, column ``X``)."""
        img = np.zeros(self.pixels * self.pixels, dtype=bool)
        img[self.index[np.asarray(mask, dtype=bool)]] = True
        return img.reshape(self.pixels, self.pixels)

    def coverage(self, iterations: int | None = None) -> float:
        """``Phi``: share of the disc's pixels hit within ``iterations``, skipped ones included."""
        return float(np.count_nonzero(self.hits(iterations)) / self.n_pixels)

    def sampled_coverage(self, iterations: int | None = None) -> float:
        """Share of the disc's pixels that are not skipped and hit within ``iterations``."""
        return float(np.count_nonzero(self.hits(iterations) & ~self.skipped) / self.n_pixels)


@renamed(eps="surface_distance")
def backward_hits(protocol, surface_distance: float = 1e-3, iterations: int = 1000, pixels: int = 400, *,
                  method: str = "numba", parallel: bool = False) -> np.ndarray:
    """The covered pixels as a boolean image ``(pixels, pixels)`` (row ``Z``,
    column ``X``; pixels outside the disc are False).  See :func:`backward_coverage`."""
    eps = surface_distance
    from .pwi_map import _check_protocol

    _check_protocol(protocol)
    eps, iterations, pixels = check_settings(eps, iterations, pixels)
    s = BackwardSampler(protocol, eps, pixels, method=method, parallel=parallel).run(iterations)
    return s.image(s.hits())


@renamed(eps="surface_distance")
def backward_coverage(protocol, surface_distance: float = 1e-3, iterations: int = 1000, pixels: int = 400, *,
                      method: str = "numba", parallel: bool = False) -> float:
    """Sampled coverage ``Phi(eps, N)`` of the backward pixel method.

    Parameters
    ----------
    protocol : Protocol
    eps : float
        Angular distance (radians) to the free surface that counts, ``0 < eps < pi/2``
        (default 1e-3, as the field's input files, which use N = 1000 and N = 100000).
    iterations : int
        Backward iterations ``N`` (default 1000).
    pixels : int
        The grid is ``pixels x pixels`` over the square around the disc (default 400).
    method : {"numba", "numpy"}
        The compiled kernel or the plain numpy version (same arithmetic, for reference).
    parallel : bool
        Compiled kernel parallel over pixels (numba threads).

    Returns
    -------
    float
        Share of the disc's pixels whose backward orbit came within ``eps``
        of the free surface.
    """
    eps = surface_distance
    img = backward_hits(protocol, eps, iterations, pixels, method=method, parallel=parallel)
    n_in = lambert_pixels(pixels)[1].size
    return float(np.count_nonzero(img) / n_in)


#: Rounding slack of the membership test (the dot products of unit vectors err by a few 1e-16).
INSIDE_SLACK = 1e-13


def inside_cells(cells, points) -> np.ndarray:
    """Points ``(n, 3)`` (unit vectors) proven to lie in the interior of one of ``cells``.

    A float test with a proven margin, so it only says "inside" when the
    point is inside: a disc cell with certified radius interval
    ``[r_lo, r_hi]`` and centre ``c`` (float unit vector within ``e_c`` of the
    exact one) contains ``u`` when ``u . c > cos(r_lo) + e_c + slack``; a
    polygon cell contains ``u`` when ``u . n > e_n + slack`` for every inward
    edge normal ``n`` (within ``e_n`` of the exact unit normal), with
    ``slack =`` :data:`INSIDE_SLACK` for the rounding of the dot products and
    of the point.  A point within about 1e-13 of a cell's boundary may be
    reported outside (it is then iterated, which is never wrong).
    """
    from .predicates import LazyVec

    pts = np.ascontiguousarray(np.asarray(points, dtype=float))
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
        raise ValueError(f"points must be a finite array of shape (n, 3), got shape {np.shape(points)}")
    out = np.zeros(len(pts), dtype=bool)
    for cell in cells:
        if cell.shape == "disc":
            cv = LazyVec.from_exact(cell.center)
            c = np.array(cv.approx)
            r_lo = cell.radius_interval[0]
            cand = np.flatnonzero(~out)
            d = pts[cand] @ c
            out[cand[d > math.cos(r_lo) + cv.err + INSIDE_SLACK]] = True
        else:
            edges = cell.polygon.edges
            N = np.array([e.approx for e in edges], dtype=float)
            err = np.array([e.err for e in edges], dtype=float)
            # a cap around the polygon limits the candidates (a loose cap only costs time)
            cand = np.flatnonzero(~out)
            V = np.array(cell.polygon.vertices_float(), dtype=float) if len(edges) >= 3 else np.zeros((0, 3))
            c = V.sum(axis=0) if len(V) else np.zeros(3)
            nc = float(np.linalg.norm(c))
            if nc > 1e-6:
                c /= nc
                far = math.acos(max(-1.0, min(1.0, float(np.min(V @ c)))))
                if far < math.pi / 2:  # the cap of the vertices holds the polygon
                    cand = cand[pts[cand] @ c > math.cos(far + 1e-6)]
            if cand.size:
                ok = np.all(pts[cand] @ N.T > err + INSIDE_SLACK, axis=1)
                out[cand[ok]] = True
    return out


@renamed(eps="surface_distance")
def sampled_coverage(protocol, cells, surface_distance: float = 1e-3, iterations: int = 1000, pixels: int = 400, *,
                     method: str = "numba", parallel: bool = False) -> float:
    """The sampled coverage outside the certified cells.

    ``Phi`` (:func:`backward_coverage`) restricted to the pixels outside
    ``cells``: the share of the disc's pixels that lie in no cell of
    ``cells`` (:func:`inside_cells`) and whose backward orbit comes within
    ``eps`` of the free surface within ``iterations`` iterations.  The pixels
    inside a cell are not iterated.  It differs from ``Phi`` by the pixels
    of the cells within ``eps`` of their boundary, which ``Phi`` counts (a
    cell is a union of whole orbits, so the others are never hit); it is at
    most the pixel share outside the cells, an estimate of
    :func:`pwi_geom.coverage_upper` of the same cells.

    Examples
    --------
    >>> from pwi_geom import Protocol, find_cells
    >>> p = Protocol(90, 90)
    >>> sampled_coverage(p, find_cells(p, 2), surface_distance=0.05, iterations=10, pixels=100)
    0.0
    """
    from .pwi_map import _check_protocol

    _check_protocol(protocol)
    eps = surface_distance
    eps, iterations, pixels = check_settings(eps, iterations, pixels)
    s = BackwardSampler(protocol, eps, pixels, method=method, parallel=parallel)
    s.skip(inside_cells(cells, s.points))
    return s.run(iterations).sampled_coverage()
