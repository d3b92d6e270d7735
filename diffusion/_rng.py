"""Per-tracer counter-based random streams (private).

Every tracer ``i`` of a run with seed ``s`` owns the 64-bit key
``SeedSequence(s, spawn_key=(i,)).generate_state(1, uint64)[0]``.  Its stream
is SplitMix64 started at that key: the ``c``-th 64-bit word is
``mix(key + (c + 1) * GAMMA)``, so a tracer's numbers depend only on
``(seed, i, c)`` -- never on how tracers are split into chunks, processes or
threads -- and a tracer's state is its key plus a counter (cheap to
checkpoint).  Standard normals come in Box--Muller pairs: normals ``2 k``
and ``2 k + 1`` (cosine and sine branch) use words ``2 k`` and ``2 k + 1``.
The counter of the kernels counts normals.

Numba cannot use ``numpy.random.Generator`` inside kernels; this stream is
generated inside the kernels instead, by plain integer arithmetic (no
fastmath), so it is reproducible bit for bit on one platform.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["tracer_keys", "normals"]

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_ONE = np.uint64(1)
_TWO = np.uint64(2)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53
_TWOPI = 2.0 * math.pi


def tracer_keys(seed: int, start: int, stop: int) -> np.ndarray:
    """Keys of tracers ``start .. stop-1`` of a run with ``seed`` (uint64 array)."""
    out = np.empty(stop - start, dtype=np.uint64)
    for j, i in enumerate(range(start, stop)):
        out[j] = np.random.SeedSequence(seed, spawn_key=(i,)).generate_state(1, np.uint64)[0]
    return out


@numba.njit(cache=True, nogil=True)
def _word(key, c):
    z = key + (c + _ONE) * _GAMMA
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@numba.njit(cache=True, nogil=True)
def _normal_pair(key, k):
    """Standard normals ``2 k`` and ``2 k + 1`` of the stream ``key`` (Box--Muller
    on words ``2 k`` and ``2 k + 1``)."""
    w1 = _word(key, _TWO * k)
    w2 = _word(key, _TWO * k + _ONE)
    u1 = (np.float64(w1 >> _S11) + 1.0) * _INV53  # (0, 1]
    u2 = np.float64(w2 >> _S11) * _INV53  # [0, 1)
    r = math.sqrt(-2.0 * math.log(u1))
    a = _TWOPI * u2
    return r * math.cos(a), r * math.sin(a)


@numba.njit(cache=True, nogil=True)
def _normal(key, j):
    """Standard normal number ``j`` of the stream ``key``."""
    z0, z1 = _normal_pair(key, j >> _ONE)
    return z0 if (j & _ONE) == 0 else z1


@numba.njit(cache=True, nogil=True)
def _normals_kernel(key, start, out):
    for j in range(out.shape[0]):
        out[j] = _normal(key, np.uint64(start + j))


def normals(key, count: int, start: int = 0) -> np.ndarray:
    """Normals ``start .. start+count-1`` of one tracer's stream (for tests and tools)."""
    out = np.empty(int(count), dtype=np.float64)
    _normals_kernel(np.uint64(key), np.uint64(start), out)
    return out
