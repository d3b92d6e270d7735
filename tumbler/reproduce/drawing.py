"""Drawing helpers of the reproduced figures: bottom views, rasters, cells, islands, colour keys.

Conventions of the pictures (the paper's): bottom views, i.e. the lower
hemisphere seen from below, which is the ``(x, z)`` plane with ``x`` to the
right and ``z`` up; blue and red are two tracer populations, explained in a
colour key on each figure (:data:`PWI_COLOURS`, :data:`FL_COLOURS`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pwi_geom.io import save_figure as _save_figure

from .orbits import order_orbits

__all__ = ["bottom_view", "new_figure", "frame", "save_figure", "hit_image", "draw_raster",
           "raster_coverage", "draw_cells", "draw_islands", "colour_key", "PWI_COLOURS", "FL_COLOURS",
           "BLUE", "RED", "BOTH"]

BLUE = (0.12, 0.32, 0.85, 1.0)
RED = (0.85, 0.15, 0.12, 1.0)
BOTH = (0.45, 0.2, 0.55, 1.0)

#: What blue and red are in a PWI picture.
PWI_COLOURS = ("blue: seeds on the U cut, before the first rotation",
               "red: seeds on the W cut, after the first half iteration")
#: What blue and red are in an FL picture (sections, views, videos).
FL_COLOURS = ("blue: tracers seeded on the layer boundary at t = 0",
              "red: tracers seeded on the layer boundary at t = 1/2")


def bottom_view(points) -> np.ndarray:
    """Project points of the bed to the bottom view: ``(x, z)``.

    Seen from below (looking along ``+y``) with ``x`` to the right, ``z``
    points up on the page, so the bottom view is the plain ``(x, z)`` plane.

    >>> bottom_view([[0.6, -0.8, 0.0], [0.0, -0.6, 0.8]]).tolist()
    [[0.6, 0.0], [0.0, 0.8]]
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    return p[:, [0, 2]]


def new_figure(ncols=1, nrows=1, size=4.2):
    """A matplotlib figure (Agg canvas, no pyplot state) and its axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size * ncols, size * nrows), dpi=110)
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(nrows, ncols, i + 1) for i in range(nrows * ncols)]
    return fig, axes


def save_figure(fig, path: Path, **kw) -> Path:
    """Save a matplotlib figure atomically (:func:`pwi_geom.save_figure`); returns ``path``."""
    _save_figure(fig, path, **kw)
    return Path(path)


def frame(ax, title):
    """The unit disc of the bottom view, its axes directions and a title."""
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="k", lw=0.8)
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=9)
    ax.text(1.0, -1.04, "x →", fontsize=7, ha="right", va="bottom")
    ax.text(-1.04, 1.0, "z ↑", fontsize=7, ha="left", va="top")


def colour_key(ax, colours, extra=()):
    """A legend below ``ax`` saying what blue and red (and purple: both) are.

    ``colours`` is :data:`PWI_COLOURS` or :data:`FL_COLOURS`; ``extra`` are
    ``(label, color)`` pairs of further marks (outlines of cells, islands).
    """
    from matplotlib.patches import Patch

    blue, red = colours
    handles = [Patch(color=BLUE, label=blue), Patch(color=RED, label=red),
               Patch(color=BOTH, label="purple: pixels hit by both")]
    handles += [Patch(facecolor="none", edgecolor=c, label=lab) for lab, c in extra]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.01), fontsize=6,
              frameon=False, ncol=1, handlelength=1.2)


def hit_image(pts, raster, view="bed"):
    """Boolean ``raster x raster`` bottom-view image of points (pixel ``[i, j]``:
    ``z`` row ``i`` from the bottom, ``x`` column ``j``): ``bed`` projects
    radially to the unit hemisphere, ``layer`` shows the planar layer's
    ``(x, z)`` directly."""
    p = np.asarray(pts, float).reshape(-1, 3)
    img = np.zeros((raster, raster), dtype=bool)
    if len(p) == 0:
        return img
    if view == "bed":
        p = p / np.linalg.norm(p, axis=1)[:, None]
    j = np.clip(((p[:, 0] + 1) * 0.5 * raster).astype(int), 0, raster - 1)
    i = np.clip(((p[:, 2] + 1) * 0.5 * raster).astype(int), 0, raster - 1)
    img[i, j] = True
    return img


def raster_coverage(blue, red):
    """Fraction of the disc's pixels hit by either colour (the paper's
    sampled, resolution-dependent coverage; area weighted as seen from below)."""
    n = blue.shape[0]
    c = (np.arange(n) + 0.5) / n * 2 - 1
    X, Z = np.meshgrid(c, c)
    inside = X ** 2 + Z ** 2 < 1
    return float(np.count_nonzero((blue | red) & inside) / np.count_nonzero(inside))


def draw_raster(ax, blue, red):
    """Two boolean images in blue and red (purple where both)."""
    n = blue.shape[0]
    img = np.ones((n, n, 4))
    img[..., 3] = 0.0
    img[blue] = BLUE
    img[red] = RED
    img[blue & red] = BOTH
    ax.imshow(img, origin="lower", extent=(-1, 1, -1, 1), interpolation="nearest")


def draw_cells(ax, protocol, cells, label_orbits=2, color="k"):
    """Outline exact cells (float boundaries of the exact geometry) in bottom
    view and label the ``label_orbits`` largest orbits ``A1, A2, ...``."""
    for k, (letter, seq) in enumerate(order_orbits(protocol, cells)):
        for i, c in enumerate(seq):
            b = bottom_view(c.boundary_float(200))
            ax.plot(b[:, 0], b[:, 1], color=color, lw=0.7)
            if k < label_orbits:
                xy = bottom_view(c.center_float)[0]
                ax.text(xy[0], xy[1], f"{letter}{i + 1}", fontsize=7, ha="center", va="center")


def draw_islands(ax, islands, color="k"):
    """Outline the elliptic FL islands (boundaries projected radially)."""
    for i in islands:
        if i.kind == "elliptic" and i.boundary is not None and len(i.boundary) >= 3:
            u = i.boundary / np.linalg.norm(i.boundary, axis=1)[:, None]
            xy = bottom_view(np.vstack([u, u[:1]]))
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=0.9)
