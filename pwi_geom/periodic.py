"""Certified periodicity: every point of the hemisphere periodic.

A protocol is certified periodic at level ``n`` when the cell search of
level ``n`` dropped no atom and every atom of ``f^n`` is mapped onto itself
by ``f^n``: then ``f^n`` restricted to each atom is a rotation permuting the
atom's edges, of finite order, every point is periodic, the atoms tile the
hemisphere and the coverage is exactly 0, as for (90, 90).

Examples
--------
>>> from pwi_geom import CellSearch, Protocol
>>> s = CellSearch(Protocol(90, 90), max_period=2); _ = s.run()
>>> certified_periodic(s)
True
"""

from __future__ import annotations

import numpy as np

__all__ = ["certified_periodic"]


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


