"""Numba kernels of the sampled backward coverage (built by factory functions;
no fastmath: the piece choice and the eps test are sign and order tests).

The kernel iterates every pixel with exactly the arithmetic of the first
version (the same products and sums in the same order, no fused operations,
so every float and every hit is the same; the first version is kept in
``bench/bench_coverage.py`` for the comparison) and stops a pixel at its
first hit.  What changed:

* it iterates only the pixels it is given (``todo``): pixels already hit,
  or skipped because they lie in a certified cell, cost nothing;
* the pixels' points stay in the caller's array between calls, so a run is
  continued to more iterations with the same result as one long run;
* with ``parallel=True`` the pixels are dealt to many more chunks than there
  are threads, chunk ``c`` taking every ``nchunks``-th pixel of the list from
  ``c`` on, so that every thread gets the same mix of early and late hits
  (hit times are spread over orders of magnitude and correlated in space: a
  split into contiguous ranges leaves one thread with most of the work);

Measured (``bench/bench_coverage.py``): branch-free piece selection
(computing both pieces and selecting, or selecting the matrix entries) and
interleaving several pixels were no faster on one core than the indexed
matrix load of the first version, whose loop is bound by the latency of one
half iteration (a dot product, a compare, a matrix product); the speed-up
comes from the threads, the skip and the continuation.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

def pack_actions(normals, mats, ident):
    """``(coef (2, 2, 9), nrm (2, 3), ident (2,))``: the inverse piece matrices
    of U and W row by row, the image-piece normals and the identity flags."""
    coef = np.empty((2, 2, 9))
    nrm = np.zeros((2, 3))
    for a in range(2):
        for k in range(2):
            coef[a, k] = np.eye(3).ravel() if ident[a] else np.asarray(mats[a, k], float).ravel()
        if not ident[a]:
            nrm[a] = normals[a]
    return np.ascontiguousarray(coef), nrm, np.asarray(ident, dtype=np.bool_)


@lru_cache(maxsize=None)
def make_backward_kernel(parallel: bool = False):
    """``run(state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks)``.

    ``state (m, 3)``: the current point of every pixel, after ``start``
    backward iterations; ``hit_at (m,) int32``: the iteration (1-based) of a
    pixel's first hit, 0 while it has none; ``todo``: indices of the pixels to
    iterate (``hit_at == 0``).  The pixels of ``todo`` are iterated from
    iteration ``start + 1`` to ``n_iter``; a pixel is hit when ``|y|`` is
    below ``sin_eps`` after any half iteration (W^-1, then U^-1) and stops
    there; the others leave their point after ``n_iter`` iterations in
    ``state``.  ``coef``/``nrm``/``ident``: :func:`pack_actions`.  ``nchunks``: how
    many strided chunks the pixels are dealt to (any value gives the same
    result).  Returns the number of pixel-iterations done.
    """
    import numba

    from .numba_cache import njit_variant

    def chunk(c, state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks):
        """The pixels todo[c], todo[c + nchunks], ...; returns the pixel-iterations done."""
        work = 0
        m = todo.shape[0]
        for q in range(c, m, nchunks):
            i = todo[q]
            x0, x1, x2 = state[i, 0], state[i, 1], state[i, 2]
            hit = 0
            t = start
            while t < n_iter:
                t += 1
                for h in range(2):
                    a = 1 - h
                    if ident[a]:  # no cut, no rotation: the point is unchanged
                        if abs(x1) < sin_eps:
                            hit = t
                            break
                        continue
                    s = nrm[a, 0] * x0 + nrm[a, 1] * x1 + nrm[a, 2] * x2
                    k = 1 if s > 0.0 else 0
                    M = coef[a, k]
                    y0 = M[0] * x0 + M[1] * x1 + M[2] * x2
                    y1 = M[3] * x0 + M[4] * x1 + M[5] * x2
                    y2 = M[6] * x0 + M[7] * x1 + M[8] * x2
                    x0, x1, x2 = y0, y1, y2
                    if abs(x1) < sin_eps:
                        hit = t
                        break
                if hit:
                    break
            work += t - start
            if hit:
                hit_at[i] = hit
            else:
                state[i, 0], state[i, 1], state[i, 2] = x0, x1, x2
        return work

    run_chunk = njit_variant(chunk, cache=True, fastmath=False)

    def kernel(state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks):
        work = np.zeros(nchunks, dtype=np.int64)
        for c in numba.prange(nchunks):
            work[c] = run_chunk(c, state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks)
        return work.sum()

    return njit_variant(kernel, parallel=parallel, cache=True, fastmath=False)
