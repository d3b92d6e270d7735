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
>>> phi = backward_coverage(Protocol(90, 90), eps=0.05, iterations=10, pixels=100)
>>> 0.1 < phi < 0.2
True
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["backward_coverage", "lambert_pixels", "backward_hits", "check_settings"]

METHODS = ("numba", "numpy")


def check_settings(eps, iterations, pixels):
    """Validate ``(eps, iterations, pixels)``; returns them as (float, int, int)."""
    if isinstance(eps, bool) or not isinstance(eps, (int, float, np.floating, np.integer)) \
            or not math.isfinite(eps) or not 0 < eps < math.pi / 2:
        raise ValueError(f"eps must be an angle in radians in (0, pi/2), got {eps!r}")
    for name, v, lo, hi in (("iterations", iterations, 1, 10 ** 7), ("pixels", pixels, 2, 20000)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
            raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {v!r}")
    return float(eps), int(iterations), int(pixels)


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


def _hits_numpy(pts, n_iter, sin_eps, normals, mats, ident):
    x = pts.copy()
    hit = np.zeros(len(x), dtype=bool)
    active = np.arange(len(x))
    for _ in range(n_iter):
        for a in (1, 0):
            if active.size == 0:
                break
            y = x[active]
            if not ident[a]:
                one = y @ normals[a] > 0.0
                z = y @ mats[a, 0].T
                z[one] = y[one] @ mats[a, 1].T
                y = z
            x[active] = y
            h = np.abs(y[:, 1]) < sin_eps
            hit[active[h]] = True
            active = active[~h]
    return hit.astype(np.int8)


def backward_hits(protocol, eps: float = 1e-3, iterations: int = 1000, pixels: int = 400, *,
                  method: str = "numba", parallel: bool = False) -> np.ndarray:
    """The covered pixels as a boolean image ``(pixels, pixels)`` (row ``Z``,
    column ``X``; pixels outside the disc are False).  See :func:`backward_coverage`."""
    from .pwi_map import _check_protocol

    _check_protocol(protocol)
    eps, iterations, pixels = check_settings(eps, iterations, pixels)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    pts, idx = lambert_pixels(pixels)
    arrays = _inverse_arrays(protocol)
    sin_eps = math.sin(eps)
    if method == "numba":
        from ._coverage_kernels import make_backward_kernel

        h = make_backward_kernel(bool(parallel))(np.ascontiguousarray(pts), iterations, sin_eps, *arrays)
    else:
        h = _hits_numpy(pts, iterations, sin_eps, *arrays)
    img = np.zeros(pixels * pixels, dtype=bool)
    img[idx[h.astype(bool)]] = True
    return img.reshape(pixels, pixels)


def backward_coverage(protocol, eps: float = 1e-3, iterations: int = 1000, pixels: int = 400, *,
                      method: str = "numba", parallel: bool = False) -> float:
    """Sampled coverage ``Phi(eps, N)`` of the backward pixel method.

    Parameters
    ----------
    protocol : Protocol
    eps : float
        Angular distance (radians) to the free surface that counts, ``0 < eps < pi/2``
        (default 1e-3, the literature's setting).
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
    img = backward_hits(protocol, eps, iterations, pixels, method=method, parallel=parallel)
    n_in = lambert_pixels(pixels)[1].size
    return float(np.count_nonzero(img) / n_in)
