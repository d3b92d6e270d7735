"""Independent reference for the PWI cells.

Nothing of ``pwi_geom`` is used here except ``Protocol`` (to parse and reduce
the angles) and the public results under test (``find_cells``, ``forward``).
The map is re-implemented literally from its definition (docs/models/conventions.rst), with
trigonometry instead of matrices: on each circle about the rotation axis the
angle ``a`` in ``[0, pi]`` of the lower semicircle, measured in the direction
of motion from the downstream end of the free-surface chord, becomes
``(a + theta) mod pi``; the bit of a half step is 1 when the mod wrapped.

Cells are then found by brute force: Monte-Carlo points on the lower
hemisphere whose itinerary (bits) is periodic with least period ``p <= 12``
over a long run are clustered by their word of one period (a cell has one
word; a word has at most one cell, the set of its points being convex).
Each cluster must be a reported cell with the same word and period, of area
within Monte-Carlo error; the total reported area must match the fraction of
periodic points.  Then each orbit is checked locally: points sampled around the
reported periodic point follow the reported word for a long time exactly when
they lie inside the reported disc (radius checked to 0.5 %) or polygon.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from pwi_geom import Protocol, find_cells, forward

PMAX = 12
MIN_AREA = 1e-4


# ----------------------------------------------------------------------------
# reference map (the definition in docs/models/conventions.rst, written independently)
# ----------------------------------------------------------------------------
def ref_actions(protocol):
    """[(axis, sigma, theta_rad)] for U and W.  sigma: rotation about +axis by
    sigma * t (paper: U about +z by -t, W about +n2 by +t; right: both +)."""
    G = math.radians(float(protocol.axis_angle))
    n2 = np.array([1.0, 0.0, 0.0]) if protocol.axis_angle == 90 else np.array([math.sin(G), 0.0, math.cos(G)])
    sig = (-1, 1) if protocol.sense == "paper" else (1, 1)
    return [(np.array([0.0, 0.0, 1.0]), sig[0], math.radians(float(protocol.theta_z))),
            (n2, sig[1], math.radians(float(protocol.theta_x)))]


def ref_action(P, axis, sigma, theta):
    """One action on unit vectors ``P`` (n, 3): returns (image, bits)."""
    ax, _, az = axis
    # horizontal unit vector D normal to the axis with sigma * (axis x D) pointing
    # down (-y): the downstream end of the chord, where material sinks.
    D = -sigma * np.array([az, 0.0, -ax])
    h = P @ axis
    u = P @ D
    v = (-P[:, 1]) + 0.0           # component along the direction of motion at D (-y)
    v = np.where(v < 0, 0.0, v)
    r = np.hypot(u, v)
    alpha = np.arctan2(v, u)       # in [0, pi]
    if theta == 0.0:
        return P.copy(), np.zeros(len(P), bool)
    s = alpha + theta
    bit = s >= math.pi
    a2 = np.where(bit, s - math.pi, s)
    out = h[:, None] * axis[None, :] + (r * np.cos(a2))[:, None] * D[None, :]
    out[:, 1] -= r * np.sin(a2)
    return out, bit


def ref_orbit(protocol, P, L):
    """``f^L`` and the bits of the 2L half steps."""
    acts = ref_actions(protocol)
    bits = np.zeros((len(P), 2 * L), np.uint8)
    for i in range(L):
        for k, (a, s, t) in enumerate(acts):
            P, b = ref_action(P, a, s, t)
            bits[:, 2 * i + k] = b
    return P, bits


def least_period(bits, pmax):
    """Least p <= pmax such that the bit record has period 2p, else 0."""
    m = bits.shape[1]
    per = np.zeros(len(bits), int)
    for p in range(min(pmax, m // 2), 0, -1):
        per[np.all(bits[:, 2 * p:] == bits[:, :m - 2 * p], axis=1)] = p
    return per


def follow(protocol, P, words, periods, h0, L, prune_every=25):
    """Which points keep following their periodic words (bit at half step h is
    ``words[i, h mod 2 p_i]``) for iterations ``h0/2 .. L``."""
    acts = ref_actions(protocol)
    idx = np.arange(len(P))
    alive = np.ones(len(P), bool)
    ok = np.ones(len(P), bool)
    h = h0
    for it in range(h0 // 2, L):
        for a, s, t in acts:
            P, b = ref_action(P, a, s, t)
            alive &= b == words[np.arange(len(P)), h % (2 * periods)]
            h += 1
        if it % prune_every == 0 or it == L - 1:
            ok[idx[~alive]] = False
            P, words, periods, idx = P[alive], words[alive], periods[alive], idx[alive]
            alive = np.ones(len(P), bool)
    return ok


def mc_words(protocol, X, pmax, L1, L2):
    """Least period (0: none <= pmax) and word of each point: a first run of L1
    iterations proposes the period, the candidates then must keep their word up
    to L2 iterations (points near a disc outside it leave slowly)."""
    P, bits = ref_orbit(protocol, X, L1)
    per = least_period(bits, pmax)
    cand = np.nonzero(per)[0]
    words = np.zeros((len(cand), 2 * pmax), np.uint8)
    for j, i in enumerate(cand):
        words[j, :2 * per[i]] = bits[i, :2 * per[i]]
    ok = follow(protocol, P[cand], words, per[cand], 2 * L1, L2)
    out_w = {}
    for j, i in enumerate(cand):
        if ok[j]:
            out_w[i] = "".join(map(str, words[j, :2 * per[i]]))
        else:
            per[i] = 0
    return per, out_w


def sample_hemisphere(rng, n):
    y = -rng.random(n)
    phi = rng.random(n) * 2 * math.pi
    r = np.sqrt(1 - y * y)
    return np.stack([r * np.cos(phi), y, r * np.sin(phi)], axis=1)


def sample_cap(rng, c, rho, n):
    cz = 1 - rng.random(n) * (1 - math.cos(rho))
    phi = rng.random(n) * 2 * math.pi
    a = np.cross(c, [0.0, 1.0, 0.0] if abs(c[1]) < 0.9 else [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(c, a)
    s = np.sqrt(1 - cz * cz)
    return cz[:, None] * c + (s * np.cos(phi))[:, None] * a + (s * np.sin(phi))[:, None] * b


def word_str(c):
    return "".join(map(str, c.word))


# ----------------------------------------------------------------------------
PROTOCOLS = [
    ((57, 57), {}),
    ((45, 45), {}),
    ((75, 60), {}),
    ((60, 60), {}),
    ((57, 57), {"axis_angle": 60}),
    ((75, 60), {"sense": "right"}),
    ((57, 57), {"axis_angle": 60, "sense": "right"}),
    ((90, 45), {}),
]
IDS = [f"{a[0]}-{a[1]}" + "".join(f"-{k}{v}" for k, v in kw.items()) for a, kw in PROTOCOLS]

_CACHE: dict = {}


def reported(args, kw):
    key = (args, tuple(sorted(kw.items())))
    if key not in _CACHE:
        _CACHE[key] = find_cells(Protocol(*args, **kw), max_period=PMAX, min_area=MIN_AREA)
    return _CACHE[key]


@pytest.mark.parametrize("args,kw", PROTOCOLS + [((90, 90), {})], ids=IDS + ["90-90"])
def test_reference_map_is_forward(args, kw):
    """The independent map and pwi_geom.forward agree (same conventions)."""
    P = Protocol(*args, **kw)
    X = sample_hemisphere(np.random.default_rng(7), 3000)
    Y, _ = ref_orbit(P, X, 6)
    assert np.abs(Y - forward(X, P, 6)).max() < 1e-12


@pytest.mark.parametrize("args,kw", PROTOCOLS, ids=IDS)
def test_monte_carlo_cells_match(args, kw):
    P = Protocol(*args, **kw)
    cells = reported(args, kw)
    rep = {word_str(c): c for c in cells}
    assert len(rep) == len(cells), "two reported cells share a word"
    for w, c in rep.items():
        assert len(w) == 2 * c.period and c.period <= PMAX
    N = 40000
    X = sample_hemisphere(np.random.default_rng(20261214), N)
    per, words = mc_words(P, X, PMAX, L1=3 * PMAX, L2=600)
    unit = 2 * math.pi / N
    cnt = Counter(words.values())
    # every Monte-Carlo cell well above the resolution is a reported cell
    # with the same period and area within 5 sigma (Poisson, expected count)
    for w, k in cnt.items():
        c = rep.get(w)
        if c is None:
            # an unreported periodic region must be below the completeness limit
            assert k * unit < MIN_AREA + 5 * math.sqrt(MIN_AREA / unit) * unit, (w, k * unit)
            continue
        lam = c.area_sr / unit
        assert abs(k - lam) <= 5 * math.sqrt(lam) + 1, (w, k * unit, c.area_sr)
    # every reported cell large enough to be seen is seen, with the right area
    for w, c in rep.items():
        lam = c.area_sr / unit
        if lam >= 10:
            assert abs(cnt.get(w, 0) - lam) <= 5 * math.sqrt(lam) + 1, (w, cnt.get(w, 0) * unit, c.area_sr)
    # total area of the periodic points vs the reported cells
    k_tot = int((per > 0).sum())
    lam_tot = sum(c.area_sr for c in cells) / unit
    assert abs(k_tot - lam_tot) <= 5 * math.sqrt(lam_tot) + 1, (k_tot * unit, lam_tot * unit)
    # the periods of the clusters are the reported periods
    for i, w in words.items():
        assert per[i] == len(w) // 2


@pytest.mark.parametrize("args,kw", PROTOCOLS, ids=IDS)
def test_disc_cells_locally(args, kw):
    """Around one cell of every orbit, a point follows the cell's word for
    1000 iterations iff it lies inside the reported disc (radius to 0.5 %)."""
    P = Protocol(*args, **kw)
    cells = reported(args, kw)
    rng = np.random.default_rng(5)
    seen = set()
    for c in cells:
        if c.orbit in seen:
            continue
        seen.add(c.orbit)
        assert c.shape == "disc" and c.radius_rad > 0
        lo, hi = c.area_interval_sr
        a = 4 * math.pi * math.sin(c.radius_rad / 2) ** 2
        assert lo * (1 - 1e-12) <= a <= hi * (1 + 1e-12)
        assert abs(np.linalg.norm(c.center_float) - 1) < 1e-12 and c.center_float[1] < 0
        X = sample_cap(rng, c.center_float, 1.25 * c.radius_rad, 1000)
        X = X[X[:, 1] < 0]
        d = np.arccos(np.clip(X @ c.center_float, -1, 1)) / c.radius_rad
        w = np.array(c.word, np.uint8)
        ok = follow(P, X, np.tile(w, (len(X), 1)), np.full(len(X), c.period), 0, 1000)
        assert ok[d < 0.998].all(), (c.period, word_str(c), d[~ok].min())
        assert not ok[d > 1.005].any(), (c.period, word_str(c), d[ok].max())
        # f^p fixes the periodic point and rotates by the reported angle
        cp, _ = ref_orbit(P, c.center_float[None, :], c.period)
        assert np.linalg.norm(cp[0] - c.center_float) < 1e-9
        q = X[d < 0.9][:1]
        qp, _ = ref_orbit(P, q, c.period)
        cc = c.center_float
        e1 = q[0] - (q[0] @ cc) * cc
        e2 = qp[0] - (qp[0] @ cc) * cc
        ang = math.degrees(math.atan2(np.cross(e1, e2) @ cc, e1 @ e2))
        assert abs(((ang - c.rotation_deg) + 180) % 360 - 180) < 1e-6, (ang, c.rotation_deg)


def test_9090_reference():
    """(90, 90): four quarter cells of period 2 (area pi/2), f^6 = identity,
    f^3 = half-turn about the vertical, on the independent map; every
    Monte-Carlo point follows the word of the reported cell containing it."""
    P = Protocol(90, 90)
    cells = reported((90, 90), {})
    assert sorted(c.period for c in cells) == [2] * 4
    assert all(c.shape == "polygon" and abs(c.area_sr - math.pi / 2) < 1e-12 for c in cells)
    X = sample_hemisphere(np.random.default_rng(3), 4000)
    Y3, _ = ref_orbit(P, X, 3)
    assert np.abs(Y3 - X * np.array([-1, 1, -1])).max() < 1e-12
    Y6, bits = ref_orbit(P, X, 6)
    assert np.abs(Y6 - X).max() < 1e-12
    per = least_period(bits, 3)
    assert (per == 2).all()
    for c in cells:
        inside = c.contains(X)
        assert abs(inside.sum() - 1000) < 5 * math.sqrt(1000)
        assert all("".join(map(str, bits[i, :4])) == word_str(c) for i in np.nonzero(inside)[0])
