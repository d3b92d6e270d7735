"""Sampled pictures, the paper's way, and the emptiness indicator read off them.

The paper draws the PWI exceptional set by iterating seeds on the cuts
(:func:`sampled_exceptional_set`).  The emptiness indicator is the share of
an exact PWI cell's bottom-view pixels that no tracer hit
(:func:`empty_fraction`), on a raster coarse enough for about eight tracer
points per pixel (:func:`indicator_raster`).
"""

from __future__ import annotations

import math

import numpy as np

from .drawing import hit_image
from .orbits import order_orbits

__all__ = ["sampled_exceptional_set", "cut_seeds", "empty_fraction", "disc_empty_fraction",
           "indicator_raster", "island_numbers", "VANISH_THRESHOLD", "EMPTY_NOTE"]

VANISH_THRESHOLD = 0.05
"""A PWI cell counts as vanished at eps when less than this share of it is
tracer-free (see :func:`indicator_raster`)."""

EMPTY_NOTE = ("empty fraction: share of the bottom-view pixels of each exact PWI cell that no "
              "tracer hit, on a raster with about 8 tracer points per pixel on average "
              "(1: the whole cell is avoided, 0: it is mixed).  A sampled indicator, not the "
              "islands themselves: FL islands shrink and drift away from the PWI cells, and the "
              "value depends on tracer count and iterations")


def cut_seeds(normal, n):
    """``n`` points on the half great circle ``normal . p = 0, y <= 0``.

    >>> p = cut_seeds([1.0, 0.0, 0.0], 4)
    >>> bool(np.allclose(p[:, 0], 0)) and bool(np.all(p[:, 1] <= 0))
    True
    """
    nrm = np.asarray(normal, float)
    nrm = nrm / np.linalg.norm(nrm)
    e1 = np.cross(nrm, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(nrm, e1)
    if e2[1] > 0:
        e2 = -e2
    t = (np.arange(n) + 0.5) * np.pi / n
    return np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2


def sampled_exceptional_set(protocol, n_seeds, n_iter, raster, progress=None):
    """The paper's stroboscopic picture of the PWI exceptional set, sampled.

    Blue: ``f^k(p)`` for ``p`` on the U cut; red: ``f^k(W(q))`` for ``q`` on
    the W cut (seeded after the first half iteration), ``k = 0 .. n_iter``,
    accumulated into two boolean ``raster x raster`` images of the bottom
    view (pixel ``[i, j]``: ``z`` row ``i`` from the bottom, ``x`` column
    ``j``).  Uses the float map :func:`pwi_geom.action_map` (one action at a time).
    """
    from pwi_geom import action_map

    def _act(which, pts):
        return action_map(pts, protocol, which, validate=False)

    U, W = protocol.actions
    blue = cut_seeds(U.cut_normal, n_seeds) if not U.identity else np.zeros((0, 3))
    red = cut_seeds(W.cut_normal, n_seeds) if not W.identity else np.zeros((0, 3))
    red = _act("W", red)
    imgs = [np.zeros((raster, raster), dtype=bool) for _ in range(2)]

    def hit(img, pts):
        j = np.clip(((pts[:, 0] + 1) * 0.5 * raster).astype(int), 0, raster - 1)
        i = np.clip(((pts[:, 2] + 1) * 0.5 * raster).astype(int), 0, raster - 1)
        img[i, j] = True

    for k in range(n_iter + 1):
        hit(imgs[0], blue)
        hit(imgs[1], red)
        blue = _act("W", _act("U", blue))
        red = _act("W", _act("U", red))
        # keep the float orbit on the sphere (the map is an isometry)
        if k % 64 == 63:
            blue /= np.linalg.norm(blue, axis=1)[:, None]
            red /= np.linalg.norm(red, axis=1)[:, None]
        if progress is not None and k % 100 == 0:
            progress(k, n_iter)
    return imgs[0], imgs[1]


def _disc_pixels(n):
    c = (np.arange(n) + 0.5) / n * 2 - 1
    X, Z = np.meshgrid(c, c)
    return X, Z, X ** 2 + Z ** 2 < 1


def empty_fraction(hit_img, cell):
    """Fraction of the pixels inside (the bottom view of) a PWI cell that no
    tracer hit: near 1 while the cell is an island, near 0 once it mixes
    (NaN if the cell covers no pixel centre)."""
    X, Z, inside_disc = _disc_pixels(hit_img.shape[0])
    Y = -np.sqrt(np.clip(1 - X ** 2 - Z ** 2, 0, None))
    pts = np.stack([X[inside_disc], Y[inside_disc], Z[inside_disc]], axis=1)
    m = cell.contains(pts)
    if not np.any(m):
        return float("nan")
    return float(1 - np.count_nonzero(hit_img[inside_disc][m]) / np.count_nonzero(m))


def disc_empty_fraction(img):
    """Fraction of the disc's pixels that no tracer hit."""
    _, _, inside = _disc_pixels(img.shape[0])
    return float(1 - np.count_nonzero(img & inside) / np.count_nonzero(inside))


def indicator_raster(n_points):
    """Resolution of the emptiness indicator: about 8 points per pixel if the
    points were spread uniformly over the disc, so that an empty pixel means
    avoided, not unsampled (between 24 and 300 pixels per side).

    >>> indicator_raster(0), indicator_raster(10 ** 9)
    (24, 300)
    """
    return int(min(300, max(24, math.sqrt(n_points / (8 * math.pi / 4)))))


def island_numbers(protocol, cells, pts_or_img):
    """Emptiness of the cells of the four largest PWI orbits in a section:
    points (rasterised at :func:`indicator_raster`) or a boolean image."""
    if isinstance(pts_or_img, np.ndarray) and pts_or_img.dtype == bool:
        img = pts_or_img
    else:
        pts = np.asarray(pts_or_img, float).reshape(-1, 3)
        img = hit_image(pts, indicator_raster(len(pts)))
    out = []
    for letter, seq in order_orbits(protocol, cells)[:4]:
        fr = [empty_fraction(img, c) for c in seq]
        out.append({"orbit": letter, "period": seq[0].period, "pwi_area_sr_each": seq[0].area_sr,
                    "empty_fraction_per_cell": [round(x, 4) for x in fr],
                    "empty_fraction_mean": float(np.nanmean(fr)) if fr else float("nan")})
    return out
