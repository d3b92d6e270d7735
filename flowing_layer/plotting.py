"""Figures of the FL model: bottom views of the bed and of the flowing layer.

The *bottom view* looks up at the bed from below (along +y): ``x`` to the
right, ``z`` up (a right-handed view from below), as in the paper's figures.
Stroboscopic points are split by where they are at the end of an iteration
(after the W action): in the bulk (the "bed" view) or in W's flowing layer
(the "layer" view, the free surface seen from below).

matplotlib is imported lazily (inside the functions).
"""

from __future__ import annotations

import numpy as np

from pwi_geom.io import save_figure

__all__ = ["plot_section", "plot_layer_view", "plot_section_figure", "plot_islands",
           "plot_eps_continuation", "pwi_cells_for_overlay"]


def _ax(ax):
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    return ax


def _frame(ax, radius=None, title=None):
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="k", lw=0.8)
    if radius is not None and radius < 1:
        ax.plot(radius * np.cos(t), radius * np.sin(t), color="0.6", lw=0.5, ls=":")
    ax.set_aspect("equal")
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel("x")
    ax.set_ylabel("z")
    if title:
        ax.set_title(title, fontsize=9)


def pwi_cells_for_overlay(protocol, max_period=12, min_area=1e-3):
    """PWI cells from ``pwi_geom.find_cells`` if available, else ``[]``."""
    import pwi_geom

    finder = getattr(pwi_geom, "find_cells", None)
    if finder is None:
        return []
    return list(finder(protocol, max_period=max_period, min_area=min_area))


def _small_circle(c, rho, scale, n=120):
    c = np.asarray(c, float) / np.linalg.norm(c)
    e1 = np.cross(c, [0.0, 1.0, 0.0])
    if np.linalg.norm(e1) < 1e-9:
        e1 = np.array([1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c, e1)
    t = np.linspace(0, 2 * np.pi, n)
    pts = np.cos(rho) * c + np.sin(rho) * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    pts = pts[pts[:, 1] <= 1e-12]
    return scale * pts


def _draw_cells(ax, cells, scale):
    for cell in cells:
        c = getattr(cell, "center_float", None)
        if c is None:
            continue
        bf = getattr(cell, "boundary_float", None)
        rho = getattr(cell, "radius_rad", None)
        if callable(bf):
            pts = scale * np.asarray(bf(256), float)
        elif rho is not None:
            pts = _small_circle(c, rho, scale)
        else:
            verts = getattr(cell, "vertices_float", None)
            verts = verts() if callable(verts) else verts
            if verts is None or len(verts) == 0:
                cc = scale * np.asarray(c, float)
                ax.plot(cc[0], cc[2], "k+", ms=5)
                continue
            pts = scale * np.vstack([np.asarray(verts, float), np.asarray(verts, float)[:1]])
        pts = np.where((pts[:, 1] <= 1e-12)[:, None], pts, np.nan)  # the part in the bed
        ax.plot(pts[:, 0], pts[:, 2], color="k", lw=0.6, ls="--")


def _stroboscopic_split(section, iters):
    """Points of the chosen iterations split into bulk / layer of W."""
    from .flow import in_layer

    out = {}
    for name, arr in (("blue", section.blue), ("red", section.red)):
        pts = np.asarray(arr[iters], dtype=np.float64).reshape(-1, 3)
        # float32 storage can put points a hair outside the ball: rescale for the test only
        r = np.linalg.norm(pts, axis=1)
        pts = np.where((r > 1)[:, None], pts / np.maximum(r, 1)[:, None], pts)
        pts[:, 1] = np.minimum(pts[:, 1], 0.0)
        lay = in_layer(pts, section.protocol, "W", section.eps, interface=section.interface)
        out[name] = (pts[~lay], pts[lay])
    return out


def plot_section(section, ax=None, *, view="bed", iterations=None, cells=None, islands=None,
                 size=0.3, title=True, legend=True):
    """Bottom view of a Poincare section (blue and red points).

    Parameters
    ----------
    section : Section
    ax : matplotlib Axes, optional
    view : {"bed", "layer"}
        ``"bed"``: points in the bulk at the end of the iterations, seen from
        below; ``"layer"``: points inside W's flowing layer, projected on the
        free surface.
    iterations : slice or array of int, optional
        Which stored iterations to draw (default: all ``k >= 1``).
    cells : list or True, optional
        PWI cells to overlay (dashed); ``True`` asks ``pwi_geom.find_cells``.
    islands : list of Island, optional
        Island boundaries to overlay.
    legend : bool
        Say what blue and red mean (tracers seeded at time 0 and at time 1/2).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from pwi_geom import Protocol
    >>> from flowing_layer import poincare_section
    >>> ax = plot_section(poincare_section(Protocol(57, 57), 0.15, tracers=20, iterations=10))
    """
    if view not in ("bed", "layer"):
        raise ValueError(f"view must be 'bed' or 'layer', got {view!r}")
    ax = _ax(ax)
    iters = slice(1, None) if iterations is None else iterations
    split = _stroboscopic_split(section, iters)
    k = 0 if view == "bed" else 1
    # interleave the colours (fixed permutation) so that neither hides the other
    pts = np.concatenate([split["blue"][k], split["red"][k]])
    col = np.array(["tab:blue"] * len(split["blue"][k]) + ["tab:red"] * len(split["red"][k]))
    order = np.random.default_rng(0).permutation(len(pts))
    if len(pts):
        ax.scatter(pts[order, 0], pts[order, 2], s=size, c=col[order], lw=0, rasterized=True)
    if cells is True:
        cells = pwi_cells_for_overlay(section.protocol)
    if cells and view == "bed":
        _draw_cells(ax, cells, section.radius)
    if islands:
        from .flow import in_layer

        cen = np.array([i.center for i in islands])
        lay = in_layer(cen, section.protocol, "W", section.eps, interface=section.interface)
        keep = [i for i, l in zip(islands, lay) if l == (view == "layer")]
        if keep:
            plot_islands(keep, ax=ax, annotate=True)
    if legend:
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], ls="", marker="o", ms=4, color="tab:blue", label="blue: seeded at t = 0"),
                   Line2D([], [], ls="", marker="o", ms=4, color="tab:red", label="red: seeded at t = 1/2")]
        if cells and view == "bed":
            handles.append(Line2D([], [], ls="--", lw=0.6, color="k", label="PWI cells (eps = 0)"))
        if islands:
            handles.append(Line2D([], [], color="k", label="island boundaries"))
        ax.legend(handles=handles, loc="upper right", fontsize=6, framealpha=0.8)
    t = None
    if title:
        t = (f"{section.protocol!r}  eps={section.eps:g}  r={section.radius:g}  "
             f"{'bed' if view == 'bed' else 'flowing layer'} (bottom view)")
    _frame(ax, section.radius if view == "bed" else None, t)
    return ax


