"""Numba kernels of the flowing-layer model (private).

Everything here works in the *canonical frame* of one action: ``X = p.D``
(towards the downstream end of the free surface), ``Y = p_y`` (vertical),
``Z = p.a`` (along the rotation axis).  In that frame every action is the
same steady planar flow (Zaman et al., Nat. Commun. 9, 3122 (2018)): bulk
velocity ``(Y, -X)``,
layer velocity ``((delta + Y)/eps^2, X Y / delta)``, ``Z`` constant, with
``delta = eps * sqrt(R0^2 - X^2)`` and ``R0^2 = 1 - Z^2`` (interface "paper").

Closed form (paper interface)
-----------------------------
Bulk streamlines are circles ``X^2 + Y^2 = r^2``; the circle meets the
interface at ``X = +-a`` with ``a^2 = (r^2 - eps^2 R0^2) / (1 - eps^2)``.  In
the layer, with ``q = Y + delta``, ``dX/dt = q / eps^2`` and ``dq/dt = -X``,
so ``q^2 + eps^2 X^2`` is constant: ``X = -a cos(phi)``,
``q = eps a sin(phi)``, ``phi = t / eps``.  Every transit takes ``eps pi``.
Each streamline is labelled by ``a``; its phase ``s`` runs over
``[0, eps pi)`` in the layer and ``[eps pi, eps pi + 2 beta)`` in the bulk
(``beta = atan2(a, delta(a))``), so the flow for any time is a phase shift.

Other interfaces
----------------
"conservative" multiplies the layer velocity by ``kap = 1 - eps^2``: the
same streamlines, transit time ``eps pi / kap``.  "balanced" (thickness
``eps s / sqrt(1 + eps^2)``, divergence-free layer velocity) is the
conservative flow of thickness ``e = eps / sqrt(1 + eps^2)``
(:func:`flowing_layer.layer_coefficients`), so every kernel takes the pair
``(eps, kap)`` = (thickness coefficient, layer-velocity factor).

Action tables
-------------
A sequence of actions is a table of action slots (a frame row, columns
``F_*``; a signed duration; a row of precomputed constants, columns ``C_*``)
and an integer sequence of slot indices; :class:`flowing_layer.FlowModel`
builds the tables once per (protocol, eps, interface).
"""

from __future__ import annotations

import math

import numba as nb

from pwi_geom import njit_variant
import numpy as np


_PI = math.pi


# ---------------------------------------------------------------------------
# paper interface: exact closed form
# ---------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy", inline="always")
def _layer_y(Xn, q, R0sq, eps, sa2):
    """Y of the layer point at X = Xn on streamline a, given ``q = a sin(phi) >= 0`` and
    ``sa2 = R0^2 - a^2`` (accurate): ``Y = eps (q - s) = -eps sa2 / (s + q)``,
    ``s = sqrt(R0^2 - Xn^2)``, kept in the layer ``[-eps s, 0]`` up to the rounding of s
    (rounding can put the quotient far outside where s and q are both tiny: a particle at
    the rim on the free surface).
    """
    sn = R0sq - Xn * Xn
    if sn < 0.0:
        sn = 0.0
    s = math.sqrt(sn)
    den = s + q
    Yn = -eps * sa2 / den if den > 0.0 else 0.0
    # the layer depth at Xn, allowing for the rounding of sn (a few units in the last place
    # of R0^2): a bound, not a correction, of an already ill-conditioned corner
    lo = -eps * math.sqrt(sn + 3.6e-15 * R0sq)
    if Yn < lo:
        Yn = lo
    if Yn > 0.0:
        Yn = 0.0
    return Yn


@nb.njit(cache=True, error_model="numpy", inline="always")
def _layer_sa2(Y, sx, ieps):
    """``R0^2 - a^2`` for a layer point: with ``w = Y/eps + sx`` (``sx = sqrt(R0^2 - X^2)``)
    and ``a^2 = X^2 + w^2`` it is ``sx^2 - w^2 = (-Y/eps)(2 sx + Y/eps)``, without the
    cancellation of the subtraction near the free surface."""
    u = -Y * ieps
    if u < 0.0:
        u = 0.0
    v = 2.0 * sx - u
    if v < 0.0:
        v = 0.0
    return u * v


