"""Periodic orbits of the FL map: Newton on ``f^p(x) = x`` and their classification.

Method
------
1. **Starts.**  From a scan of ``|f^p(x) - x|`` over a Fibonacci grid on the
   section sphere ``|x| = radius`` (local minima over the 10 nearest grid
   neighbours), optionally from the PWI cells (``pwi_geom.find_cells``) and
   from user seeds.
2. **Newton.**  Each start is refined by a Gauss-Newton solve of
   ``f^p(x) = x`` with the extra equation ``|x| = radius`` (the periodic
   points of islands that pass through the layer in every action form a curve
   parametrised by the radius, because a bulk-to-bulk action preserves
   ``|x|``); if that fails, by an unconstrained Newton solve (isolated
   periodic points).  Jacobians by central differences (step ``1e-7``);
   convergence ``|f^p(x) - x| < 1e-10``.  The least period is kept.
3. **Classification** from the eigenvalues of ``D f^p`` (3 x 3): after
   removing the eigenvalue 1 along the family (if any), ``"elliptic"`` if the
   remaining pair is a complex pair on the unit circle (linearly stable),
   ``"hyperbolic"`` if some eigenvalue has modulus > 1.  Degenerate orbits
   (``D f^p = I``, e.g. the finite-order PWI cells at eps = 0) are reported as
   such (kind ``None``) and dropped by :func:`flowing_layer.find_islands`.

The maps run on the cached :class:`flowing_layer.FlowModel` of the
(protocol, eps, interface).
"""

from __future__ import annotations

import math

import numpy as np

from ._geometry import fibonacci_hemisphere
from .model import flow_model
from .validation import INTERFACES, check_eps, check_interface, check_n, check_protocol

__all__ = ["periodic_orbit"]

_NEWTON_TOL = 1e-10


# ---------------------------------------------------------------------------
# maps and Jacobians (unvalidated, internal)
# ---------------------------------------------------------------------------
def _fp(pts, protocol, eps, p, iface):
    return flow_model(protocol, eps, INTERFACES[iface]).map(np.ascontiguousarray(pts, dtype=np.float64), p,
                                                            validate=False)


def _orbit_stack(pts, protocol, eps, P, iface, every=1):
    """Positions after every ``every`` iterations, ``P`` times: (P + 1, n, 3)."""
    return flow_model(protocol, eps, INTERFACES[iface]).orbit(np.ascontiguousarray(pts, dtype=np.float64), P,
                                                              every=every, validate=False)


def _jac_fp(x, protocol, eps, p, iface, h=1e-7):
    n = x.shape[0]
    E = np.eye(3)
    st = np.concatenate([x] + [x + h * E[i] for i in range(3)] + [x - h * E[i] for i in range(3)])
    img = _fp(st, protocol, eps, p, iface).reshape(7, n, 3)
    F = img[0] - x
    J = np.stack([(img[1 + i] - img[4 + i]) / (2 * h) for i in range(3)], axis=2)
    return F, J


def _inside(x, margin=1e-9):
    return (np.einsum("ij,ij->i", x, x) < (1 - margin) ** 2) & (x[:, 1] < -margin)


def _newton(x0, protocol, eps, p, iface, radius=None, iters=40, maxstep=0.05):
    """Vectorised (Gauss-)Newton on f^p(x) = x; returns (x, residual, ok)."""
    x = np.array(x0, dtype=float, copy=True)
    n = x.shape[0]
    alive = _inside(x)
    res = np.full(n, np.inf)
    I3 = np.eye(3)
    for _ in range(iters):
        idx = np.nonzero(alive & ~(res < _NEWTON_TOL * 1e-2))[0]
        if idx.size == 0:
            break
        xi = x[idx]
        F, J = _jac_fp(xi, protocol, eps, p, iface)
        res[idx] = np.linalg.norm(F, axis=1)
        A = J - I3
        b = -F
        if radius is not None:
            A = np.concatenate([A, 2 * xi[:, None, :]], axis=1)
            b = np.concatenate([b, (radius ** 2 - np.einsum("ij,ij->i", xi, xi))[:, None]], axis=1)
            res[idx] = np.hypot(res[idx], b[:, 3])
        dx = np.einsum("nij,nj->ni", np.linalg.pinv(A, rcond=1e-12), b)
        step = np.linalg.norm(dx, axis=1)
        scale = np.minimum(1.0, maxstep / np.maximum(step, 1e-300))
        xn = xi + dx * scale[:, None]
        ok = _inside(xn)
        x[idx[ok]] = xn[ok]
        alive[idx[~ok]] = False
    # final residual
    F = _fp(x, protocol, eps, p, iface) - x
    res = np.linalg.norm(F, axis=1)
    if radius is not None:
        res = np.hypot(res, np.linalg.norm(x, axis=1) - radius)
    return x, res, alive & (res < _NEWTON_TOL)


