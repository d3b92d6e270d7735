"""Numba kernels of the sampled backward coverage (built by factory functions;
no fastmath: the piece choice and the eps test are sign and order tests)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=None)
def make_backward_kernel(parallel: bool = False):
    """``hits(pts, n_iter, sin_eps, normals, mats, ident) -> int8 (n,)``.

    ``normals[a]`` is the image-piece normal of action ``a`` (0: U, 1: W),
    ``mats[a, 0]`` / ``mats[a, 1]`` the inverse of piece 0 / piece 1
    (transposed rotations), ``ident[a]`` true for an identity action.  One
    backward iteration applies W^-1 then U^-1; a point is hit when ``|y|`` is
    below ``sin_eps`` after any half iteration.
    """
    import numba

    from .numba_cache import njit_variant

    def kernel(pts, n_iter, sin_eps, normals, mats, ident):
        n = pts.shape[0]
        out = np.zeros(n, dtype=np.int8)
        for i in numba.prange(n):
            x0, x1, x2 = pts[i, 0], pts[i, 1], pts[i, 2]
            hit = 0
            for _ in range(n_iter):
                for h in range(2):
                    a = 1 - h
                    if not ident[a]:
                        s = normals[a, 0] * x0 + normals[a, 1] * x1 + normals[a, 2] * x2
                        k = 1 if s > 0.0 else 0
                        M = mats[a, k]
                        y0 = M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2
                        y1 = M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2
                        y2 = M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2
                        x0, x1, x2 = y0, y1, y2
                    if abs(x1) < sin_eps:
                        hit = 1
                        break
                if hit:
                    break
            out[i] = hit
        return out

    return njit_variant(kernel, parallel=parallel, cache=True, fastmath=False)