def plot_layer_view(section, ax=None, **kw):
    """Bottom view of the flowing-layer surface (points inside W's layer)."""
    return plot_section(section, ax, view="layer", **kw)


def plot_section_figure(section, path=None, *, cells=None, islands=None, dpi=150):
    """Two panels (bed, flowing layer); written atomically to ``path`` if given."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 2, figsize=(10, 5))
    plot_section(section, axs[0], view="bed", cells=cells, islands=islands)
    plot_section(section, axs[1], view="layer")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=dpi)
        plt.close(fig)
    return fig


def plot_islands(islands, ax=None, *, annotate=True, colour="k"):
    """Island boundaries (bottom view) with their period labels."""
    ax = _ax(ax)
    for isl in islands:
        b = isl.boundary
        if b is not None and len(b):
            bb = np.vstack([b, b[:1]])
            ax.plot(bb[:, 0], bb[:, 2], color=colour if isl.kind == "elliptic" else "0.5", lw=0.8)
        ax.plot(isl.center[0], isl.center[2], "x" if isl.kind == "hyperbolic" else "o",
                color=colour, ms=3)
        if annotate:
            ax.annotate(f"p{isl.period}", (isl.center[0], isl.center[2]), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
    if not ax.get_xlabel():
        _frame(ax)
    return ax


def plot_eps_continuation(branches, ax=None, *, quantity="radius"):
    """Island size against eps (the paper's Fig. 5), one line per branch.

    ``branches``: output of :func:`flowing_layer.continue_islands`.
    """
    ax = _ax(ax)
    for br in branches:
        e = [pt["eps"] for pt in br["points"]]
        v = [pt[quantity] for pt in br["points"]]
        ax.plot(e, v, "o-", ms=3, label=f"orbit {br['orbit']} (p{br['period']})")
        if br.get("vanishes_at") is not None:
            ax.axvline(br["vanishes_at"], color="0.7", lw=0.5, ls=":")
    ax.set_xlabel("eps")
    ax.set_ylabel(f"island {quantity}")
    ax.legend(fontsize=7)
    return ax
