"""Numba kernels of the stochastic models (private).

Built by small factory functions (cached per option), never with fastmath, so
results are reproducible bit for bit and independent of chunking: every
kernel works tracer by tracer and a tracer only touches its own row and its
own random stream (see :mod:`diffusion._rng`).

Kick (one pass through the flowing layer), rms ``s`` per pass:

* ``mode 0`` ("fixed" radius): three normals of standard deviation
  ``s / sqrt(2)``, the radial component removed (an isotropic 2-D Gaussian
  in the tangent plane, ``E|g|^2 = s^2``), then a move along the great
  circle of the tracer's shell by arc length ``|g|``; the radius is kept.
* ``mode 1`` ("free"): an isotropic 3-D Gaussian, ``E|g|^2 = s^2``
  (standard deviation ``s / sqrt(3)`` per component).

Then the reflections: above the free surface ``y -> -y``; outside the wall
``r -> 2 - r`` (radially).  Both are applied until the point is in the
half ball (one round suffices for ``s <= 0.25``, which the API enforces).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numba

from pwi_geom import njit_variant
import numpy as np

from ._rng import _normal_pair

_PI = math.pi


@numba.njit(cache=True, nogil=True)
def _reflect(p):
    """Reflect a 3-vector (in place) into the half ball ``|p| <= 1, y <= 0``."""
    for _ in range(8):
        if p[1] > 0.0:
            p[1] = -p[1]
        r = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
        if r <= 1.0:
            return
        f = (2.0 - r) / r
        p[0] *= f
        p[1] *= f
        p[2] *= f


@numba.njit(cache=True, nogil=True)
def _kick(p, key, ctr, rms, mode):
    """Apply one kick to position ``p`` (3,), in place; returns the new counter."""
    # two Box--Muller pairs (normals ctr .. ctr+3; the fourth is unused, so
    # ctr stays even and every kick starts a fresh pair)
    k = ctr >> np.uint64(1)
    g0, g1 = _normal_pair(key, k)
    g2, _unused = _normal_pair(key, k + np.uint64(1))
    ctr = ctr + np.uint64(4)
    if mode == 0:
        r = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
        if r == 0.0:
            return ctr
        sd = rms / math.sqrt(2.0)
        g0 *= sd
        g1 *= sd
        g2 *= sd
        u0, u1, u2 = p[0] / r, p[1] / r, p[2] / r
        gu = g0 * u0 + g1 * u1 + g2 * u2
        g0 -= gu * u0
        g1 -= gu * u1
        g2 -= gu * u2
        gn = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        if gn > 0.0:
            a = gn / r
            c, s = math.cos(a), math.sin(a) / gn
            p[0] = r * (c * u0 + s * g0)
            p[1] = r * (c * u1 + s * g1)
            p[2] = r * (c * u2 + s * g2)
        if p[1] > 0.0:
            p[1] = -p[1]
    else:
        sd = rms / math.sqrt(3.0)
        p[0] += sd * g0
        p[1] += sd * g1
        p[2] += sd * g2
        _reflect(p)
    return ctr


@numba.njit(cache=True, nogil=True)
def _rotate(u, k, ang, out):
    """Rotate 3-vector ``u`` about unit axis ``k`` by ``ang`` (right-handed)."""
    c, s = math.cos(ang), math.sin(ang)
    kd = k[0] * u[0] + k[1] * u[1] + k[2] * u[2]
    cx = k[1] * u[2] - k[2] * u[1]
    cy = k[2] * u[0] - k[0] * u[2]
    cz = k[0] * u[1] - k[1] * u[0]
    t = kd * (1.0 - c)
    out[0] = u[0] * c + cx * s + k[0] * t
    out[1] = u[1] * c + cy * s + k[1] * t
    out[2] = u[2] * c + cz * s + k[2] * t


@numba.njit(cache=True, nogil=True)
def _pwi_action(p, geo, mats, theta, sigma, key, ctr, rms, mode, tmp):
    """One eps = 0 action on position ``p`` (in place) with a kick at each jump.

    ``geo`` rows: axis, D (downstream end), V = sigma E (direction of motion
    from D, downwards), cut normal n; ``mats``: the rotation R and the
    flipped rotation of the action.  The bulk turns about the axis by
    ``sigma t``; a point at angle ``a`` (from D, along V) reaches the upstream
    end of its chord after ``pi - a``, jumps to the downstream end
    (half-turn about the axis) and is kicked there; then it goes on for the
    rest of the action (and may jump again).  The first jump is decided
    exactly as in the PWI (piece 1, which owns the cut, is ``n . p <= 0``);
    without a kick the action is the PWI's matrix.  Returns
    ``(counter, number of jumps)``.
    """
    ax = geo[0]
    D = geo[1]
    V = geo[2]
    n = geo[3]
    s = p[0] * n[0] + p[1] * n[1] + p[2] * n[2]
    M = mats[0] if s > 0.0 else mats[1]
    if s > 0.0 or rms == 0.0:
        t0 = M[0, 0] * p[0] + M[0, 1] * p[1] + M[0, 2] * p[2]
        t1 = M[1, 0] * p[0] + M[1, 1] * p[1] + M[1, 2] * p[2]
        t2 = M[2, 0] * p[0] + M[2, 1] * p[1] + M[2, 2] * p[2]
        p[0], p[1], p[2] = t0, t1, t2
        return ctr, (0 if s > 0.0 else 1)
    rem = theta
    jumps = 0
    first = True
    for _ in range(64):
        r = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
        if r == 0.0:
            break
        cu = (p[0] * D[0] + p[1] * D[1] + p[2] * D[2]) / r
        su = (p[0] * V[0] + p[1] * V[1] + p[2] * V[2]) / r
        a = math.atan2(su, cu)
        if a < 0.0:  # rounding just above the free surface
            a = 0.0 if cu > 0.0 else _PI
        ts = _PI - a
        if first:  # the cut test decided: this point jumps during the action
            ts = min(ts, rem)
            first = False
        elif ts > rem:
            _rotate(p, ax, sigma * rem, tmp)
            p[0], p[1], p[2] = tmp[0], tmp[1], tmp[2]
            break
        _rotate(p, ax, sigma * ts, tmp)
        # the jump: half-turn about the axis, onto the downstream end
        kd = 2.0 * (tmp[0] * ax[0] + tmp[1] * ax[1] + tmp[2] * ax[2])
        p[0] = kd * ax[0] - tmp[0]
        p[1] = kd * ax[1] - tmp[1]
        p[2] = kd * ax[2] - tmp[2]
        if p[1] > 0.0:
            p[1] = -p[1]
        jumps += 1
        ctr = _kick(p, key, ctr, rms, mode)
        rem -= ts
    return ctr, jumps


@numba.njit(cache=True, nogil=True)
def _pwi_iteration(p, geo, mats, thetas, sigmas, key, ctr, rms, mode, tmp):
    """One iteration (U, then W) of the eps = 0 stochastic map on ``p``, in place;
    returns the counter and the number of layer passes."""
    jumps = 0
    for a in range(2):
        if thetas[a] > 0.0:
            ctr, j = _pwi_action(p, geo[a], mats[a], thetas[a], sigmas[a], key, ctr, rms, mode, tmp)
            jumps += j
    return ctr, jumps


def _advance_pwi_impl(pos, keys, ctrs, passes, geo, mats, thetas, sigmas, rms, mode, n_iter):
    n = pos.shape[0]
    for i in numba.prange(n):
        p = np.empty(3)
        tmp = np.empty(3)
        p[0], p[1], p[2] = pos[i, 0], pos[i, 1], pos[i, 2]
        c = ctrs[i]
        k = keys[i]
        np_ = 0
        for _ in range(n_iter):
            c, j = _pwi_iteration(p, geo, mats, thetas, sigmas, k, c, rms, mode, tmp)
            np_ += j
        pos[i, 0], pos[i, 1], pos[i, 2] = p[0], p[1], p[2]
        ctrs[i] = c
        passes[i] += np_


@lru_cache(maxsize=None)
def make_advance_pwi(parallel: bool = False):
    """Kernel ``advance(pos, keys, ctrs, passes, geo, mats, thetas, sigmas, rms, mode, n_iter)``.

    Advances every tracer by ``n_iter`` iterations of the eps = 0 stochastic
    map, in place.  ``parallel`` uses ``prange`` over tracers (identical
    results: tracers are independent).
    """
    return njit_variant(_advance_pwi_impl, parallel=parallel, nogil=True, cache=True)


def _kick_rows_impl(pos, mask, keys, ctrs, passes, rms, mode):
    n = pos.shape[0]
    for i in numba.prange(n):
        if mask[i]:
            p = np.empty(3)
            p[0], p[1], p[2] = pos[i, 0], pos[i, 1], pos[i, 2]
            if rms > 0.0:
                ctrs[i] = _kick(p, keys[i], ctrs[i], rms, mode)
            pos[i, 0], pos[i, 1], pos[i, 2] = p[0], p[1], p[2]
            passes[i] += 1


@lru_cache(maxsize=None)
def make_kick_rows(parallel: bool = False):
    """Kernel ``kick(pos, mask, keys, ctrs, passes, rms, mode)``: kick the masked rows."""
    return njit_variant(_kick_rows_impl, parallel=parallel, nogil=True, cache=True)


def _classify_discs_impl(pos, centers, cosr, out):
    n = pos.shape[0]
    for i in numba.prange(n):
        out[i] = _disc_label(pos[i], centers, cosr)


@lru_cache(maxsize=None)
def make_classify_discs(parallel: bool = False):
    """Kernel ``classify(pos, centers, cos_radius, out)``: first disc containing each direction."""
    return njit_variant(_classify_discs_impl, parallel=parallel, nogil=True, cache=True)


# -- sojourn bookkeeping ----------------------------------------------------
# state columns (int64): 0 current set (-1 outside), 1 current member,
# 2 run length (labels), 3 run kind (0 entered, 1 initial), 4 run counted
# as a visit, 5 last set left (-1 none since the last entry), 6 previous
# set (for transitions, -1 outside).
NSTATE = 7


@numba.njit(cache=True, nogil=True)
def _close(st, i, hist, sums, hcap):
    s = st[i, 0]
    L = st[i, 2]
    kind = st[i, 3]
    hist[kind, s, min(L, hcap - 1)] += 1
    sums[kind, s, 0] += 1
    sums[kind, s, 1] += L
    sums[kind, s, 2] += L * L
    st[i, 5] = s
    st[i, 0] = -1


@numba.njit(cache=True, nogil=True)
def _observe_one(i, m, counted, set_of, succ, st, time_in, visits, hist, sums, hop, trans):
    """Record the label ``m`` of tracer ``i`` (one observation)."""
    hcap = hist.shape[2]
    s = set_of[m] if m >= 0 else -1
    cur = st[i, 0]
    cont = False
    if s >= 0 and s == cur:
        sc = succ[st[i, 1]]
        cont = sc < 0 or sc == m
    if cur >= 0 and not cont:
        _close(st, i, hist, sums, hcap)
    if s >= 0:
        if cont:
            st[i, 2] += 1
        else:
            if st[i, 5] >= 0:
                hop[st[i, 5], s] += 1
            st[i, 5] = -1
            st[i, 0] = s
            st[i, 2] = 1
            st[i, 3] = 0 if counted else 1
            st[i, 4] = 0
        st[i, 1] = m
        if counted:
            time_in[i, s] += 1
            if st[i, 4] == 0:
                visits[i, s] += 1
                st[i, 4] = 1
    if counted:
        trans[st[i, 6] + 1, s + 1] += 1
    st[i, 6] = s


@numba.njit(cache=True, nogil=True)
def _observe_impl(labels, counted, set_of, succ, st, time_in, visits, hist, sums, hop, trans):
    """Record one observation (a label per tracer) into the sojourn bookkeeping."""
    for i in range(labels.shape[0]):
        _observe_one(i, labels[i], counted, set_of, succ, st, time_in, visits, hist, sums, hop, trans)


@numba.njit(cache=True, nogil=True)
def _disc_label(p, centers, cosr):
    x, y, z = p[0], p[1], p[2]
    r = math.sqrt(x * x + y * y + z * z)
    if r > 0.0:
        for j in range(centers.shape[0]):
            if (x * centers[j, 0] + y * centers[j, 1] + z * centers[j, 2]) >= cosr[j] * r:
                return j
    return -1


@numba.njit(cache=True, nogil=True)
def fused_pwi_discs(pos, keys, ctrs, passes, geo, mats, thetas, sigmas, rms, mode, n_iter,
                    centers, cosr, set_of, succ, st, time_in, visits, hist, sums, hop, trans,
                    labels, record):
    """eps = 0 model, disc membership and bookkeeping in one pass per tracer:
    ``n_iter`` iterations, each followed by an observation (``counted``).
    ``labels[i, t]`` (t = 1..n_iter) are written when ``record``."""
    n = pos.shape[0]
    p = np.empty(3)
    tmp = np.empty(3)
    for i in range(n):
        p[0], p[1], p[2] = pos[i, 0], pos[i, 1], pos[i, 2]
        c = ctrs[i]
        k = keys[i]
        np_ = 0
        for t in range(n_iter):
            c, j = _pwi_iteration(p, geo, mats, thetas, sigmas, k, c, rms, mode, tmp)
            np_ += j
            m = _disc_label(p, centers, cosr)
            _observe_one(i, m, True, set_of, succ, st, time_in, visits, hist, sums, hop, trans)
            if record:
                labels[i, t + 1] = m
        pos[i, 0], pos[i, 1], pos[i, 2] = p[0], p[1], p[2]
        ctrs[i] = c
        passes[i] += np_


def observe(labels, counted, set_of, succ, st, time_in, visits, hist, sums, hop, trans):
    _observe_impl(labels, bool(counted), set_of, succ, st, time_in, visits, hist, sums, hop, trans)


@numba.njit(cache=True, nogil=True)
def _finalize_impl(st, hist_c, sums_c, hop):
    """Censored runs at the end (without closing the live state)."""
    n = st.shape[0]
    S = hop.shape[0]
    hcap = hist_c.shape[2]
    for i in range(n):
        s = st[i, 0]
        if s >= 0:
            L = st[i, 2]
            kind = st[i, 3]
            hist_c[kind, s, min(L, hcap - 1)] += 1
            sums_c[kind, s, 0] += 1
            sums_c[kind, s, 1] += L
            sums_c[kind, s, 2] += L * L
        elif st[i, 5] >= 0:
            hop[st[i, 5], S] += 1


def finalize(st, hist_c, sums_c, hop):
    _finalize_impl(st, hist_c, sums_c, hop)
