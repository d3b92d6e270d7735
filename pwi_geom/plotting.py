"""Figures of the hemisphere: bottom view (x-z plane, seen from below) and the
Lambert equal-area view centred on the bottom point ``(0, -1, 0)``.

Seen from below (looking up along +y) with x to the right, z points up on
the page: the bottom view is the plain projection ``(x, z)``, not a mirror.

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import matplotlib.pyplot as plt
>>> from pwi_geom import Protocol, find_cells
>>> p = Protocol(90, 90)
>>> fig, ax = plt.subplots()
>>> plot_cells(ax, find_cells(p, max_period=2))
>>> plt.close(fig)
"""

from __future__ import annotations

import numpy as np

from .vocabulary import renamed

from .io import save_figure

__all__ = ["project", "plot_cells", "plot_exceptional", "plot_rim",
           "figure_cells", "figure_exceptional", "figure_exceptional_points", "PROJECTIONS"]

PROJECTIONS = ("bottom", "lambert")


def project(points, projection: str = "bottom") -> np.ndarray:
    """2-D coordinates of unit vectors ``(n, 3)`` in the chosen view."""
    p = np.atleast_2d(np.asarray(points, float))
    if projection == "bottom":
        return p[:, [0, 2]]
    if projection == "lambert":
        s = np.sqrt(2.0 / np.maximum(1.0 - p[:, 1], 1e-300))
        return p[:, [0, 2]] * s[:, None]
    raise ValueError(f"projection must be one of {PROJECTIONS}, got {projection!r}")


def plot_rim(ax, projection: str = "bottom", **kw):
    t = np.linspace(0, 2 * np.pi, 400)
    r = 1.0 if projection == "bottom" else np.sqrt(2.0)
    ax.plot(r * np.cos(t), r * np.sin(t), color=kw.pop("color", "k"), lw=kw.pop("lw", 0.8), **kw)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("z")


def plot_cells(ax, cells, projection: str = "bottom", label: bool = True, cmap: str = "viridis",
               alpha: float = 0.85):
    """Fill the cells, coloured and labelled by period."""
    import matplotlib.pyplot as plt

    plot_rim(ax, projection)
    if not cells:
        return
    periods = sorted({c.period for c in cells})
    cm = plt.get_cmap(cmap)
    color = {p: cm(i / max(1, len(periods) - 1)) for i, p in enumerate(periods)}
    for c in cells:
        xy = project(c.boundary_float(256), projection)
        ax.fill(xy[:, 0], xy[:, 1], color=color[c.period], alpha=alpha, lw=0.3, ec="k")
        if label and c.area_sr > 2e-3:
            q = project(c.center_float[None], projection)[0]
            ax.text(q[0], q[1], str(c.period), ha="center", va="center", fontsize=7)


@renamed(n="points")
def plot_exceptional(ax, arcs, color: str, projection: str = "bottom", lw: float = 0.3, points: int = 12):
    """Draw exact arcs (sampled at ``points`` points each) as line segments."""
    from matplotlib.collections import LineCollection

    segs = [project(a.sample(points), projection) for a in arcs]
    ax.add_collection(LineCollection(segs, colors=color, linewidths=lw))
    plot_rim(ax, projection)


def figure_cells(protocol, cells, path, exceptional=None, title: str | None = None):
    """Bottom view of the exceptional set with the cells filled and labelled."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6), dpi=150)
    if exceptional is not None:
        plot_exceptional(ax, exceptional["blue"], "tab:blue")
        plot_exceptional(ax, exceptional["red"], "tab:red")
    plot_cells(ax, cells)
    ax.set_title(title or f"PWI cells of {protocol!r} (bottom view)")
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    save_figure(fig, path, dpi=fig.dpi or 150, bbox_inches="tight")
    plt.close(fig)


def figure_exceptional(protocol, exceptional, path, cells=None):
    """The paper's Fig. 1d style picture: blue/red exceptional set in the
    bottom view and in the Lambert equal-area view."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5), dpi=150)
    for ax, proj in zip(axes, PROJECTIONS):
        plot_exceptional(ax, exceptional["blue"], "tab:blue", proj)
        plot_exceptional(ax, exceptional["red"], "tab:red", proj)
        if cells:
            for c in cells:
                xy = project(c.boundary_float(128), proj)
                ax.plot(xy[:, 0], xy[:, 1], color="k", lw=0.4)
        r = 1.05 if proj == "bottom" else 1.05 * np.sqrt(2)
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_title(f"{'bottom view' if proj == 'bottom' else 'Lambert equal-area view'}, "
                     f"N = {exceptional['iterations']}")
    fig.suptitle(f"PWI exceptional set of {protocol!r}: U cut (blue), W cut (red)")
    save_figure(fig, path, dpi=fig.dpi or 150, bbox_inches="tight")
    plt.close(fig)


def figure_exceptional_points(protocol, ex, path, cells=None):
    """Float tracer picture of the exceptional set (blue/red points), bottom
    and Lambert views."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5), dpi=150)
    n_iter = ex.get("iterations", ex["blue"].shape[0] - 1)
    for ax, proj in zip(axes, PROJECTIONS):
        for color, c in (("blue", "tab:blue"), ("red", "tab:red")):
            pts = ex[color].reshape(-1, 3).astype(float)
            if len(pts):
                xy = project(pts, proj)
                ax.scatter(xy[:, 0], xy[:, 1], s=0.05, c=c, lw=0, rasterized=True)
        if cells:
            for cl in cells:
                xy = project(cl.boundary_float(128), proj)
                ax.plot(xy[:, 0], xy[:, 1], color="k", lw=0.4)
        plot_rim(ax, proj)
        r = 1.05 if proj == "bottom" else 1.05 * np.sqrt(2)
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_title(f"{'bottom view' if proj == 'bottom' else 'Lambert equal-area view'}, "
                     f"{n_iter} iterations")
    fig.suptitle(f"PWI tracers seeded on the U cut (blue) and W cut (red), {protocol!r}")
    save_figure(fig, path, dpi=fig.dpi or 150, bbox_inches="tight")
    plt.close(fig)
