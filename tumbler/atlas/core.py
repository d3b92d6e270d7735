"""One protocol of the atlas: exact cells, certified periodicity, Phi, FL islands;
the mirror symmetries of protocol space.

Symmetries
----------
Let ``M`` be an isometry of space that keeps gravity (the ``y`` axis), hence
the free surface ``y = 0`` and the bed.  Conjugating the tumbler by ``M``
gives the tumbler of the conjugate rotations, and for an orientation
reversing ``M`` the conjugate of a rotation by ``t`` about an axis ``a`` is
the rotation by ``t`` about ``-M a``.  A rotation by ``-t`` (the other sense)
has the same piecewise isometry as the rotation by ``180 - t`` in the first
sense, because a half turn of a half-filled tumbler is the identity map and
the actions of one axis compose additively.  Hence, for both senses:

* mirror ``z -> -z``: ``U`` unchanged; ``n2(G) -> -M n2 = -(sin G, 0, -cos G)``,
  the axis ``n2(180 - G)`` turned the other way:
  ``(theta_z, theta_x, G) ~ (theta_z, 180 - theta_x, 180 - G)``;
* mirror ``x -> -x``: ``z -> -z`` (``U`` turned the other way),
  ``n2(G) -> n2(180 - G)``: ``(theta_z, theta_x, G) ~ (180 - theta_z, theta_x, 180 - G)``;
* their product, the half turn about ``y`` (orientation preserving):
  ``(theta_z, theta_x, G) ~ (180 - theta_z, 180 - theta_x, G)``.

Conjugate protocols have congruent cells (same periods, areas, radii,
shapes, rotation orders), the same coverage and the same exceptional set.
For ``G = 90`` the four protocols ``(theta_z, theta_x)``, ``(180 - theta_z, theta_x)``,
``(theta_z, 180 - theta_x)``, ``(180 - theta_z, 180 - theta_x)`` are conjugate.

The exchange ``theta_z <-> theta_x``
------------------------------------
Each action is one flow in its canonical frame ``(D, y, a)`` (downstream end,
gravity, axis), even in the coordinate along the axis, in both models.  The
reflection ``M`` in the vertical plane that swaps the downstream ends ``D_U``
and ``D_W`` keeps ``y`` and maps the axis of each action onto plus or minus
the axis of the other (both are perpendicular to the swapped ends), so it
maps the frame of U onto that of W and back: ``M U_t M^-1 = W_t`` and
``M W_t M^-1 = U_t`` (the same angle and sense, any ``G``, both senses).
Hence ``M (W_tx o U_tz) M^-1 = U_tx o W_tz``, which is the protocol
``(tx, tz, G)`` started with its second action: ``U_tx o W_tz =
W_tz^-1 o (W_tz o U_tx) o W_tz``.  With ``g = U_tx o W_tz`` and
``h = W_tz o U_tx``, ``h = W_tz o g o W_tz^-1``; the first action of ``g`` is
``W_tz``, so every cell of ``g`` lies in one piece of ``W_tz``, which carries
it onto a congruent cell of ``h`` with the same period.  ``(tz, tx, G)`` and
``(tx, tz, G)`` therefore have congruent cells and the same coverage, and one
is periodic if and only if the other is.  A filled value is certified for
the protocol it is filled into; the searches are not conjugate atom by atom
(they drop different small atoms), so only borderline cells below
``min_area`` or at it, or the level of certified periodicity, could differ
from a direct run (tests/test_atlas_symmetry.py compares filled and direct values).

What each quantity may use (:data:`SYMMETRY_GROUPS`):

* the exact cells: the mirrors and the exchange (at ``G = 90`` a group of
  order 8; the fundamental domain is ``0 <= theta_z <= theta_x <= 90``);
* Phi: the mirrors only.  They are isometries that map the pixel grid onto
  itself; the exchange also conjugates by ``W_tz``, which changes the sampled
  orbits (not the measure of the exceptional set);
* the converged coverage (``tolerance``): the mirrors only, the certified
  bound included.  At a fixed period limit the bound is exchange-symmetric,
  but the converged run stops at the round where the gap closes, and the gap
  involves the sampled side (pixels, hence mirrors only), so the period
  reached, and with it the bound, is a function of both sides; the exchange
  partner also needs its own cells for its skip.  Filling the bound alone by
  the exchange would pair it with another run's sampled estimate;
* the flowing-layer islands: none.  In that model a half turn is not the
  identity, so a reversed action is not the action by ``180 - t`` and the
  mirrors map the grid outside itself; the exchange maps the islands of
  ``(tx, tz)`` seen after its first half iteration, not on the section the
  islands are measured on.  They are computed at every grid point.
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction

import numpy as np

from pwi_geom.periodic import certified_periodic

__all__ = ["protocol_summary", "certified_periodic", "orbit_keys", "representatives", "SHAPES",
           "SYMMETRY_GROUPS", "SYMMETRIES", "group_representatives", "fl_summary", "union_area_sr"]

#: the symmetries each group of atlas quantities may use (see the module docstring)
SYMMETRY_GROUPS = {"cells": "mirrors+exchange", "phi": "mirrors", "fl": "none", "converged": "mirrors"}

#: what each symmetry of :data:`SYMMETRY_GROUPS` means for :func:`representatives`
#: (None: no filling, every point computed)
SYMMETRIES = {"mirrors+exchange": {"exchange": True}, "mirrors": {"exchange": False}, "none": None}


def group_representatives(group: str, tz_values, tx_values, G_values, symmetry: bool = True) -> np.ndarray:
    """:func:`representatives` for the atlas quantities of ``group`` (a key of
    :data:`SYMMETRY_GROUPS`): each point its own when the group may use no
    symmetry (or ``symmetry`` is False).

    >>> group_representatives("phi", [40, 50], [40, 50], [90]).ravel().tolist()
    [0, 1, 2, 3]
    >>> group_representatives("cells", [40, 50], [40, 50], [90]).ravel().tolist()
    [0, 1, 1, 3]
    """
    how = SYMMETRIES[SYMMETRY_GROUPS[group]]
    return representatives(tz_values, tx_values, G_values, symmetry and how is not None,
                           exchange=bool(how and how["exchange"]))

#: codes of ``largest_shape`` in the dataset
SHAPES = ("none", "disc", "polygon")


def _mod180(a: Fraction) -> Fraction:
    return a % 180


def orbit_keys(tz: Fraction, tx: Fraction, G: Fraction, exchange: bool = False) -> list[tuple]:
    """The protocols ``(G, theta_z mod 180, theta_x mod 180)`` conjugate to one protocol
    (itself first): its three mirror images and, with ``exchange``, the four
    with ``theta_z`` and ``theta_x`` swapped.

    >>> [tuple(map(int, k)) for k in orbit_keys(30, 50, 60)]
    [(60, 30, 50), (120, 30, 130), (120, 150, 50), (60, 150, 130)]
    >>> [tuple(map(int, k)) for k in orbit_keys(30, 50, 60, exchange=True)[4:]]
    [(60, 50, 30), (120, 130, 30), (120, 50, 150), (60, 130, 150)]
    """
    tz, tx, G = (a if hasattr(a, "key") else Fraction(a) for a in (tz, tx, G))  # Fraction or AlgebraicAngle
    tz, tx = _mod180(tz), _mod180(tx)
    keys = [(G, tz, tx), (180 - G, tz, _mod180(-tx)), (180 - G, _mod180(-tz), tx),
            (G, _mod180(-tz), _mod180(-tx))]
    if exchange:
        keys += [(g, b, a) for g, a, b in keys]
    return keys


def _ranks(values, modulus: int | None):
    """Order-preserving integer ranks of exact angles (each reduced modulo
    ``modulus`` when given) over their union: ``(ranks per list, count)``."""
    flat = [v if isinstance(v, Fraction) or not isinstance(v, (int, float, str)) else Fraction(v)
            for vals in values for v in vals]
    rational = all(isinstance(v, Fraction) for v in flat)  # else exact algebraic angles: sorted exactly
    D = math.lcm(*(v.denominator for v in flat)) if flat and rational else 1
    if rational and D < 2 ** 40 and all(abs(v) < 2 ** 20 for v in flat):  # exact in int64: no sorting
        ints = np.array([v.numerator * (D // v.denominator) for v in flat], dtype=np.int64)
        if modulus is not None:
            ints %= modulus * D
        uniq, inv = np.unique(ints, return_inverse=True)
    else:
        red = [v % modulus if modulus is not None else v for v in flat]
        order = sorted(set(red))
        rank = {v: r for r, v in enumerate(order)}
        uniq, inv = order, np.array([rank[v] for v in red], dtype=np.int64)
    out, k = [], 0
    for vals in values:
        out.append(inv[k:k + len(vals)])
        k += len(vals)
    return out, len(uniq)


def representatives(tz_values, tx_values, G_values, symmetry: bool = True, exchange: bool = True) -> np.ndarray:
    """For each grid point the flat index of the grid point that is computed
    for it (itself when computed): the first grid point of the least conjugate
    protocol present in the grid (mirrors, and the exchange when ``exchange``;
    the least in the order of :func:`orbit_keys`' tuples).
    Shape ``(n_tz, n_tx, n_G)``.

    Vectorised: the angles are replaced by order-preserving integer ranks
    (exact: the ranks come from the exact values), so a grid of 10^6 points
    takes about a second.

    >>> representatives([40, 50], [40, 50], [90]).ravel().tolist()   # (50, 40) is (40, 50)
    [0, 1, 1, 3]
    >>> representatives([40, 50], [40, 50], [90], exchange=False).ravel().tolist()
    [0, 1, 2, 3]
    >>> representatives([0, 180], [90], [90]).ravel().tolist()   # 180 is 0 modulo 180
    [0, 0]
    """
    shape = (len(tz_values), len(tx_values), len(G_values))
    size = shape[0] * shape[1] * shape[2]
    if not symmetry or size == 0:
        return np.arange(size, dtype=np.int64).reshape(shape)
    def exact(v):
        return v if not isinstance(v, (int, float, str)) else Fraction(v)

    neg = lambda vals: [-exact(v) for v in vals]  # noqa: E731
    (a, na, b, nb), NZ = _ranks([tz_values, neg(tz_values), tx_values, neg(tx_values)], 180)
    (g, ng), NG = _ranks([G_values, [180 - exact(v) for v in G_values]], None)
    if NG * NZ * NZ >= 2 ** 62:
        raise ValueError(f"the grid has too many distinct angles for its symmetry classes ({NZ} angles, "
                         f"{NG} axis angles); use symmetry=False")

    def code(gg, aa, bb):  # lexicographic (G, first, second) as one int64
        return (gg * NZ + aa) * NZ + bb

    def firsts(ranks, n):  # rank -> first index on the axis with that value (-1: absent)
        out = np.full(n, -1, dtype=np.int64)
        out[ranks[::-1]] = np.arange(len(ranks) - 1, -1, -1)  # the last write is the first index
        return out

    fz, fx, fg = firsts(a, NZ), firsts(b, NZ), firsts(g, NG)
    # The grid is a product, so a key (G', z', x') is in it iff each value is on
    # its axis, and its first grid point is made of the first index on each axis.
    rep = np.empty(size, dtype=np.int64)
    big = np.iinfo(np.int64).max
    step = max(1, 2 ** 20 // max(1, shape[1] * shape[2]))  # rows per chunk (bounded temporaries)
    for r0 in range(0, shape[0], step):
        sl = slice(r0, min(shape[0], r0 + step))
        full = (sl.stop - sl.start, shape[1], shape[2])
        A, nA = a[sl, None, None], na[sl, None, None]
        B, nB = b[None, :, None], nb[None, :, None]
        Gk, nGk = g[None, None, :], ng[None, None, :]
        cands = [(Gk, A, B), (nGk, A, nB), (nGk, nA, B), (Gk, nA, nB)]
        if exchange:
            cands += [(Gk, B, A), (nGk, nB, A), (nGk, B, nA), (Gk, nB, nA)]
        best = np.full(full, big, dtype=np.int64)
        for gg, zz, xx in cands:
            present = (fg[gg] >= 0) & (fz[zz] >= 0) & (fx[xx] >= 0)
            best = np.minimum(best, np.where(present, code(gg, zz, xx), big))
        zx, gg = np.divmod(best, NZ * NZ)[1], best // (NZ * NZ)
        zz, xx = np.divmod(zx, NZ)
        lo, hi = sl.start * shape[1] * shape[2], sl.stop * shape[1] * shape[2]
        rep[lo:hi] = ((fz[zz] * shape[1] + fx[xx]) * shape[2] + fg[gg]).ravel()
    return rep.reshape(shape)


def protocol_summary(protocol, max_period: int, min_area: float, *, phi: dict | None = None,
                     eps=(), fl_max_period: int = 4, fl_options: dict | None = None, cells: bool = True,
                     converged: dict | None = None) -> dict:
    """The atlas quantities of one protocol (the values of ``tumbler atlas --json``).

    The cells are those of ``tumbler cells`` (period <= ``max_period``, upper
    area bound >= ``min_area``), ``coverage_upper`` as there (from every cell
    found).  ``periodic``: certified periodic at some level ``n <= max_period``
    (``periodic_period``: the least such ``n``, else 0).  ``cells=False``
    leaves the cells out (the atlas fills them from a conjugate protocol) and
    computes only Phi and the islands asked for.  ``converged``: keyword
    arguments of :func:`pwi_geom.converged_coverage` (``tolerance`` and the
    caps); the result's ``converged`` entry holds its bound, the period and
    area limits reached, the sampled estimate and its iterations, the gap,
    whether it converged and the caps that stopped it.
    """
    out = {"theta_z": float(protocol.theta_z), "theta_x": float(protocol.theta_x),
           "axis_angle": float(protocol.axis_angle)}
    if cells:
        out.update(_cells_summary(protocol, max_period, min_area))
    if phi is not None:
        from pwi_geom import backward_coverage

        out["phi"] = backward_coverage(protocol, phi["eps"], phi["iterations"], phi["pixels"])
    if converged is not None:
        out["converged"] = converged_summary(protocol, **converged)
    if eps:
        out["fl"] = [fl_summary(protocol, e, fl_max_period, **(fl_options or {})) for e in eps]
    return out


#: the entries of :func:`pwi_geom.converged_coverage`'s result the atlas keeps
CONVERGED_KEYS = ("coverage_upper", "max_period", "min_area", "sampled_coverage", "iterations", "gap",
                  "converged", "stopped_by", "outside_share")


def converged_summary(protocol, **options) -> dict:
    """The atlas's part of :func:`pwi_geom.converged_coverage` (``options``: its keyword arguments)."""
    from pwi_geom import converged_coverage

    r = converged_coverage(protocol, **options)
    return {k: r[k] for k in CONVERGED_KEYS}


def _cells_summary(protocol, max_period: int, min_area: float) -> dict:
    from pwi_geom import CellSearch, coverage_upper, periodicity

    search = CellSearch(protocol, max_period=max_period, min_area=min_area)
    period_n = periodicity(search, stop=False, tiles=False).level  # the exact verdict, level by level
    shown = search.sorted_cells(above_min_area=True)
    lo = math.fsum(c.area_interval_sr[0] for c in shown)
    hi = math.fsum(c.area_interval_sr[1] for c in shown)
    if shown:
        lo = max(0.0, math.nextafter(lo, -math.inf))
        hi = math.nextafter(hi, math.inf)
    largest = None
    if shown:
        big = max(shown, key=lambda c: c.area_sr)  # first of the largest in (period, orbit) order
        d = big.to_dict()
        largest = {"period": d["period"], "area_sr": d["area_sr"], "radius_deg": d["radius_deg"],
                   "shape": d["shape"]}
    return {
        # certified periodic: every point is periodic, the coverage is exactly 0
        "coverage_upper": 0.0 if period_n else coverage_upper(search.cells),
        "cells_area_interval_sr": [lo, hi],
        "n_cells": len(shown),
        "n_orbits": len({c.orbit for c in shown}),
        "periodic": bool(period_n),
        "periodic_period": period_n,
        "largest": largest,
    }


def fl_summary(protocol, eps: float, max_period: int = 4, **options) -> dict:
    """Flowing-layer islands at thickness ``eps`` on the ``r = 0.9`` section:
    total elliptic island area (sr, overlaps counted once,
    :func:`union_area_sr`), number of elliptic orbits, the
    largest island's period and area.  ``options`` go to :func:`flowing_layer.find_islands`
    (scan grid, boundary resolution).

    A single-axis protocol (one angle 0 modulo 180) is left out: its map is
    one steady flow, integrable (every particle keeps to its streamline), so
    it has no chaotic sea to bound islands and the finder's areas mean
    nothing (they overlap).  Its values are None (missing in the atlas).

    >>> from pwi_geom import Protocol
    >>> fl_summary(Protocol(0, 57), 0.15)
    {'eps': 0.15, 'island_area_sr': None, 'n_orbits': None, 'largest': None, 'single_axis': True}
    """
    from flowing_layer import find_islands

    if any(a.identity for a in protocol.actions):
        return {"eps": float(eps), "island_area_sr": None, "n_orbits": None, "largest": None, "single_axis": True}

    isl = [i for i in find_islands(protocol, eps, max_period=max_period, radius=0.9, **options)
           if i.kind == "elliptic"]
    big = max(isl, key=lambda i: i.area_sr, default=None)
    return {"eps": float(eps), "island_area_sr": union_area_sr(isl),
            "n_orbits": len({i.orbit for i in isl}),
            "largest": None if big is None else {"period": int(big.period), "area_sr": float(big.area_sr)}}


#: golden-angle points of the section for :func:`union_area_sr`
UNION_POINTS = 200_000


def union_area_sr(regions, n: int = UNION_POINTS) -> float:
    """Total area (sr) of regions of the lower hemisphere that may overlap,
    each region counted once where no larger region covers it.

    The islands of one map can overlap: chains of higher period live inside
    the islands of lower period, and near a single-axis protocol the finder
    reports hundreds of nested islands, so their sum double counts (and can
    exceed the hemisphere's 2 pi; see the protocol-space page).  Here the regions
    are taken from the largest ``area_sr`` down; each adds its own area times
    the share of its polygon (sampled on ``n`` golden-angle points of the
    hemisphere, equal-area and deterministic) that no larger region covers.
    Disjoint regions add up to exactly the sum of their areas; a region
    inside another adds nothing.  (An island's ``area_sr`` is its polygon's
    area times the confined share of the polygon, a few percent less than the
    polygon.)

    >>> from diffusion import DiscRegion
    >>> big, small = DiscRegion([0, -1, 0], 0.5), DiscRegion([0.1, -1, 0], 0.1)   # small inside big
    >>> far = DiscRegion([1, -0.2, 0], 0.2)
    >>> union_area_sr([small, big]) == big.area_sr, union_area_sr([big, far]) == big.area_sr + far.area_sr
    (True, True)
    """
    regions = sorted(regions, key=lambda g: -float(g.area_sr))
    if not regions:
        return 0.0
    pts = _golden_points(n)
    covered = np.zeros(n, dtype=bool)
    total = []
    for g in regions:
        a = float(g.area_sr)
        if a <= 0:
            continue
        inside = g.contains(pts, validate=False)
        m = int(inside.sum())
        if m:
            share = 1.0 - int((inside & covered).sum()) / m
        else:  # smaller than the point spacing: in or out by its centre
            share = 0.0 if _covered_centre(g, regions, a) else 1.0
        total.append(a * share)
        covered |= inside
    return float(math.fsum(total))


@functools.lru_cache(maxsize=2)
def _golden_points(n: int) -> np.ndarray:
    """``n`` golden-angle points of the lower hemisphere (uniform in ``y``: equal area)."""
    k = np.arange(n) + 0.5
    y = -k / n
    r = np.sqrt(1 - y * y)
    phi = math.pi * (1 + math.sqrt(5)) * k
    pts = np.column_stack([r * np.cos(phi), y, r * np.sin(phi)])
    pts.setflags(write=False)
    return pts


def _covered_centre(g, regions, a) -> bool:
    c = np.asarray(g.center_float, float)[None, :]
    return any(float(h.area_sr) >= a and h is not g and bool(h.contains(c, validate=False)[0]) for h in regions)