@nb.njit(cache=True, error_model="numpy")
def _paper_phase_shift(X, Y, R0sq, eps, t, kap):
    """Advance canonical (X, Y) by time t (any sign) on the paper model.

    ``kap`` scales the layer velocity (1: paper; 1 - eps^2: conservative).
    """
    if R0sq <= 0.0:
        return X, Y
    if eps == 0.0:
        r = math.sqrt(X * X + Y * Y)
        if r == 0.0:
            return X, Y
        alpha = math.atan2(X, -Y)
        s = 0.5 * _PI - alpha
        s = s + t
        s = s - _PI * math.floor(s / _PI)
        alpha = 0.5 * _PI - s
        return r * math.sin(alpha), -r * math.cos(alpha)
    e2 = eps * eps
    sX = R0sq - X * X
    if sX < 0.0:
        sX = 0.0
    delta = eps * math.sqrt(sX)
    layer = Y >= -delta
    alpha = 0.0
    phi = 0.0
    if layer:
        w = (Y + delta) / eps
        if w < 0.0:
            w = 0.0
        a2 = X * X + w * w
        sa2 = _layer_sa2(Y, math.sqrt(sX), 1.0 / eps)
        phi = math.atan2(w, -X)
    else:
        r2 = X * X + Y * Y
        a2 = (r2 - e2 * R0sq) / (1.0 - e2)
        sa2 = (sX - Y * Y) / (1.0 - e2)  # = R0^2 - a^2
        alpha = math.atan2(X, -Y)
    if a2 < 0.0:
        a2 = 0.0
    if a2 > R0sq:
        a2 = R0sq
    if sa2 < 0.0:
        sa2 = 0.0
    if sa2 > R0sq:
        sa2 = R0sq
    a = math.sqrt(a2)
    da = eps * math.sqrt(sa2)
    beta = math.atan2(a, da)
    r = math.sqrt(a2 + da * da)
    Tl = eps * _PI / kap
    P = Tl + 2.0 * beta
    if layer:
        s = eps * phi / kap
    else:
        s = Tl + beta - alpha
        if s < Tl:
            s = Tl
        if s > P:
            s = P
    s = s + t
    s = s - P * math.floor(s / P)
    if s < Tl:
        phi = s * kap / eps
        Xn = -a * math.cos(phi)
        q = a * math.sin(phi)
        Yn = _layer_y(Xn, q if q > 0.0 else 0.0, R0sq, eps, sa2)
    else:
        alpha = beta - (s - Tl)
        Xn = r * math.sin(alpha)
        Yn = -r * math.cos(alpha)
    return Xn, Yn


# ---------------------------------------------------------------------------
# one action in world coordinates
# ---------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy", inline="always")
def _in_bulk(X, Y, R0sq, c):
    """``Y < -c sqrt(R0^2 - X^2)`` without the square root."""
    if not Y < 0.0:
        return False
    sX = R0sq - X * X
    if sX < 0.0:
        sX = 0.0
    return Y * Y > c * c * sX


