"""Exact 3-vector and 3x3-matrix algebra over any ring (one copy for the package).

Vectors are 3-tuples and matrices row-major 3-tuples of rows, of field
elements (:class:`pwi_geom.FieldElement`), integers or Fractions; every
operation uses only ``+``, ``-`` and ``*``, so exact inputs give exact
results.  Float kernels have their own code (``_kernels``).

Examples
--------
>>> from fractions import Fraction
>>> a, b = (1, 0, 0), (0, 1, 0)
>>> cross(a, b), dot(a, b), det(a, b, (0, 0, 1))
((0, 0, 1), 0, 1)
>>> R = ((0, -1, 0), (1, 0, 0), (0, 0, 1))   # a quarter turn about z
>>> matvec(R, a), matTvec(R, b), is_identity(matpow(R, 4, IDENTITY))
((0, 1, 0), (1, 0, 0), True)
>>> matmul(R, R)
((-1, 0, 0), (0, -1, 0), (0, 0, 1))
"""

from __future__ import annotations

__all__ = ["dot", "cross", "det", "matvec", "matTvec", "matmul", "matpow", "is_identity", "IDENTITY"]

#: The 3x3 identity with integer entries (works with any ring's ``*``).
IDENTITY = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def dot(a, b):
    """``a . b``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """``a x b``."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def det(a, b, c):
    """``det[a, b, c] = a . (b x c)``."""
    return dot(a, cross(b, c))


def matvec(M, v):
    """``M v``."""
    return tuple(M[i][0] * v[0] + M[i][1] * v[1] + M[i][2] * v[2] for i in range(3))


def matTvec(M, v):
    """``M^T v`` (the inverse of a rotation ``M`` applied to ``v``)."""
    return tuple(M[0][i] * v[0] + M[1][i] * v[1] + M[2][i] * v[2] for i in range(3))


def matmul(A, B):
    """``A B``."""
    return tuple(tuple(A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j] for j in range(3))
                 for i in range(3))


def matpow(R, m: int, identity=IDENTITY):
    """``R^m`` (``m >= 0``) by repeated squaring; ``identity`` is ``R^0`` in the ring of ``R``."""
    out, base = identity, R
    while m:
        if m & 1:
            out = matmul(base, out)
        base = matmul(base, base)
        m >>= 1
    return out


def is_identity(R) -> bool:
    """Whether ``R`` is exactly the identity (entries with ``is_zero()``, or plain numbers)."""
    def zero(x):
        z = getattr(x, "is_zero", None)
        return z() if callable(z) else x == 0

    return all(zero(R[i][j] - (1 if i == j else 0)) for i in range(3) for j in range(3))