def _classify(J, family):
    """(kind, eigenvalues, rotation_deg) or (None, ...) for degenerate orbits."""
    lam = np.linalg.eigvals(J)
    pair = lam
    if family:
        real = np.abs(lam.imag) < 1e-7
        cand = np.where(real, np.abs(lam - 1), np.inf)
        k = int(np.argmin(cand))
        if np.isfinite(cand[k]):
            pair = np.delete(lam, k)
    if np.all(np.abs(pair - 1) < 1e-5):
        return None, lam, None
    rot = None
    if np.max(np.abs(lam)) > 1 + 1e-4:
        kind = "hyperbolic"
    else:
        cplx = pair[np.abs(pair.imag) > 1e-9]
        if cplx.size:
            kind = "elliptic"
            rot = math.degrees(abs(float(np.angle(cplx[0]))))
        elif np.all(np.abs(np.abs(pair) - 1) < 1e-4):
            kind = "elliptic"  # +-1 pair: finite-order rotation (by 0 or 180 degrees)
            rot = 180.0 if np.all(pair.real < 0) else 0.0
        else:
            kind = "hyperbolic"
    return kind, lam, rot


# ---------------------------------------------------------------------------
# starts, Newton, least period
# ---------------------------------------------------------------------------
def _scan_candidates(protocol, eps, P, iface, radius, grid):
    from scipy.spatial import cKDTree

    g = fibonacci_hemisphere(grid)
    g = g[g[:, 1] < -1e-3] * radius
    stack = _orbit_stack(g, protocol, eps, P, iface)
    tree = cKDTree(g)
    _, nb_idx = tree.query(g, k=11)
    out = {}
    for p in range(1, P + 1):
        res = np.linalg.norm(stack[p] - g, axis=1)
        locmin = np.all(res[:, None] <= res[nb_idx[:, 1:]], axis=1) & (res < 0.2 * radius)
        out[p] = g[locmin]
    return out


def _cell_candidates(protocol, P, radius):
    from pwi_geom import find_cells

    out = {}
    for c in find_cells(protocol, max_period=P, min_area=1e-4):
        out.setdefault(int(c.period), []).append(np.asarray(c.center_float, float) * radius)
    return {p: np.array(v) for p, v in out.items()}


def _solve(starts, protocol, eps, p, iface, radius):
    """Newton with the radius constraint, then without; returns (x, ok, family)."""
    x, res, ok = _newton(starts, protocol, eps, p, iface, radius=radius)
    family = ok.copy()
    bad = ~ok
    if np.any(bad):
        x2, res2, ok2 = _newton(starts[bad], protocol, eps, p, iface, radius=None)
        xb = x.copy()
        xb[bad] = x2
        okb = ok.copy()
        okb[bad] = ok2
        x, ok = xb, okb
    return x, ok, family


def periodic_orbit(protocol, eps, start, period, *, radius=None, interface="paper"):
    """Refine one periodic point of period ``period`` from ``start``.

    Returns ``(x, converged)``; with ``radius`` the solution is sought on the
    sphere ``|x| = radius`` first.

    Examples
    --------
    >>> import numpy as np
    >>> from pwi_geom import Protocol
    >>> from flowing_layer import fl_map
    >>> p = Protocol(90, 90)
    >>> x, ok = periodic_orbit(p, 0.1, 0.9 * np.array([1, -1, 1]) / np.sqrt(3), 2, radius=0.9)
    >>> bool(ok), bool(np.allclose(fl_map(x, p, 0.1, 2), x, atol=1e-9))
    (True, True)
    """
    check_protocol(protocol)
    eps = check_eps(eps)
    iface = check_interface(interface)
    p = check_n(period, "period")
    if p < 1:
        raise ValueError(f"period must be >= 1, got {period!r}")
    from .validation import check_points_in, check_real

    s = check_points_in(start, "half_ball", "start")
    if s.shape[0] != 1:
        raise ValueError(f"start must be one point of shape (3,), got {s.shape[0]} points")
    if radius is not None:
        radius = check_real(radius, "radius", 0.0, 1.0)
    x, ok, _ = _solve(s, protocol, eps, p, iface, radius)
    return x[0], bool(ok[0])


def _least_period(x, protocol, eps, p, iface):
    stack = _orbit_stack(x[None, :], protocol, eps, p, iface)[:, 0]
    for q in range(1, p):
        if p % q == 0 and np.linalg.norm(stack[q] - x) < 1e-8:
            return q, stack[:q]
    return p, stack[:p]