@nb.njit(cache=True, error_model="numpy", inline="always")
def _act_short(X, Y, R0sq, eps, kap, t, ct, st, ct2, st2, ctau, stau, tau_short, koe, eok, ieps, i1me2):
    """Fast paths of one action for ``0 < |t| <= pi``, ``eps > 0`` (canonical frame).

    * bulk start, staying in the bulk: for ``|t| <= pi`` the rigidly rotated
      point lies in the bulk exactly when the particle never reached the
      interface (the bulk arc between the interface crossings is at most a
      half circle), so the rotation is the answer;
    * bulk start, one transit, ending in the bulk: on the bulk circle (angle
      alpha, decreasing at unit rate) the transit jumps alpha from -beta to
      +beta after the layer time Tl, so the end point is the start rotated by
      ``t - sgn(t) Tl`` and then by ``2 beta`` against the motion, with
      ``cos 2 beta``, ``sin 2 beta`` from ``a`` and ``delta(a)``.  The result
      lies in the bulk exactly when this is the true motion;
    * bulk start ending in the layer (``t > 0``): the time left after reaching
      the entry point (one ``atan2``: the particle's angle plus beta) is
      shorter than Tl;
    * layer start (``t > 0``): it stays in the layer, or leaves at
      ``(a, -delta(a))`` and ends on its bulk circle.

    Anything else (a second transit, ``t < 0`` into the layer) returns
    ``ok = False`` for the general phase shift.  Per-action constants are
    precomputed by the caller:
    ``ct, st`` = cos, sin of t; ``ct2, st2`` of ``t - sgn(t) Tl``; ``ctau,
    stau`` of the layer phase advance ``tau = t kap / eps`` (``tau_short``:
    ``tau < pi``); ``koe = kap / eps``, ``eok = eps / kap``, ``ieps = 1 /
    eps``, ``i1me2 = 1 / (1 - eps^2)``.  The layer phase of a particle that
    stays in the layer is advanced by a rotation (no trigonometric call);
    otherwise one ``atan2`` and one sin, cos pair.  Returns (ok, X', Y').
    """
    e2 = eps * eps
    sX = R0sq - X * X
    if sX < 0.0:
        sX = 0.0
    if Y < 0.0 and Y * Y > e2 * sX:
        # bulk start: stays in the bulk (a rotation) ...
        Xn = X * ct + Y * st
        Yn = Y * ct - X * st
        if _in_bulk(Xn, Yn, R0sq, eps):
            return True, Xn, Yn
        # ... or one transit, ending in the bulk (rotation plus the 2 beta jump) ...
        a2 = (X * X + Y * Y - e2 * R0sq) * i1me2
        if a2 < 0.0:
            a2 = 0.0
        if a2 > R0sq:
            a2 = R0sq
        sa2 = (sX - Y * Y) * i1me2  # = R0^2 - a^2
        if sa2 < 0.0:
            sa2 = 0.0
        da2 = e2 * sa2
        rr = a2 + da2
        if not rr > 0.0:
            return False, X, Y
        a = math.sqrt(a2)
        da = eps * math.sqrt(sa2)
        irr = 1.0 / rr
        cb = (da2 - a2) * irr
        sb = 2.0 * a * da * irr
        if t < 0.0:
            sb = -sb
        Xr = X * ct2 + Y * st2
        Yr = Y * ct2 - X * st2
        Xn = Xr * cb - Yr * sb
        Yn = Yr * cb + Xr * sb
        if _in_bulk(Xn, Yn, R0sq, eps):
            return True, Xn, Yn
        # ... or it ends in the layer (t > 0)
        if t <= 0.0:
            return False, X, Y
        s1 = math.atan2(X * da - Y * a, -Y * da - X * a)  # alpha0 + beta: time to the entry
        if not (0.0 <= s1 <= t):
            return False, X, Y
        rem = t - s1
        if rem * kap >= eps * _PI:
            return False, X, Y
        sp, cp = math.sin(rem * koe), math.cos(rem * koe)
        Xn = -a * cp
        q = a * sp
        return True, Xn, _layer_y(Xn, q if q > 0.0 else 0.0, R0sq, eps, sa2)
    if t <= 0.0:
        return False, X, Y
    # layer start: X = -a cos(phi0), w = (Y + delta)/eps = a sin(phi0), phi0 in [0, pi]
    sx = math.sqrt(sX)
    w = Y * ieps + sx
    if w < 0.0:
        w = 0.0
    a2 = X * X + w * w
    if a2 > R0sq:
        a2 = R0sq
    sa2 = _layer_sa2(Y, sx, ieps)
    if tau_short:
        # phi0 + tau < pi  <=>  a sin(phi0 + tau) > 0 (phi0 + tau < 2 pi here)
        q = w * ctau - X * stau
        if q > 0.0:
            Xn = X * ctau + w * stau  # -a cos(phi0 + tau)
            return True, Xn, _layer_y(Xn, q, R0sq, eps, sa2)
    phi0 = math.atan2(w, -X)
    uu = t - (_PI - phi0) * eok
    su, cu = math.sin(uu), math.cos(uu)
    a = math.sqrt(a2)
    da = eps * math.sqrt(sa2)
    Xn = a * cu - da * su
    Yn = -(da * cu + a * su)
    if _in_bulk(Xn, Yn, R0sq, eps):
        return True, Xn, Yn
    return False, X, Y


