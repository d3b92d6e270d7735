"""Numba kernels of the sampled backward coverage (built by factory functions;
no fastmath: the piece choice and the eps test are sign and order tests).

The kernel iterates every pixel with exactly the arithmetic of the first
version (the same products and sums in the same order, no fused operations,
so every float and every hit is the same; the first version is kept in
``bench/bench_coverage.py`` for the comparison, and the tests compare with
the numpy reference) and stops a pixel at its first hit.  What changed:

* it iterates only the pixels it is given (``todo``): pixels already hit,
  or skipped because they lie in a certified cell, cost nothing;
* the pixels' points stay in the caller's array between calls, so a run is
  continued to more iterations with the same result as one long run;
* with ``parallel=True`` the pixels are dealt to many more chunks than there
  are threads, chunk ``c`` taking every ``nchunks``-th pixel of the list from
  ``c`` on, so that every thread gets the same mix of early and late hits
  (hit times are spread over orders of magnitude and correlated in space: a
  split into contiguous ranges leaves one thread with most of the work);
* a chunk keeps :data:`LANES` pixels in flight in small arrays and runs them
  :data:`BLOCK_ITERATIONS` iterations at a time in a loop over the lanes
  with no branch (the piece of each half iteration is a select of the
  matrix entries, whose product is the indexed matrix's product), which
  LLVM's loop vectoriser compiles to packed AVX2 arithmetic once every
  constant is a scalar of the loop (loaded before it: a load from an array
  inside the loop blocks the vectoriser); lanes hit or done are retired and
  refilled between blocks.

Measured (``bench/bench_coverage.py``, CPU time of one thread, 200 x 200
pixels, N = 1000): 1.2 to 1.4 times the first version's rate.  The machine
the project is measured on is an AMD Zen 1 core, whose floating-point units
are 128 bits wide: a packed 4-double operation issues as two halves, so
packing gains at most what two doubles per operation give.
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


def is_aligned(coef, nrm) -> bool:
    """Whether the packed actions (:func:`pack_actions`) are the ``G = 90``
    pattern: ``U^-1`` acts on ``(x, y)`` only (both pieces keep ``z``, the
    normal has no ``z`` part) and ``W^-1`` on ``(y, z)`` only.  Then the
    aligned kernel drops the products by the zero and unit entries: the same
    floats up to the sign of a zero, which no test of the loop sees
    (``> 0.0``, ``abs(.) < sin_eps``), so the same hits and points.

    >>> import numpy as np
    >>> eye = np.tile(np.eye(3).ravel(), (2, 2, 1))
    >>> is_aligned(eye, np.zeros((2, 3))), is_aligned(eye, np.ones((2, 3)))
    (True, False)
    """
    u, w = coef[0], coef[1]
    return bool(np.all(u[:, [2, 5, 6, 7, 8]] == [0.0, 0.0, 0.0, 0.0, 1.0]) and nrm[0, 2] == 0.0
                and np.all(w[:, [0, 1, 2, 3, 6]] == [1.0, 0.0, 0.0, 0.0, 0.0]) and nrm[1, 0] == 0.0)


#: Pixels in flight per chunk (lanes of the vectorised loop).
LANES = 64
#: Iterations a block of lanes runs between two retire-and-refill passes.
BLOCK_ITERATIONS = 16


@lru_cache(maxsize=None)
def make_backward_kernel(parallel: bool = False, lanes: int = LANES, block: int = BLOCK_ITERATIONS,
                         aligned: bool = False):
    """``run(state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks)``.

    ``state (m, 3)``: the current point of every pixel, after ``start``
    backward iterations; ``hit_at (m,) int32``: the iteration (1-based) of a
    pixel's first hit, 0 while it has none; ``todo``: indices of the pixels to
    iterate (``hit_at == 0``).  The pixels of ``todo`` are iterated from
    iteration ``start + 1`` to ``n_iter``; a pixel is hit when ``|y|`` is
    below ``sin_eps`` after any half iteration (W^-1, then U^-1) and stops
    there; the others leave their point after ``n_iter`` iterations in
    ``state``.  ``coef``/``nrm``/``ident``: :func:`pack_actions` (an identity
    action is the identity matrix with a zero normal, so the loop has no
    case for it).  ``nchunks``: how many strided chunks the pixels are dealt
    to (any value gives the same result).  Returns the number of
    pixel-iterations done (up to each pixel's first hit or ``n_iter``).

    ``lanes`` pixels of a chunk are in flight at once: each block runs them
    ``block`` iterations (fewer when a lane would pass ``n_iter``), in a loop
    over the lanes that the compiler vectorises (the piece is chosen by a
    select of the matrix entries, not a branch), then retires the lanes that
    were hit or reached ``n_iter`` and refills them from the chunk.  A lane
    hit inside a block runs on to the block's end; only its first hit is
    kept.

    ``aligned``: the actions have the pattern of :func:`is_aligned` (every
    protocol at ``G = 90``); the loop then does 2 x 2 products (12
    multiplications an iteration instead of 24, 8 selects instead of 18).
    """
    import numba

    from .numba_cache import njit_variant

    def steps(X0, X1, X2, H, T, nl, R, sin_eps, coef, nrm):
        """``R`` iterations of lanes ``0..nl-1``; ``H[l]`` takes the first hit's iteration."""
        n10, n11, n12 = nrm[1, 0], nrm[1, 1], nrm[1, 2]
        n00, n01, n02 = nrm[0, 0], nrm[0, 1], nrm[0, 2]
        A = coef[1, 0]
        B = coef[1, 1]
        a10, a11, a12, a13, a14, a15, a16, a17, a18 = A[0], A[1], A[2], A[3], A[4], A[5], A[6], A[7], A[8]
        b10, b11, b12, b13, b14, b15, b16, b17, b18 = B[0], B[1], B[2], B[3], B[4], B[5], B[6], B[7], B[8]
        A = coef[0, 0]
        B = coef[0, 1]
        a00, a01, a02, a03, a04, a05, a06, a07, a08 = A[0], A[1], A[2], A[3], A[4], A[5], A[6], A[7], A[8]
        b00, b01, b02, b03, b04, b05, b06, b07, b08 = B[0], B[1], B[2], B[3], B[4], B[5], B[6], B[7], B[8]
        # the two halves are written out, with the 42 constants as scalars of this function: a call,
        # or a load from an array inside the lane loop, keeps LLVM's loop vectoriser off it
        for r in range(1, R + 1):
            for l in range(nl):
                x0 = X0[l]
                x1 = X1[l]
                x2 = X2[l]
                # W^-1: the piece by the image normal, the products as the indexed matrix of the first version
                p = n10 * x0 + n11 * x1 + n12 * x2 > 0.0
                m0 = b10 if p else a10
                m1 = b11 if p else a11
                m2 = b12 if p else a12
                m3 = b13 if p else a13
                m4 = b14 if p else a14
                m5 = b15 if p else a15
                m6 = b16 if p else a16
                m7 = b17 if p else a17
                m8 = b18 if p else a18
                y0 = m0 * x0 + m1 * x1 + m2 * x2
                y1 = m3 * x0 + m4 * x1 + m5 * x2
                y2 = m6 * x0 + m7 * x1 + m8 * x2
                h = abs(y1) < sin_eps
                # U^-1
                p = n00 * y0 + n01 * y1 + n02 * y2 > 0.0
                m0 = b00 if p else a00
                m1 = b01 if p else a01
                m2 = b02 if p else a02
                m3 = b03 if p else a03
                m4 = b04 if p else a04
                m5 = b05 if p else a05
                m6 = b06 if p else a06
                m7 = b07 if p else a07
                m8 = b08 if p else a08
                z0 = m0 * y0 + m1 * y1 + m2 * y2
                z1 = m3 * y0 + m4 * y1 + m5 * y2
                z2 = m6 * y0 + m7 * y1 + m8 * y2
                h = h | (abs(z1) < sin_eps)
                X0[l] = z0
                X1[l] = z1
                X2[l] = z2
                hv = H[l]
                tv = T[l] + r
                H[l] = tv if (h & (hv == 0)) else hv

    def steps_aligned(X0, X1, X2, H, T, nl, R, sin_eps, coef, nrm):
        """:func:`steps` for actions of the :func:`is_aligned` pattern: W^-1 keeps x0, U^-1 keeps x2;
        the dropped terms are products by exact zeros (and x * 1.0 = x)."""
        n11, n12 = nrm[1, 1], nrm[1, 2]
        n00, n01 = nrm[0, 0], nrm[0, 1]
        A = coef[1, 0]
        B = coef[1, 1]
        a14, a15, a17, a18 = A[4], A[5], A[7], A[8]
        b14, b15, b17, b18 = B[4], B[5], B[7], B[8]
        A = coef[0, 0]
        B = coef[0, 1]
        a00, a01, a03, a04 = A[0], A[1], A[3], A[4]
        b00, b01, b03, b04 = B[0], B[1], B[3], B[4]
        for r in range(1, R + 1):
            for l in range(nl):
                x0 = X0[l]
                x1 = X1[l]
                x2 = X2[l]
                # W^-1 on (x1, x2)
                p = n11 * x1 + n12 * x2 > 0.0
                m4 = b14 if p else a14
                m5 = b15 if p else a15
                m7 = b17 if p else a17
                m8 = b18 if p else a18
                y1 = m4 * x1 + m5 * x2
                y2 = m7 * x1 + m8 * x2
                h = abs(y1) < sin_eps
                # U^-1 on (x0, y1)
                p = n00 * x0 + n01 * y1 > 0.0
                m0 = b00 if p else a00
                m1 = b01 if p else a01
                m3 = b03 if p else a03
                m4 = b04 if p else a04
                z0 = m0 * x0 + m1 * y1
                z1 = m3 * x0 + m4 * y1
                h = h | (abs(z1) < sin_eps)
                X0[l] = z0
                X1[l] = z1
                X2[l] = y2
                hv = H[l]
                tv = T[l] + r
                H[l] = tv if (h & (hv == 0)) else hv

    run_steps = njit_variant(steps_aligned if aligned else steps, cache=True, fastmath=False, boundscheck=False)

    def chunk(c, state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks):
        """The pixels todo[c], todo[c + nchunks], ...; returns the pixel-iterations done."""
        m = todo.shape[0]
        X0 = np.empty(lanes)
        X1 = np.empty(lanes)
        X2 = np.empty(lanes)
        H = np.zeros(lanes, dtype=np.int64)
        T = np.zeros(lanes, dtype=np.int64)
        P = np.zeros(lanes, dtype=np.int64)
        q = np.int64(c)  # a prange index is unsigned: uint64 + int64 would be a float
        nl = 0
        while nl < lanes and q < m:
            i = todo[q]
            X0[nl], X1[nl], X2[nl] = state[i, 0], state[i, 1], state[i, 2]
            H[nl], T[nl], P[nl] = 0, start, i
            q += nchunks
            nl += 1
        work = 0
        while nl > 0:
            R = block
            for l in range(nl):
                R = min(R, n_iter - T[l])
            run_steps(X0, X1, X2, H, T, nl, R, sin_eps, coef, nrm)
            l = 0
            while l < nl:
                T[l] += R
                if H[l] == 0 and T[l] < n_iter:
                    l += 1
                    continue
                i = P[l]
                if H[l] > 0:
                    hit_at[i] = H[l]
                    work += H[l] - start
                else:
                    state[i, 0], state[i, 1], state[i, 2] = X0[l], X1[l], X2[l]
                    work += n_iter - start
                if q < m:  # refill the lane from the chunk
                    i = todo[q]
                    X0[l], X1[l], X2[l] = state[i, 0], state[i, 1], state[i, 2]
                    H[l], T[l], P[l] = 0, start - R, i  # T[l] += R above is redone for this lane
                    q += nchunks
                else:  # the chunk is empty: the last lane (not visited yet this pass) takes this place
                    nl -= 1
                    X0[l], X1[l], X2[l], H[l], T[l], P[l] = X0[nl], X1[nl], X2[nl], H[nl], T[nl], P[nl]
        return work

    run_chunk = njit_variant(chunk, cache=True, fastmath=False)

    def kernel(state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks):
        work = np.zeros(nchunks, dtype=np.int64)
        for c in numba.prange(nchunks):
            work[c] = run_chunk(c, state, hit_at, todo, start, n_iter, sin_eps, coef, nrm, ident, nchunks)
        return work.sum()

    return njit_variant(kernel, parallel=parallel, cache=True, fastmath=False)
