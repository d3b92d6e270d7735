"""Plots: residence-time distributions, residence against island size, itineraries.

All functions take an optional matplotlib ``ax`` and return it; matplotlib is
imported only when they are called.  Bottom views show ``x`` (horizontal)
against ``z`` (vertical), as seen from below the tumbler.

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> from pwi_geom import Protocol
>>> from diffusion import run_study, SequentialExecutor
>>> from diffusion.plotting import plot_residence_distribution
>>> res = run_study(Protocol(57, 57), 0.0, tracers=20, iterations=40, seed=1,
...                 executor=SequentialExecutor(), progress=False)
>>> ax = plot_residence_distribution(res.stats)
"""

from __future__ import annotations

import numpy as np
from pwi_geom import renamed

__all__ = ["region_itinerary", "plot_residence_distribution", "plot_scaling", "plot_itinerary", "itinerary"]

SET_COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]


def _ax(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 4))
    return ax


def plot_residence_distribution(stats, ax=None, kind: str = "all"):
    """Survival function ``P(T >= t)`` of the sojourn lengths of every island
    set, log scale (censored sojourns are counted as surviving up to their
    censoring time: Kaplan--Meier)."""
    ax = _ax(ax)
    for s, name in enumerate(stats.names):
        L, h, hc = stats.distribution(s, kind)
        n = h.sum() + hc.sum()
        if n == 0:
            continue
        at_risk = n - np.concatenate([[0], np.cumsum(h + hc)[:-1]])
        with np.errstate(divide="ignore", invalid="ignore"):
            haz = np.where(at_risk > 0, h / at_risk, 0.0)
        surv = np.cumprod(1 - haz)
        # survival just before t: P(T >= t)
        before = np.concatenate([[1.0], surv[:-1]])
        keep = (L >= 1) & (at_risk > 0)
        r = stats.residence(s, kind)
        ax.step(L[keep], before[keep], where="post", color=SET_COLORS[s % len(SET_COLORS)],
                label=f"{name} (period {stats.periods[s]}): mean {r['mean']:.3g}, n = {r['n']}")
    ax.set_yscale("log")
    ax.set_xlabel("residence time t (iterations)")
    ax.set_ylabel("P(T >= t)")
    ax.legend(fontsize=8)
    return ax


def plot_scaling(scaling, ax=None, *, reference=None):
    """Mean residence against ``size_R/d`` (island size over the rms kick,
    both in units of R) with 95 % intervals, the fitted power law, the
    diffusive estimate ``(size_R/d)^2`` and, if given, a horizontal
    ``reference = (value, label)`` line (e.g. a published estimate)."""
    ax = _ax(ax)
    pts = [p for p in scaling["points"] if p["n_sojourns"] > 0 and p["diameter"] > 0]
    if pts:
        x = np.array([p["size_R"] / p["diameter"] for p in pts])
        y = np.array([p["mean_residence"] for p in pts])
        lo = np.array([p["ci95"][0] for p in pts])
        hi = np.array([p["ci95"][1] for p in pts])
        ax.errorbar(x, y, yerr=[y - lo, np.where(np.isfinite(hi), hi - y, 0)], fmt="o", label="simulation")
        xx = np.geomspace(x.min() / 1.3, x.max() * 1.3, 50)
        ax.plot(xx, xx ** 2, "k--", label="diffusive estimate (size/d)^2")
        f = scaling.get("fit")
        if f:
            ax.plot(xx, f["prefactor"] * xx ** f["exponent"], "C1-",
                    label=f"fit {f['prefactor']:.3g} (size/d)^{f['exponent']:.2f} +- {f['exponent_err']:.2f}")
    if reference is not None:
        value, text = reference
        ax.axhline(value, color="gray", lw=0.8, label=text)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("island size / d")
    ax.set_ylabel("mean residence time (iterations)")
    ax.legend(fontsize=8)
    return ax


@renamed(n_iter="iterations")
def region_itinerary(protocol, eps, start, iterations: int, seed: int, index: int = 0, regions=None, **model_kw):
    """Positions (N + 1, 3) and member labels (N + 1,) of one tracer: tracer
    ``index`` of the run ``seed`` (the same stream as in :func:`~diffusion.run_study`)."""
    n_iter = iterations
    from .langevin import StochasticModel, TracerState
    from .membership import RegionSet

    model = StochasticModel(protocol, eps, **model_kw)
    st = TracerState.at(np.asarray(start, float).reshape(1, 3), seed=seed, start=index)
    pos = np.empty((n_iter + 1, 3))
    pos[0] = st.positions[0]
    for t in range(1, n_iter + 1):
        model.advance(st, 1)
        pos[t] = st.positions[0]
    labels = None
    if regions is not None:
        rs = regions if isinstance(regions, RegionSet) else RegionSet(regions)
        labels = rs.classify(pos)
    return pos, labels


def plot_itinerary(positions, labels, regions, ax=None, lines: bool = True):
    """Bottom view of a tracer's stroboscopic positions coloured by island set
    (outside: black), with the regions' boundaries, as in the paper's Fig. 1b."""
    from .membership import RegionSet, region_disc

    ax = _ax(ax)
    rs = regions if isinstance(regions, RegionSet) else RegionSet(regions)
    pos = np.asarray(positions, float)
    u = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    setlab = rs.set_labels(labels)
    t = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8)
    for m, r in enumerate(rs.regions):
        col = SET_COLORS[rs.set_of[m] % len(SET_COLORS)]
        b = None
        if hasattr(r, "boundary_float"):
            b = np.asarray(r.boundary_float())
        else:
            d = region_disc(r)
            if d is not None:
                c, rho = d
                a = np.cross(c, [0.0, 1.0, 0.0] if abs(c[1]) < 0.9 else [1.0, 0.0, 0.0])
                a /= np.linalg.norm(a)
                bb = np.cross(c, a)
                b = np.cos(rho) * c + np.sin(rho) * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * bb)
        if b is not None and len(b):
            ax.plot(b[:, 0], b[:, 2], color=col, lw=1.0)
    if lines:
        ax.plot(u[:, 0], u[:, 2], color="0.8", lw=0.4, zorder=1)
    for s in range(-1, rs.n_sets):
        k = setlab == s
        if np.any(k):
            col = "k" if s < 0 else SET_COLORS[s % len(SET_COLORS)]
            name = "outside" if s < 0 else rs.names[s]
            ax.scatter(u[k, 0], u[k, 2], s=10, color=col, zorder=2, label=f"{name}: {int(k[1:].sum())}")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("z")
    ax.legend(fontsize=8, loc="upper right")
    return ax




def itinerary(*args, **kwargs):
    """Deprecated name of :func:`region_itinerary` (renamed in tumbler 0.2;
    :func:`pwi_geom.itinerary` is the sequence of pieces of the map)."""
    import warnings

    warnings.warn("diffusion.plotting.itinerary is deprecated, use 'region_itinerary' (renamed in tumbler 0.2)",
                  DeprecationWarning, stacklevel=2)
    return region_itinerary(*args, **kwargs)