@nb.njit(cache=True, error_model="numpy", inline="always")
def _act(px, py, pz, Dx, Dz, ax, az, eps, kap, t, short, ct, st, ct2, st2, ctau, stau, tau_short, koe, eok,
         ieps, i1me2):
    """One action; ``kap`` scales the layer velocity (1: paper, 1 - eps^2: conservative).

    The remaining arguments are the per-action constants of :func:`action_constants`.
    """
    X = px * Dx + pz * Dz
    Z = px * ax + pz * az
    R0sq = 1.0 - Z * Z
    ok = False
    Xn = X
    Yn = py
    if short and R0sq > 0.0:
        ok, Xn, Yn = _act_short(X, py, R0sq, eps, kap, t, ct, st, ct2, st2, ctau, stau, tau_short, koe, eok,
                                ieps, i1me2)
    if not ok:
        Xn, Yn = _paper_phase_shift(X, py, R0sq, eps, t, kap)
    return Xn * Dx + Z * ax, Yn, Xn * Dz + Z * az


# ---------------------------------------------------------------------------
# action tables: one row per action slot, named columns
# ---------------------------------------------------------------------------
#: Columns of a frame row: the horizontal components of the downstream direction D and
#: of the rotation axis a (the y components of both are 0), so that ``X = p.D``, ``Z = p.a``.
F_DX = 0
F_DZ = 1
F_AX = 2
F_AZ = 3
NFRAME = 4

#: Columns of a per-action constant row (:func:`action_constants`): the fast path of
#: :func:`_act_short` is used (1.0) or not (0.0); cos, sin of the duration t; of
#: ``t - sgn(t) Tl`` (Tl the layer transit time); of the layer phase advance
#: ``tau = |t| kap / eps``; ``tau < pi`` (1.0 / 0.0); ``kap / eps``; ``eps / kap``;
#: ``1 / eps``; ``1 / (1 - eps^2)``.
C_SHORT = 0
C_COS_T = 1
C_SIN_T = 2
C_COS_REM = 3
C_SIN_REM = 4
C_COS_TAU = 5
C_SIN_TAU = 6
C_TAU_SHORT = 7
C_KOE = 8
C_EOK = 9
C_IEPS = 10
C_I1ME2 = 11
NPRE = 12


@nb.njit(cache=True, error_model="numpy")
def action_constants(dur, eps, kap):
    """Per-action constants for :func:`_act` (one row per duration, columns ``C_*``)."""
    m = dur.shape[0]
    pre = np.zeros((m, NPRE))
    if not eps > 0.0:
        return pre
    Tl = eps * _PI / kap
    for k in range(m):
        t = dur[k]
        if t == 0.0 or abs(t) > _PI:
            continue
        tau = abs(t) * kap / eps
        pre[k, C_SHORT] = 1.0
        pre[k, C_COS_T] = math.cos(t)
        pre[k, C_SIN_T] = math.sin(t)
        rem = t - math.copysign(Tl, t)
        pre[k, C_COS_REM] = math.cos(rem)
        pre[k, C_SIN_REM] = math.sin(rem)
        pre[k, C_COS_TAU] = math.cos(tau)
        pre[k, C_SIN_TAU] = math.sin(tau)
        pre[k, C_TAU_SHORT] = 1.0 if tau < _PI else 0.0
        pre[k, C_KOE] = kap / eps
        pre[k, C_EOK] = eps / kap
        pre[k, C_IEPS] = 1.0 / eps
        pre[k, C_I1ME2] = 1.0 / (1.0 - eps * eps)
    return pre


