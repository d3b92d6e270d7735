"""Atlas figures: the maps over (theta_z, theta_x), one row per axis angle."""

from __future__ import annotations

import numpy as np

__all__ = ["figure_atlas", "PAPER_PROTOCOLS"]

#: protocols of Zaman et al., Nat. Commun. 9, 3122 (2018), marked on the maps (axis angle 90)
PAPER_PROTOCOLS = ((57, 57), (90, 90))


#: shares on [0, 1]
_UNIT = ("coverage_upper", "phi", "converged_coverage_upper")
#: the top of the gap's colour scale (gaps above it, up to 1 on the single-axis lines, saturate)
_GAP_TOP = {"coverage_gap": 0.1}


def _panels(ds):
    out = [("coverage_upper", "exact mixing bound\n(coverage upper)", "viridis", None),
           ("largest_period", "largest cell: period", "tab20", None),
           ("largest_area_sr", "largest cell: area (sr)", "magma", None)]
    if "phi" in ds:
        out.append(("phi", "sampled coverage Phi", "viridis", None))
    if "converged_coverage_upper" in ds:
        out.append(("converged_coverage_upper", "converged run: certified\nbound (coverage upper)", "viridis", None))
        out.append(("coverage_gap", "converged run: gap\n(bound - sampled coverage)", "magma_r", None))
    if "eps" in ds.coords:
        for e, ev in enumerate(ds["eps"].values):
            out.append(("fl_island_area_sr", f"FL island area (sr)\neps = {ev:g}", "cividis", e))
    return out


def _extent(tz, tx):
    """Pixel edges half a step around the grid values (one value: +-0.5 degree)."""
    def edges(v):
        h = 0.5 * (v[1] - v[0]) if len(v) > 1 else 0.5
        return v[0] - h, v[-1] + h

    return (*edges(tz), *edges(tx))


def figure_atlas(ds, path=None, *, dpi: float = 150):
    """The atlas maps: columns are the quantities (exact bound, largest cell's
    period and area, Phi where computed, the converged run's bound and gap
    where computed, FL island area per eps), rows the axis
    angles; the paper's protocols are marked; returns the figure (written
    atomically to ``path`` if given)."""
    import matplotlib.pyplot as plt

    from pwi_geom import save_figure

    panels = _panels(ds)
    Gs = ds["axis_angle"].values
    tz, tx = ds["theta_z"].values, ds["theta_x"].values
    fig, axes = plt.subplots(len(Gs), len(panels), figsize=(3.6 * len(panels), 3.1 * len(Gs)),
                             squeeze=False, constrained_layout=True)
    for r, G in enumerate(Gs):
        for c, (name, title, cmap, e) in enumerate(panels):
            ax = axes[r, c]
            da = ds[name].isel(axis_angle=r)
            if e is not None:
                da = da.isel(eps=e)
            v = np.asarray(da.values, float).T  # rows theta_x, columns theta_z
            if name == "largest_period":
                v = np.where(v > 0, v, np.nan)
            norm = None
            if name == "largest_period" and np.isfinite(v).any():
                from matplotlib.colors import BoundaryNorm

                # one colour per integer period (a discrete quantity: no fractional ticks)
                lo, hi = int(np.nanmin(v)), int(np.nanmax(v))
                bounds = np.arange(lo - 0.5, hi + 1.5)
                norm = BoundaryNorm(bounds, plt.get_cmap(cmap).N)
            if name.endswith("area_sr"):
                from matplotlib.colors import LogNorm

                v = np.where(v > 0, v, np.nan)
                norm = LogNorm(vmin=1e-4, vmax=2 * np.pi)
            im = ax.imshow(v, origin="lower", aspect="auto", cmap=cmap, interpolation="nearest",
                           extent=_extent(tz, tx), norm=norm,
                           vmin=None if norm is not None else (0 if name in _UNIT or name in _GAP_TOP else None),
                           vmax=None if norm is not None else (1 if name in _UNIT else _GAP_TOP.get(name)))
            cb = fig.colorbar(im, ax=ax, shrink=0.85)
            if name == "largest_period" and norm is not None:
                ticks = np.arange(int(np.nanmin(v)), int(np.nanmax(v)) + 1)
                cb.set_ticks(ticks[:: max(1, len(ticks) // 10)])
            cb.set_label(title.split("\n")[0].split(": ")[-1], fontsize=8)
            if float(G) == 90:
                # the paper's protocols, where they are grid points (a circle between points would mislead)
                on = [p for p in PAPER_PROTOCOLS if np.isclose(tz, p[0]).any() and np.isclose(tx, p[1]).any()]
                for n, p in enumerate(on):
                    ax.plot(*p, marker="o", mfc="none", mec="red", ms=7, mew=1.5, ls="none",
                            label="the paper's protocols" if n == 0 else None)
                if on and r == 0 and c == 0:
                    ax.legend(loc="lower left", fontsize=7, framealpha=0.8)
            ax.set_xlabel("theta_z (degrees)")
            ax.set_ylabel("theta_x (degrees)")
            note = "\n(white: no cell within the limits)" if name.startswith("largest_") else \
                "\n(white: no island, or single-axis)" if name.startswith("fl_") else ""
            ax.set_title(f"{title}, G = {float(G):g} deg{note}", fontsize=9)
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig
