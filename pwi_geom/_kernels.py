"""Numba kernels for the float PWI map (built by factory functions; no fastmath:
the piece choice is a sign test)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=None)
def make_forward_kernel(parallel: bool = True):
    import numba

    from .numba_cache import njit_variant

    def kernel(pts, n, cuts, mats, ident):
        out = np.empty_like(pts)
        for i in numba.prange(pts.shape[0]):
            x0, x1, x2 = pts[i, 0], pts[i, 1], pts[i, 2]
            for _ in range(n):
                for a in range(2):
                    if ident[a]:
                        continue
                    s = cuts[a, 0] * x0 + cuts[a, 1] * x1 + cuts[a, 2] * x2
                    k = 0 if s > 0.0 else 1
                    M = mats[a, k]
                    y0 = M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2
                    y1 = M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2
                    y2 = M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2
                    x0, x1, x2 = y0, y1, y2
            out[i, 0], out[i, 1], out[i, 2] = x0, x1, x2
        return out

    return njit_variant(kernel, parallel=parallel, cache=True, fastmath=False)


def forward_arrays(protocol):
    """(cut normals (2, 3), matrices (2, 2, 3, 3), identity flags (2,)) from :attr:`Protocol.packed`."""
    pk = protocol.packed
    return pk.cut_normal, pk.mats, pk.identity


@lru_cache(maxsize=None)
def make_first_outside_kernel():
    """``first(a, tol)``: index of the first row of ``a`` (n, 3) that is not
    finite or lies outside the lower half ball ``|p| <= 1 + tol``, ``y <= tol``;
    -1 when there is none (one pass, no temporaries)."""
    from .numba_cache import njit_variant

    def first(a, tol):
        lim = (1.0 + tol) ** 2
        for i in range(a.shape[0]):
            x = a[i, 0]
            y = a[i, 1]
            z = a[i, 2]
            r2 = x * x + y * y + z * z
            if not (r2 <= lim and y <= tol):  # also catches NaN
                return i
        return -1

    return njit_variant(first, cache=True)