def _make_seq_kernel(parallel):
    """Kernel applying a sequence of actions to every particle.

    The actions come from a table of action slots: slot ``r`` is the frame
    ``frames[r]`` (columns ``F_*``), the signed duration ``dur[r]`` and the
    constants ``pre[r]`` (columns ``C_*``, :func:`action_constants`).  Action
    ``k`` of the sequence is slot ``seq[k]``.  After every ``stride`` actions
    the positions are stored in ``out[j]`` (``out[0]`` holds the input if
    ``store0``).
    """

    def kernel(pts, frames, dur, pre, seq, eps, kap, stride, out, store0):
        j0 = 1 if store0 else 0
        n = pts.shape[0]
        m = seq.shape[0]
        # the slots of the sequence, copied into fresh local arrays: the compiler
        # then knows they are not aliased by ``out`` (measured: 5% faster than
        # reading the caller's table inside the particle loop)
        fr = np.empty((m, frames.shape[1]))
        du = np.empty(m)
        pr = np.empty((m, pre.shape[1]))
        for kk in range(m):
            r = seq[kk]
            du[kk] = dur[r]
            for c in range(frames.shape[1]):
                fr[kk, c] = frames[r, c]
            for c in range(pre.shape[1]):
                pr[kk, c] = pre[r, c]
        for i in nb.prange(n):
            px = pts[i, 0]
            py = pts[i, 1]
            pz = pts[i, 2]
            if store0:
                out[0, i, 0] = px
                out[0, i, 1] = py
                out[0, i, 2] = pz
            j = j0
            cnt = 0
            for kk in range(m):
                px, py, pz = _act(px, py, pz, fr[kk, F_DX], fr[kk, F_DZ], fr[kk, F_AX], fr[kk, F_AZ],
                                  eps, kap, du[kk], pr[kk, C_SHORT] != 0.0, pr[kk, C_COS_T], pr[kk, C_SIN_T],
                                  pr[kk, C_COS_REM], pr[kk, C_SIN_REM], pr[kk, C_COS_TAU], pr[kk, C_SIN_TAU],
                                  pr[kk, C_TAU_SHORT] != 0.0, pr[kk, C_KOE], pr[kk, C_EOK], pr[kk, C_IEPS],
                                  pr[kk, C_I1ME2])
                cnt += 1
                if cnt == stride:
                    cnt = 0
                    out[j, i, 0] = px
                    out[j, i, 1] = py
                    out[j, i, 2] = pz
                    j += 1
    return njit_variant(kernel, parallel=parallel, cache=True, error_model="numpy")


_SEQ = {}


def seq_kernel(parallel: bool):
    if parallel not in _SEQ:
        _SEQ[parallel] = _make_seq_kernel(parallel)
    return _SEQ[parallel]


def run_table(pts, frames, dur, pre, seq, eps, kap, stride=None, parallel=None):
    """Apply the action sequence ``seq`` (slots of the table ``frames``, ``dur``, ``pre``).

    ``eps``, ``kap``: the thickness coefficient and layer-velocity factor of
    the interface (:func:`flowing_layer.layer_coefficients`).  With ``stride``
    given: returns (m // stride + 1, n, 3), ``out[0]`` the input and ``out[j]``
    the positions after ``j * stride`` actions.  Without: returns (1, n, 3)
    holding the result only (``out[-1]``).  ``pts`` must be C-contiguous float64.
    """
    m = seq.shape[0]
    store0 = stride is not None
    if stride is None or stride <= 0:
        stride = max(m, 1)
    nrec = m // stride
    out = np.empty((nrec + (1 if store0 or m == 0 else 0), pts.shape[0], 3))
    if parallel is None:
        parallel = pts.shape[0] * max(m, 1) >= 200_000
    # out[0] (the input) is only filled when records are asked for (stride given)
    seq_kernel(bool(parallel))(pts, frames, dur, pre, seq, eps, kap, int(stride), out, store0)
    if m == 0:
        out[0] = pts
    return out


@nb.njit(cache=True, error_model="numpy")
def _in_layer_kernel(pts, Dx, Dz, ax, az, c, out):
    for i in range(pts.shape[0]):
        X = pts[i, 0] * Dx + pts[i, 2] * Dz
        Z = pts[i, 0] * ax + pts[i, 2] * az
        s2 = 1.0 - X * X - Z * Z
        if s2 < 0.0:
            s2 = 0.0
        out[i] = pts[i, 1] >= -c * math.sqrt(s2)


# ---------------------------------------------------------------------------
# reference integrator (the paper's scheme)
# ---------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy")
def _vel(X, Y, R0sq, eps, c, kap):
    s2 = R0sq - X * X
    if s2 < 0.0:
        s2 = 0.0
    delta = c * math.sqrt(s2)
    if Y >= -delta and delta > 0.0:
        return kap * (delta + Y) / (eps * eps), kap * X * Y / delta
    return Y, -X


def _make_ref_kernel(parallel):
    def kernel(pts, frames, dur, eps, c, kap, dt, out):
        n = pts.shape[0]
        m = dur.shape[0]
        for i in nb.prange(n):
            px = pts[i, 0]
            py = pts[i, 1]
            pz = pts[i, 2]
            for kk in range(m):
                Dx = frames[kk, F_DX]
                Dz = frames[kk, F_DZ]
                ax = frames[kk, F_AX]
                az = frames[kk, F_AZ]
                X = px * Dx + pz * Dz
                Z = px * ax + pz * az
                Y = py
                R0sq = 1.0 - Z * Z
                T = dur[kk]
                nst = int(math.ceil(abs(T) / dt - 1e-9))
                if nst > 0:
                    h = T / nst
                    for _ in range(nst):
                        s2 = R0sq - X * X
                        if s2 < 0.0:
                            s2 = 0.0
                        delta = c * math.sqrt(s2)
                        if Y >= -delta and delta > 0.0:
                            k1x, k1y = _vel(X, Y, R0sq, eps, c, kap)
                            k2x, k2y = _vel(X + 0.5 * h * k1x, Y + 0.5 * h * k1y, R0sq, eps, c, kap)
                            k3x, k3y = _vel(X + 0.5 * h * k2x, Y + 0.5 * h * k2y, R0sq, eps, c, kap)
                            k4x, k4y = _vel(X + h * k3x, Y + h * k3y, R0sq, eps, c, kap)
                            X = X + h * (k1x + 2.0 * k2x + 2.0 * k3x + k4x) / 6.0
                            Y = Y + h * (k1y + 2.0 * k2y + 2.0 * k3y + k4y) / 6.0
                        else:
                            X = X + h * Y
                            Y = Y - h * X
                px = X * Dx + Z * ax
                py = Y
                pz = X * Dz + Z * az
            out[i, 0] = px
            out[i, 1] = py
            out[i, 2] = pz
    return njit_variant(kernel, parallel=parallel, cache=True, error_model="numpy")


_REF = {}


def run_reference(pts, frames, dur, eps, c, kap, dt, parallel=None):
    pts = np.ascontiguousarray(pts, dtype=np.float64)
    if parallel is None:
        parallel = pts.shape[0] >= 64
    parallel = bool(parallel)
    if parallel not in _REF:
        _REF[parallel] = _make_ref_kernel(parallel)
    out = np.empty_like(pts)
    _REF[parallel](pts, np.ascontiguousarray(frames, dtype=np.float64),
                   np.ascontiguousarray(dur, dtype=np.float64), float(eps), float(c), float(kap), float(dt), out)
    return out
