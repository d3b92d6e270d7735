"""Regenerate the paper's figures from the models: the ``tumbler reproduce`` job.

Every panel of the paper (Zaman et al. 2018, ``seed-paper.tex``) that a model
of this project computes is one entry of :data:`PANELS`; each entry names the
models it needs, draws one PNG (or GIF for the SI videos) and returns the
numbers behind it together with the paper's statement those numbers can be
checked against.  A panel whose model has not been implemented yet is
reported as ``not available: <reason>`` in ``summary.md``/``summary.json``;
nothing is ever drawn in its place.

Conventions of the pictures (the paper's): bottom views, i.e. the lower
hemisphere seen from below, which is the ``(x, z)`` plane with ``x`` to the
right and ``z`` up; "blue" tracers are seeded on the U cut (PWI) or on the
flowing-layer boundary (FL) before the first rotation, "red" ones after the
first half iteration.  Cell labels follow the map: ``A2 = f(A1)``,
``A3 = f(A2)``; orbits are lettered by decreasing cell area.

Examples
--------
>>> from tumbler.reproduce import resolve_names
>>> resolve_names(["fig2"])
['fig2a', 'fig2b', 'fig2c', 'fig2d']
>>> resolve_names(["fig9"])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: unknown figure 'fig9'; accepted names: all, ed1, ..., fig1d, ..., videos
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
import platform
import string
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from pwi_geom.io import atomic_write, atomic_write_text, dumps_json
from pwi_geom.io import save_figure as _save_figure

from .paper import PAPER_ESTIMATE_5757, PAPER_EXPERIMENTS

__all__ = ["Settings", "Panel", "PANELS", "GROUPS", "resolve_names", "reproduce",
           "model_available", "bottom_view"]


# --------------------------------------------------------------------------------------
# settings
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """Parameters of one reproduce run.

    The full run uses the paper's parameters where the paper states them
    (10,000 PWI iterations, 500 FL iterations, eps = 0.15, the eps series
    0..0.20, r = 0.9, 500-iteration experiments); tracer counts, which the
    paper does not state, are chosen so that the pictures are dense.
    ``quick`` divides the counts so the whole run takes a few minutes.
    """

    quick: bool = False
    pwi_seeds: int = 2000          #: seeds per cut for the sampled exceptional set
    pwi_iterations: int = 10000    #: paper: 10,000 iterations
    raster: int = 900              #: pixels per side of the sampled exceptional-set image
    exact_arc_iterations: int = 200  #: exact arcs f^k(cut), k <= this (their number grows ~ k^2)
    max_period: int = 30           #: exact cell search: periods 1..max_period
    min_area: float = 1e-5         #: exact cell search: complete above this area (sr)
    fl_seeds: int = 2000           #: FL tracers per colour
    fl_iterations: int = 500       #: paper: 500 iterations
    eps: float = 0.15              #: paper: eps = 0.15
    eps_series: tuple = (0.0, 0.05, 0.10, 0.15, 0.20)
    radius: float = 0.9            #: paper: seeds on the r = 0.9 shell
    island_max_period: int = 4     #: FL islands: periods searched
    island_grid: int = 6000        #: FL islands: scan points
    residence_tracers: int = 2000  #: residence study: tracers per protocol
    residence_iterations: int = 5000
    virtual_repeats: int = 500     #: repeats of each of the paper's experiments
    experiment_iterations: int = 500
    experiment_runs: int = 2
    video_frames_per_action: int = 12
    video_iterations: int = 3      #: paper: three iterations in each SI video
    seed: int = 20180101

    @classmethod
    def for_mode(cls, quick: bool) -> "Settings":
        if not quick:
            return cls(quick=False)
        return cls(quick=True, pwi_seeds=300, pwi_iterations=1000, raster=600, exact_arc_iterations=40, max_period=16,
                   min_area=1e-4, fl_seeds=200, fl_iterations=150, video_frames_per_action=6,
                   island_grid=3000, residence_tracers=300, residence_iterations=1500,
                   virtual_repeats=100)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["eps_series"] = list(self.eps_series)
        return d


# --------------------------------------------------------------------------------------
# model availability
# --------------------------------------------------------------------------------------
def model_available(spec: str) -> str | None:
    """``None`` if ``"package[.module].attr"`` can be imported, else why not.

    >>> model_available("pwi_geom.cells.find_cells") is None
    True
    >>> model_available("pwi_geom.no_such_thing")
    'pwi_geom.no_such_thing is not implemented yet'
    """
    parts = spec.split(".")
    for k in range(len(parts), 0, -1):
        modname = ".".join(parts[:k])
        try:
            obj = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name and not modname.startswith(exc.name) and exc.name != modname:
                return f"{modname} cannot be imported ({exc})"
            continue
        except ImportError as exc:  # pragma: no cover
            return f"{modname} cannot be imported ({exc})"
        for a in parts[k:]:
            if not hasattr(obj, a):
                return f"{spec} is not implemented yet"
            obj = getattr(obj, a)
        return None
    return f"package {parts[0]} cannot be imported"


def _missing(needs) -> str | None:
    reasons = [r for r in (model_available(s) for s in needs) if r]
    return "; ".join(reasons) if reasons else None


# --------------------------------------------------------------------------------------
# atomic output
# --------------------------------------------------------------------------------------
def save_figure(fig, path: Path, **kw) -> Path:
    """Save a matplotlib figure atomically (:func:`pwi_geom.save_figure`)."""
    _save_figure(fig, path, **kw)
    return path


def write_text(path: Path, text: str) -> Path:
    atomic_write_text(path, text)
    return path


def _new_figure(ncols=1, nrows=1, size=4.2):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size * ncols, size * nrows), dpi=110)
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(nrows, ncols, i + 1) for i in range(nrows * ncols)]
    return fig, axes


# --------------------------------------------------------------------------------------
# drawing helpers (bottom view)
# --------------------------------------------------------------------------------------
def bottom_view(points) -> np.ndarray:
    """Project points of the bed to the bottom view: ``(x, z)``.

    Seen from below (looking along ``+y``) with ``x`` to the right, ``z``
    points up on the page, so the bottom view is the plain ``(x, z)`` plane.

    >>> bottom_view([[0.6, -0.8, 0.0], [0.0, -0.6, 0.8]]).tolist()
    [[0.6, 0.0], [0.0, 0.8]]
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    return p[:, [0, 2]]


def _frame(ax, title):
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


def _cut_seeds(normal, n):
    """``n`` points on the half great circle ``normal . p = 0, y <= 0``."""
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
    ``j``).  Uses the float map :func:`pwi_geom.forward` (one step at a time).
    """
    from pwi_geom import action_map

    def _act(which, pts):
        return action_map(pts, protocol, which, validate=False)

    U, W = protocol.actions
    blue = _cut_seeds(U.cut_normal, n_seeds) if not U.identity else np.zeros((0, 3))
    red = _cut_seeds(W.cut_normal, n_seeds) if not W.identity else np.zeros((0, 3))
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


def _raster_coverage(blue, red):
    """Fraction of the disc's pixels hit by either colour (the paper's
    sampled, resolution-dependent coverage; area weighted as seen from below)."""
    n = blue.shape[0]
    c = (np.arange(n) + 0.5) / n * 2 - 1
    X, Z = np.meshgrid(c, c)
    inside = X ** 2 + Z ** 2 < 1
    return float(np.count_nonzero((blue | red) & inside) / np.count_nonzero(inside))


def _draw_raster(ax, blue, red):
    n = blue.shape[0]
    img = np.ones((n, n, 4))
    img[..., 3] = 0.0
    img[blue] = (0.12, 0.32, 0.85, 1.0)
    img[red] = (0.85, 0.15, 0.12, 1.0)
    img[blue & red] = (0.45, 0.2, 0.55, 1.0)
    ax.imshow(img, origin="lower", extent=(-1, 1, -1, 1), interpolation="nearest")


def order_orbits(protocol, cells):
    """Group cells by orbit, each orbit in map order (``f`` of item i is item
    i+1), orbits sorted by decreasing area; returns ``[(letter, [cells])]``."""
    from pwi_geom import forward

    by_orbit: dict[int, list] = {}
    for c in cells:
        by_orbit.setdefault(c.orbit, []).append(c)
    ordered = []
    for orb, cs in by_orbit.items():
        seq = [cs[0]]
        rest = cs[1:]
        while rest:
            nxt = forward(seq[-1].center_float, protocol, 1)
            hit = [c for c in rest if c.contains(nxt)[0]]
            if not hit:  # float failure near a tiny cell: keep the found order
                seq.extend(rest)
                break
            seq.append(hit[0])
            rest.remove(hit[0])
        ordered.append(seq)
    ordered.sort(key=lambda s: (-s[0].area_float, s[0].period, s[0].orbit))
    letters = string.ascii_uppercase
    return [(letters[i] if i < 26 else f"O{i}", s) for i, s in enumerate(ordered)]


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


# --------------------------------------------------------------------------------------
# panels
# --------------------------------------------------------------------------------------
@dataclass
class Panel:
    """One panel of the paper.

    ``make(ctx, out_dir) -> dict`` draws the panel and returns
    ``{"files": [...], "numbers": {...}, "claims": [...]}``.
    """

    name: str
    title: str
    protocol: tuple
    needs: tuple
    make: Callable | None
    caption: str = ""


@dataclass
class Context:
    settings: Settings
    progress: Callable = lambda msg: None
    cache: dict = field(default_factory=dict)

    def protocol(self, tz, tx):
        from pwi_geom import Protocol

        return Protocol(tz, tx)

    def cells(self, tz, tx):
        """Exact cells (cached per protocol)."""
        key = ("cells", tz, tx)
        if key not in self.cache:
            from pwi_geom import find_cells

            s = self.settings
            self.progress(f"exact cells of ({tz}, {tx}): periods <= {s.max_period}, "
                          f"area >= {s.min_area:g} sr")
            t0 = time.perf_counter()
            cs = find_cells(self.protocol(tz, tx), max_period=s.max_period, min_area=s.min_area)
            self.cache[key] = (cs, time.perf_counter() - t0)
        return self.cache[key][0]

    def exceptional(self, tz, tx):
        key = ("exc", tz, tx)
        if key not in self.cache:
            s = self.settings
            p = self.protocol(tz, tx)
            self.progress(f"sampled exceptional set of ({tz}, {tx}): {s.pwi_seeds} seeds per cut, "
                          f"{s.pwi_iterations} iterations")
            last = [time.perf_counter()]

            def tick(k, n):
                now = time.perf_counter()
                if now - last[0] > 5:
                    last[0] = now
                    self.progress(f"  ({tz}, {tx}) iteration {k}/{n}")

            self.cache[key] = sampled_exceptional_set(p, s.pwi_seeds, s.pwi_iterations, s.raster, tick)
        return self.cache[key]


def _cells_numbers(ctx, tz, tx):
    """The numbers behind a PWI panel: every exact cell, grouped by orbit."""
    from pwi_geom import coverage_upper

    s = ctx.settings
    p = ctx.protocol(tz, tx)
    cells = ctx.cells(tz, tx)
    orbits = []
    for letter, seq in order_orbits(p, cells):
        c0 = seq[0]
        orbits.append({
            "label": letter, "period": c0.period, "n_cells": len(seq), "shape": c0.shape,
            "area_sr_each": c0.area_float, "area_sr_interval_each": list(c0.area_interval),
            "radius_deg": c0.radius_deg, "rotation_deg": c0.rotation_deg,
            "rotation_order": c0.rotation_order,
            "centers_bottom_view": [[round(float(v), 6) for v in bottom_view(c.center_float)[0]]
                                    for c in seq],
        })
    total_lo = sum(c.area_interval[0] for c in cells)
    total_hi = sum(c.area_interval[1] for c in cells)
    return {
        "protocol": [tz, tx],
        "search": {"max_period": s.max_period, "min_area_sr": s.min_area,
                   "complete": f"every cell of period <= {s.max_period} and area >= {s.min_area:g} sr",
                   "seconds": round(ctx.cache[("cells", tz, tx)][1], 3)},
        "n_cells": len(cells),
        "n_orbits": len(orbits),
        "cells_area_fraction_interval": [total_lo / (2 * math.pi), total_hi / (2 * math.pi)],
        "coverage_upper_bound": coverage_upper(cells),
        "orbits": orbits,
    }


def _claim(figure, statement, computed, verdict):
    """A paper statement next to what the models computed.

    ``verdict``: True (consistent), False (contradicted) or None (qualitative;
    the reader judges from ``computed``)."""
    return {"figure": figure, "paper": statement, "computed": computed,
            "verdict": {True: "consistent", False: "CONTRADICTED", None: "qualitative"}[verdict]}


def _pwi_claims(name, tz, tx, nums, ctx):
    orbits = nums["orbits"]
    out = []
    if not orbits:
        return [_claim(name, "PWI cells", f"no cell of period <= {nums['search']['max_period']} "
                       f"and area >= {nums['search']['min_area_sr']:g} sr", None)]
    big = orbits[0]
    if (tz, tx) == (57, 57):
        top = [o for o in orbits if abs(o["area_sr_each"] - big["area_sr_each"]) <= 1e-9]
        ok = len(top) == 2 and all(o["period"] == 3 and o["n_cells"] == 3 for o in top)
        out.append(_claim(name, "Fig. 1d: the largest PWI cells are two sets of period-3 cells "
                                "(A1-A3, B1-B3)",
                          f"largest cells: {sum(o['n_cells'] for o in top)} cells in {len(top)} orbit(s) "
                          f"of period(s) {sorted({o['period'] for o in top})}, "
                          f"{big['area_sr_each']:.6f} sr each; next largest: "
                          + (f"period {orbits[len(top)]['period']}, {orbits[len(top)]['area_sr_each']:.6f} sr"
                             if len(orbits) > len(top) else "none"), ok))
    elif (tz, tx) == (90, 90):
        lo, hi = nums["cells_area_fraction_interval"]
        ok = lo <= 1 + 1e-12 and hi >= 1 - 1e-12 and all(o["period"] == 2 for o in orbits)
        out.append(_claim(name, "Fig. 2c: trivial period-2 rearrangement of the entire domain",
                          f"{nums['n_cells']} cells of period(s) {sorted({o['period'] for o in orbits})} "
                          f"cover a fraction [{lo:.15f}, {hi:.15f}] of the hemisphere; "
                          f"f^p on each cell has order {big['rotation_order']} "
                          "(the period is that of the cells as sets)", ok))
    elif (tz, tx) in ((75, 60), (45, 45)):
        ref = _cells_numbers(ctx, 57, 57)["orbits"]
        ref_big = ref[0]["area_sr_each"] if ref else float("nan")
        frac = nums["cells_area_fraction_interval"][1]
        stmt = ("Fig. 3c: a mostly mixed domain with a few small cells" if (tz, tx) == (75, 60) else
                "Fig. 4d: no large cells; an arrowhead pattern of multiple small cells")
        out.append(_claim(name, stmt,
                          f"{nums['n_cells']} cells in {nums['n_orbits']} orbits, covering at most "
                          f"{100 * frac:.2f}% of the hemisphere; largest cell {big['area_sr_each']:.6f} sr "
                          f"(period {big['period']}) = {big['area_sr_each'] / ref_big:.3f} x the (57, 57) "
                          "period-3 cell", None))
    return out


def _pwi_panel(name, tz, tx, caption):
    def make(ctx, out_dir):
        from pwi_geom import exceptional_set, plot_exceptional  # noqa: F401  (the models used)

        p = ctx.protocol(tz, tx)
        cells = ctx.cells(tz, tx)
        blue, red = ctx.exceptional(tz, tx)
        s = ctx.settings
        ctx.progress(f"exact exceptional arcs of ({tz}, {tx}): {s.exact_arc_iterations} iterations")
        ex = exceptional_set(p, s.exact_arc_iterations)
        fig, (ax, ax2) = _new_figure(2)
        _draw_raster(ax, blue, red)
        draw_cells(ax, p, cells)
        _frame(ax, f"{name}: PWI ({tz}°, {tx}°), eps = 0: paper's method\n"
                   f"{s.pwi_iterations} iterations of seeds on the cuts (float)")
        plot_exceptional(ax2, ex["blue"], "tab:blue", lw=0.25)
        plot_exceptional(ax2, ex["red"], "tab:red", lw=0.25)
        draw_cells(ax2, p, cells)
        _frame(ax2, f"exact arcs f^k(cuts), k <= {s.exact_arc_iterations}, and exact cells\n"
                    f"(periods <= {s.max_period}, area >= {s.min_area:g} sr)")
        ax2.set_xlabel("")
        ax2.set_ylabel("")
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        nums = _cells_numbers(ctx, tz, tx)
        nums["exact_arcs"] = {"iterations": s.exact_arc_iterations, "blue": len(ex["blue"]),
                              "red": len(ex["red"])}
        nums["sampled_coverage"] = {
            "value": _raster_coverage(blue, red),
            "note": (f"fraction of {s.raster}x{s.raster} bottom-view pixels hit after "
                     f"{s.pwi_iterations} iterations of {s.pwi_seeds} seeds per cut; depends on "
                     "resolution and iterations (the paper's metric); compare the exact bound "
                     "coverage_upper_bound"),
        }
        return {"files": [path.name], "numbers": nums, "claims": _pwi_claims(name, tz, tx, nums, ctx)}

    return Panel(name, f"PWI exceptional set and cells, ({tz}, {tx})", (tz, tx),
                 ("pwi_geom.forward", "pwi_geom.find_cells", "pwi_geom.exceptional_set",
                  "pwi_geom.plot_exceptional"), make, caption)


# ---- flowing-layer (eps > 0) panels ---------------------------------------------------
FL_NEEDS = ("flowing_layer.fl_map", "flowing_layer.flow", "flowing_layer.in_layer")


def fl_seeds(eps, n, radius=0.9):
    """``n`` points on the intersection of the layer boundary ``y = -delta``
    with the shell ``|p| = radius`` (the paper's seeding curve).

    With ``delta = eps sqrt(1 - s)``, ``s = x^2 + z^2``: ``s + eps^2 (1 - s) =
    radius^2``, a horizontal circle.

    >>> p = fl_seeds(0.15, 4)
    >>> bool(np.allclose(np.linalg.norm(p, axis=1), 0.9))
    True
    """
    s = (radius ** 2 - eps ** 2) / (1 - eps ** 2)
    if s <= 0:
        raise ValueError(f"eps = {eps} is too large for seeds on the r = {radius} shell")
    y = -eps * math.sqrt(1 - s)
    phi = (np.arange(n) + 0.5) * 2 * np.pi / n
    return np.stack([math.sqrt(s) * np.cos(phi), np.full(n, y), math.sqrt(s) * np.sin(phi)], axis=1)


def fl_section(protocol, eps, n_seeds, n_iter, radius=0.9, progress=None):
    """Stroboscopic (Poincare) section of the FL model, the paper's way.

    Blue tracers start on :func:`fl_seeds` at time 0, red ones at time 1/2
    (they are moved by W, then by full iterations); both are recorded at the
    ends of iterations ``1 .. n_iter``, with ``flowing_layer.fl_map`` (the
    closed form of each action).  Returns ``(blue, red)``, arrays of shape
    ``(n_iter, n_seeds, 3)``.
    """
    import flowing_layer as fl

    seeds = fl_seeds(eps, n_seeds, radius)
    blue = seeds.copy()
    if protocol.actions[1].identity:
        red = seeds.copy()
    else:
        red = fl.flow(seeds, protocol, "W", eps, protocol.actions[1].theta)
    out_b = np.empty((n_iter, n_seeds, 3))
    out_r = np.empty((n_iter, n_seeds, 3))
    for k in range(n_iter):
        blue = fl.fl_map(blue, protocol, eps, 1)
        if k > 0:  # red is at time 1 after W alone
            red = fl.fl_map(red, protocol, eps, 1)
        out_b[k], out_r[k] = blue, red
        if progress is not None and k % 50 == 0:
            progress(k, n_iter)
    return out_b, out_r


def _hits(pts, raster, view="bed"):
    """Boolean bottom-view image: ``bed`` projects radially to the unit
    hemisphere, ``layer`` shows the planar layer's ``(x, z)`` directly."""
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


def _empty_fraction(hit_img, cell):
    """Fraction of the pixels inside (the bottom view of) a PWI cell that no
    tracer hit: near 1 while the cell is an island, near 0 once it mixes."""
    n = hit_img.shape[0]
    c = (np.arange(n) + 0.5) / n * 2 - 1
    X, Z = np.meshgrid(c, c)
    inside_disc = X ** 2 + Z ** 2 < 1
    Y = -np.sqrt(np.clip(1 - X ** 2 - Z ** 2, 0, None))
    pts = np.stack([X[inside_disc], Y[inside_disc], Z[inside_disc]], axis=1)
    m = cell.contains(pts)
    if not np.any(m):
        return float("nan")
    return float(1 - np.count_nonzero(hit_img[inside_disc][m]) / np.count_nonzero(m))


VANISH_THRESHOLD = 0.05
"""A PWI cell counts as vanished at eps when less than this share of it is
tracer-free (see :func:`indicator_raster`)."""


def _disc_empty(img):
    n = img.shape[0]
    c = (np.arange(n) + 0.5) / n * 2 - 1
    X, Z = np.meshgrid(c, c)
    inside = X ** 2 + Z ** 2 < 1
    return float(1 - np.count_nonzero(img & inside) / np.count_nonzero(inside))


def _section(ctx, tz, tx, eps):
    key = ("fl", tz, tx, float(eps))
    if key not in ctx.cache:
        s = ctx.settings
        ctx.progress(f"FL section of ({tz}, {tx}), eps = {eps:g}: {s.fl_seeds} seeds per colour, "
                     f"{s.fl_iterations} iterations")
        b, r, sec = _fl_section_any(ctx.protocol(tz, tx), eps, s.fl_seeds, s.fl_iterations, s.radius)
        ctx.cache[key] = (b, r)
        ctx.cache[("flsec",) + key[1:]] = sec
    return ctx.cache[key]


def _islands(ctx, tz, tx, eps):
    """``flowing_layer.find_islands`` (cached), or None if not available."""
    if model_available("flowing_layer.find_islands") is not None:
        return None
    key = ("isl", tz, tx, float(eps))
    if key not in ctx.cache:
        import flowing_layer as fl

        s = ctx.settings
        ctx.progress(f"FL islands of ({tz}, {tx}), eps = {eps:g}: periods <= {s.island_max_period}")
        ctx.cache[key] = fl.find_islands(ctx.protocol(tz, tx), eps, max_period=s.island_max_period,
                                         radius=s.radius, grid=s.island_grid)
    return ctx.cache[key]


def _island_orbits(islands):
    """Elliptic island orbits with a measured area, largest first."""
    orbs: dict = {}
    for i in islands:
        if i.kind == "elliptic" and i.area > 0:
            orbs.setdefault(i.orbit, []).append(i)
    out = []
    for k, members in orbs.items():
        members.sort(key=lambda i: i.member)
        out.append({"orbit": int(k), "period": int(members[0].period), "n_members": len(members),
                    "area_sr_each": float(np.mean([m.area for m in members])),
                    "radius_deg_each": float(np.degrees(np.mean([m.radius for m in members]))),
                    "rotation_deg": members[0].rotation_deg,
                    "centers_bottom_view": [[round(float(v), 5) for v in bottom_view(m.center /
                                            np.linalg.norm(m.center))[0]] for m in members]})
    out.sort(key=lambda o: (-o["area_sr_each"], o["period"]))
    n_hyp = len({i.orbit for i in islands if i.kind != "elliptic"})
    return out, n_hyp


def _draw_islands(ax, islands, color="k"):
    for i in islands:
        if i.kind == "elliptic" and i.boundary is not None and len(i.boundary) >= 3:
            u = i.boundary / np.linalg.norm(i.boundary, axis=1)[:, None]
            xy = bottom_view(np.vstack([u, u[:1]]))
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=0.9)


def _fl_section_any(protocol, eps, n_seeds, n_iter, radius):
    """``flowing_layer.poincare_section`` when it exists (its index 0 holds the
    seeds, dropped here), else :func:`fl_section`; float64 ``(n_iter, n, 3)``."""
    import flowing_layer as fl

    if hasattr(fl, "poincare_section"):
        sec = fl.poincare_section(protocol, eps, radius=radius, tracers=n_seeds, iterations=n_iter)
        blue, red = sec
        return np.asarray(blue[1:], dtype=float), np.asarray(red[1:], dtype=float), sec
    return fl_section(protocol, eps, n_seeds, n_iter, radius) + (None,)


def indicator_raster(n_points):
    """Resolution of the emptiness indicator: about 8 points per pixel if the
    points were spread uniformly over the disc, so that an empty pixel means
    avoided, not unsampled (between 24 and 300 pixels per side)."""
    return int(min(300, max(24, math.sqrt(n_points / (8 * math.pi / 4)))))


def _island_numbers(ctx, tz, tx, pts_or_img):
    """Emptiness of the cells of the largest PWI orbits in a section: points
    (rasterised at :func:`indicator_raster`) or a boolean image."""
    p = ctx.protocol(tz, tx)
    if isinstance(pts_or_img, np.ndarray) and pts_or_img.dtype == bool:
        img = pts_or_img
    else:
        pts = np.asarray(pts_or_img, float).reshape(-1, 3)
        img = _hits(pts, indicator_raster(len(pts)))
    out = []
    for letter, seq in order_orbits(p, ctx.cells(tz, tx))[:4]:
        fr = [_empty_fraction(img, c) for c in seq]
        out.append({"orbit": letter, "period": seq[0].period, "pwi_area_sr_each": seq[0].area_float,
                    "empty_fraction_per_cell": [round(x, 4) for x in fr],
                    "empty_fraction_mean": float(np.nanmean(fr)) if fr else float("nan")})
    return out


_EMPTY_NOTE = ("empty fraction: share of the bottom-view pixels of each exact PWI cell that no "
               "tracer hit, on a raster with about 8 tracer points per pixel on average "
               "(1: the whole cell is avoided, 0: it is mixed).  A sampled indicator, not the "
               "islands themselves: FL islands shrink and drift away from the PWI cells, and the "
               "value depends on tracer count and iterations")


_FL_STATEMENTS = {
    (57, 57): ("Fig. 1c: at eps = 0.15 the FL model mixes everywhere except in two sets of period-3 "
               "regions (A1-A3, B1-B3)", lambda o: len(o) >= 2 and o[0]["period"] == o[1]["period"] == 3
               and all(x["period"] != 3 or x in o[:2] for x in o) and all(x["n_members"] == 3 for x in o[:2])),
    (90, 90): ("Fig. 2b: two sets of period-2 non-mixing regions (A1-A2, B1-B2)",
               lambda o: len(o) >= 2 and o[0]["period"] == o[1]["period"] == 2),
    (75, 60): ("Fig. 3b: tracers are mixed throughout the domain (no non-mixing region)",
               lambda o: all(x["area_sr_each"] < 1e-3 for x in o)),
    (45, 45): ("Fig. 4c: two thin sets of period-3 islands (red and blue fingers)",
               lambda o: len(o) >= 2 and o[0]["period"] == o[1]["period"] == 3),
}


def _fl_island_claims(name, tz, tx, eps, orbits, n_hyp):
    st = _FL_STATEMENTS.get((tz, tx))
    if st is None:
        return []
    desc = "; ".join(f"period {o['period']} x {o['n_members']}, {o['area_sr_each']:.4f} sr each"
                     for o in orbits) or "none"
    return [_claim(name, st[0], f"flowing_layer.find_islands at eps = {eps:g}: elliptic islands "
                                f"(largest first): {desc}; {n_hyp} hyperbolic orbits", bool(st[1](orbits)))]


def _fl_claims(name, tz, tx, isl):
    if not isl:
        return []
    fmt = lambda ds: ", ".join(f"{d['orbit']} (period {d['period']}) {d['empty_fraction_mean']:.2f}"
                               for d in ds)
    if (tz, tx) == (57, 57):
        return [_claim(name, "Fig. 1c: at eps = 0.15 the FL model mixes everywhere except in two "
                             "sets of period-3 regions (A1-A3, B1-B3)",
                       f"tracer-free share of the PWI cells: {fmt(isl)}", None)]
    if (tz, tx) == (90, 90):
        return [_claim(name, "Fig. 2b: two sets of period-2 non-mixing regions (A1-A2, B1-B2), "
                             "smaller than the PWI quarters",
                       f"tracer-free share of the PWI period-2 quarters: {fmt(isl)}", None)]
    if (tz, tx) == (75, 60):
        return [_claim(name, "Fig. 3b: tracers mix throughout the domain",
                       f"tracer-free share of the largest PWI cells: {fmt(isl)}", None)]
    if (tz, tx) == (45, 45):
        return [_claim(name, "Fig. 4c: two thin sets of period-3 islands separated by a mixing "
                             "barrier (PWI cells gone at eps = 0.15)",
                       f"tracer-free share of the largest PWI cells: {fmt(isl)}", None)]
    return []


def _fl_panel(name, tz, tx, caption, *, half=False):
    def make(ctx, out_dir):
        from pwi_geom import half_map

        s = ctx.settings
        p = ctx.protocol(tz, tx)
        blue, red = _section(ctx, tz, tx, s.eps)
        if half:
            import flowing_layer as fl

            th = p.actions[0].theta
            blue = fl.flow(blue.reshape(-1, 3), p, "U", s.eps, th)
            red = fl.flow(red.reshape(-1, 3), p, "U", s.eps, th)
        bi, ri = _hits(blue, s.raster), _hits(red, s.raster)
        fig, (ax,) = _new_figure()
        _draw_raster(ax, bi, ri)
        cells = ctx.cells(tz, tx)
        orb = order_orbits(p, cells)[:2]
        islands = _islands(ctx, tz, tx, s.eps)
        barrier = None
        if not half:
            draw_cells(ax, p, [c for _, seq in orb for c in seq], color="0.6", label_orbits=0)
            if islands is not None:
                _draw_islands(ax, islands)
            sec = ctx.cache.get(("flsec", tz, tx, float(s.eps)))
            if (tz, tx) == (45, 45) and sec is not None and \
                    model_available("flowing_layer.find_barrier") is None:
                import flowing_layer as fl

                seed, barrier = fl.find_barrier(sec, iterations=s.fl_iterations)
                if barrier is not None:
                    xy = bottom_view(barrier / np.linalg.norm(barrier, axis=1)[:, None])
                    ax.scatter(xy[:, 0], xy[:, 1], s=1.5, color="0.45", zorder=3)
        when = f"{s.fl_iterations} + 1/2" if half else f"{s.fl_iterations}"
        extra = "" if half else ("\ngrey: PWI cells" + ("; black: FL islands" if islands else "")
                                 + ("; grey dots: barrier orbit" if barrier is not None else ""))
        _frame(ax, f"{name}: FL model ({tz}°, {tx}°), eps = {s.eps:g}, r = {s.radius}\n"
                   f"section after {when} iterations" + extra)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        img = bi | ri
        nums = {"protocol": [tz, tx], "eps": s.eps, "iterations": s.fl_iterations,
                "seeds_per_colour": s.fl_seeds, "half_iteration": half,
                "sampled_coverage": _raster_coverage(bi, ri), "note": _EMPTY_NOTE}
        claims = []
        if not half:
            isl = _island_numbers(ctx, tz, tx, np.concatenate([blue.reshape(-1, 3),
                                                                 red.reshape(-1, 3)]))
            nums["pwi_cells_in_section"] = isl
            if islands is not None:
                orbits, n_hyp = _island_orbits(islands)
                nums["fl_islands"] = {"elliptic_orbits": orbits, "hyperbolic_orbits": n_hyp,
                                      "max_period": s.island_max_period,
                                      "method": "flowing_layer.find_islands"}
                ctx.cache.setdefault("islands", {})[f"({tz}, {tx}), eps = {s.eps:g}"] = nums["fl_islands"]
                claims += _fl_island_claims(name, tz, tx, s.eps, orbits, n_hyp)
            else:
                ctx.cache.setdefault("islands", {})[f"({tz}, {tx}), eps = {s.eps:g}"] = {
                    "indicator": isl, "note": _EMPTY_NOTE}
                claims += _fl_claims(name, tz, tx, isl)
            if barrier is not None:
                nums["barrier_orbit_points"] = int(len(barrier))
                claims.append(_claim(name, "Fig. 4c: a mixing barrier separates the red- and "
                                           "blue-dominated halves", "flowing_layer.find_barrier found "
                                           f"a seed between them; its orbit ({len(barrier)} points) is "
                                           "drawn in grey", None))
        elif len(orb) == 2:
            # the half-iteration swap: U maps the A cells onto the B cells (PWI), and
            # the tracer-free regions of the FL section follow
            moved = {}
            for letter, seq in orb:
                ims = half_map(np.array([c.center_float for c in seq]), p)
                moved[letter] = {L2: int(sum(bool(c2.contains(q[None])[0]) for q in ims for c2 in seq2))
                                 for L2, seq2 in orb}
            both = np.concatenate([blue.reshape(-1, 3), red.reshape(-1, 3)])
            coarse = _hits(both, indicator_raster(len(both)))
            empt = {letter: float(np.nanmean([_empty_fraction(coarse, c) for c in seq]))
                    for letter, seq in orb}
            nums["half_iteration_pwi_centres"] = moved
            nums["empty_fraction_after_half"] = empt
            (a, sa), (b, sb) = orb
            ok = moved[a][b] == len(sa) and moved[b][a] == len(sb)
            if islands is not None:
                import flowing_layer as fl

                io, _ = _island_orbits(islands)
                if len(io) >= 2:
                    by = {o["orbit"]: [i for i in islands if i.orbit == o["orbit"]] for o in io[:2]}
                    (k1, m1), (k2, m2) = by.items()
                    th = p.actions[0].theta
                    ok_fl = True
                    for src, dst in ((m1, m2), (m2, m1)):
                        img_c = fl.flow(np.array([i.center for i in src]), p, "U", s.eps, th)
                        hit = [any(bool(d.contains(q[None])[0]) for d in dst) for q in img_c]
                        ok_fl &= all(hit)
                    nums["fl_half_iteration_swap"] = bool(ok_fl)
                    claims.append(_claim(name, "Fig. 2d (FL): the B islands are the half-period "
                                               "offset of the A islands",
                                         f"U maps every FL island centre of each of the two largest "
                                         f"island orbits into an island of the other: {bool(ok_fl)}",
                                         bool(ok_fl)))
            claims.append(_claim(name, "Fig. 2d: after a further half iteration the A and B "
                                       "non-mixing regions swap",
                                 f"PWI: U maps the {len(sa)} centres of {a} into {b} ({moved[a]}) and "
                                 f"those of {b} into {a} ({moved[b]}); FL tracer-free share of the "
                                 f"cells at 500 + 1/2: {a} {empt[a]:.2f}, {b} {empt[b]:.2f}", ok))
        return {"files": [path.name], "numbers": nums, "claims": claims}

    return Panel(name, f"FL Poincare section{' at + 1/2' if half else ''}, ({tz}, {tx})", (tz, tx),
                 FL_NEEDS + ("pwi_geom.find_cells",), make, caption)


_SERIES_CLAIMS = {
    (57, 57): "Fig. 5a: all PWI cells are gone by eps = 0.20",
    (90, 90): "Fig. 5b: the cells shrink but persist up to eps = 0.20",
    (45, 45): "Fig. 5c: all PWI cells are gone by eps = 0.05; new islands appear for eps >= 0.15",
    (45, 15): "ED Fig. 1c: non-mixing regions become prominent with increasing eps",
}


def _continuation(ctx, tz, tx, eps_list):
    if model_available("flowing_layer.continue_islands") is not None:
        return None
    key = ("cont", tz, tx, tuple(eps_list))
    if key not in ctx.cache:
        import flowing_layer as fl

        s = ctx.settings
        ctx.progress(f"FL island continuation of ({tz}, {tx}) over eps = {eps_list}")
        br = fl.continue_islands(ctx.protocol(tz, tx), list(eps_list), max_period=s.island_max_period,
                                 radius=s.radius, grid=s.island_grid)
        ctx.cache[key] = [{"orbit": int(b["orbit"]), "period": int(b["period"]),
                           "last_alive": b["last_alive"], "vanishes_at": b["vanishes_at"],
                           "vanish_bracket": None if b["vanish_bracket"] is None else
                           [float(x) for x in b["vanish_bracket"]],
                           "area_by_eps": [(pt["eps"], pt["area"]) for pt in b["points"]]}
                          for b in br]
    return ctx.cache[key]


def _series_claims(ctx, name, tz, tx, comp, method, verdict, eps_list, cont):
    out = [_claim(name, _SERIES_CLAIMS[(tz, tx)], (comp or "no PWI cells") + f" ({method})", verdict)]
    if (tz, tx) == (45, 45) and model_available("flowing_layer.find_islands") is None:
        late = [e for e in eps_list if e >= 0.15 - 1e-12]
        found = {}
        for e in late:
            orbits, _ = _island_orbits(_islands(ctx, tz, tx, e))
            found[e] = [(o["period"], round(o["area_sr_each"], 4)) for o in orbits]
        gone = bool(cont) and all(b["vanishes_at"] is not None and b["vanishes_at"] <= 0.05 + 1e-12
                                  for b in cont)
        ok = gone and all(found[e] for e in late)
        out.append(_claim(name, "Fig. 5c: new non-mixing regions appear for eps >= 0.15 (after the "
                                "PWI cells vanished)",
                          f"elliptic FL islands (period, sr each) at eps {late}: {found}; all eps = 0 "
                          f"branches gone by 0.05: {gone}", ok))
    if (tz, tx) == (45, 15) and model_available("flowing_layer.find_islands") is None:
        tot = {}
        per = {}
        for e in [e for e in eps_list if e > 0]:
            orbits, _ = _island_orbits(_islands(ctx, tz, tx, e))
            tot[e] = sum(o["area_sr_each"] * o["n_members"] for o in orbits)
            per[e] = sorted({o["period"] for o in orbits})
        es = sorted(tot)
        ok = bool(es) and tot[es[-1]] > tot[es[0]] and any(4 in v for v in per.values())
        if ok and any(tot[b] < tot[a] for a, b in zip(es, es[1:])):
            ok = None  # grows overall but not monotonically: the reader judges
        out.append(_claim(name, "ED Fig. 1: period-4 non-mixing regions, more prominent with "
                                "increasing eps",
                          "total area of the elliptic FL islands (sr) by eps: "
                          + ", ".join(f"{e:g}: {tot[e]:.4f} (periods {per[e]})" for e in es), ok))
    return out


def _eps_series_panel(name, tz, tx, caption):
    def make(ctx, out_dir):
        s = ctx.settings
        p = ctx.protocol(tz, tx)
        eps_list = list(s.eps_series)
        fig, axes = _new_figure(len(eps_list), size=3.0)
        table = []
        for ax, eps in zip(axes, eps_list):
            if eps == 0:
                bi, ri = ctx.exceptional(tz, tx)
                sub = "PWI, sampled"
                ind = bi | ri
            else:
                b, r = _section(ctx, tz, tx, eps)
                bi, ri = _hits(b, s.raster), _hits(r, s.raster)
                sub = "FL"
                ind = np.concatenate([b.reshape(-1, 3), r.reshape(-1, 3)])
            _draw_raster(ax, bi, ri)
            _frame(ax, f"eps = {eps:g} ({sub})")
            if isinstance(ind, np.ndarray) and ind.dtype == bool:
                disc_img = ind
            else:
                disc_img = _hits(ind, indicator_raster(len(ind)))
            table.append({"eps": eps, "orbits": _island_numbers(ctx, tz, tx, ind),
                          "disc_empty_fraction": _disc_empty(disc_img),
                          "sampled_coverage": _raster_coverage(bi, ri)})
            if eps > 0:
                isl = _islands(ctx, tz, tx, eps)
                if isl is not None:
                    orbits, n_hyp = _island_orbits(isl)
                    _draw_islands(ax, isl)
                    ctx.cache.setdefault("islands", {})[f"({tz}, {tx}), eps = {eps:g}"] = {
                        "elliptic_orbits": orbits, "hyperbolic_orbits": n_hyp,
                        "max_period": ctx.settings.island_max_period,
                        "method": "flowing_layer.find_islands"}
        fig.suptitle(f"{name}: ({tz}°, {tx}°), growing layer thickness (bottom views)", fontsize=10)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        vanish = {}
        for k, (letter, seq) in enumerate(order_orbits(p, ctx.cells(tz, tx))[:4]):
            series = [(row["eps"], row["orbits"][k]["empty_fraction_mean"]) for row in table]
            gone = [e for e, f in series if e > 0 and not f >= VANISH_THRESHOLD]
            vanish[letter] = {"period": seq[0].period, "empty_fraction_by_eps": series,
                              "vanished_at_eps": gone[0] if gone else None}
        cont = _continuation(ctx, tz, tx, eps_list)
        if cont is not None:
            ctx.cache.setdefault("vanish", {})[f"({tz}, {tx})"] = {
                "method": "flowing_layer.continue_islands (Newton continuation of the elliptic "
                          "orbits found at eps = 0, island re-measured at each eps; vanishing eps "
                          "bracketed by bisection)",
                "branches": cont, "indicator": vanish, "indicator_note": _EMPTY_NOTE}
        else:
            ctx.cache.setdefault("vanish", {})[f"({tz}, {tx})"] = {"indicator": vanish,
                                                                  "indicator_note": _EMPTY_NOTE}
        comp = "; ".join(f"{L} (period {v['period']}): tracer-free share "
                         + ", ".join(f"{f:.2f}" for _, f in v["empty_fraction_by_eps"])
                         + f" -> vanished at eps = {v['vanished_at_eps']}" for L, v in vanish.items())
        comp = f"eps = {', '.join(f'{e:g}' for e in eps_list)}: " + comp
        comp += "; tracer-free share of the whole disc: " + ", ".join(
            f"{row['disc_empty_fraction']:.3f}" for row in table)
        verdict = None
        firsts = [v["vanished_at_eps"] for v in vanish.values()]
        method = "sampled indicator, see note"
        if cont:
            # the continuation is the sharper measure: use it for the verdict
            def at(b):
                return None if b["vanishes_at"] is None else (b["vanish_bracket"] or
                                                              (b["last_alive"], b["vanishes_at"]))[1]
            firsts = [at(b) for b in cont]
            comp = "continuation of the eps = 0 elliptic orbits: " + "; ".join(
                f"period {b['period']} orbit {b['orbit']}: alive up to {b['last_alive']}, "
                + ("persists" if b["vanishes_at"] is None else
                   f"vanishes in {tuple(round(x, 4) for x in (b['vanish_bracket'] or (b['last_alive'], b['vanishes_at'])))}")
                for b in cont) + "; indicator: " + comp
            method = "flowing_layer.continue_islands"
        if vanish and (tz, tx) == (57, 57):
            verdict = all(f is not None and f <= 0.20 + 1e-12 for f in firsts)
        elif vanish and (tz, tx) == (90, 90):
            verdict = all(f is None for f in firsts)
        elif vanish and (tz, tx) == (45, 45):
            verdict = all(f is not None and f <= 0.05 + 1e-12 for f in firsts)
        return {"files": [path.name],
                "numbers": {"protocol": [tz, tx], "series": table, "vanishing": vanish,
                            "note": _EMPTY_NOTE},
                "claims": _series_claims(ctx, name, tz, tx, comp, method, verdict, eps_list, cont)}

    return Panel(name, f"eps series, ({tz}, {tx})", (tz, tx), FL_NEEDS + ("pwi_geom.find_cells",),
                 make, caption)


def _views(ctx, tz, tx, n_max):
    """Point cloud of the paper's videos and Fig. 6: the stroboscopic points
    of the blue and red sections (subsampled to ``n_max``), colour per point."""
    s = ctx.settings
    b, r = _section(ctx, tz, tx, s.eps)
    pts = np.concatenate([b.reshape(-1, 3), r.reshape(-1, 3)])
    col = np.concatenate([np.zeros(b.shape[0] * b.shape[1], int), np.ones(r.shape[0] * r.shape[1], int)])
    if len(pts) > n_max:
        idx = np.random.default_rng(s.seed).choice(len(pts), n_max, replace=False)
        pts, col = pts[idx], col[idx]
    return pts, col


def _draw_views(ax_bed, ax_layer, p, pts, col, eps, action, raster):
    import flowing_layer as fl

    lay = np.asarray(fl.in_layer(pts, p, action, eps), dtype=bool)
    bed = ~lay
    _draw_raster(ax_bed, _hits(pts[bed & (col == 0)], raster), _hits(pts[bed & (col == 1)], raster))
    _draw_raster(ax_layer, _hits(pts[lay & (col == 0)], raster, "layer"),
                 _hits(pts[lay & (col == 1)], raster, "layer"))
    return int(lay.sum())


def _views_panel(name, tz, tx, view, caption):
    def make(ctx, out_dir):
        import flowing_layer as fl

        s = ctx.settings
        p = ctx.protocol(tz, tx)
        pts, col = _views(ctx, tz, tx, 60_000 if s.quick else 400_000)
        half = fl.flow(pts, p, "U", s.eps, p.actions[0].theta)
        fig, axes = _new_figure(2)
        counts = {}
        what = "planar flowing layer (x, z)" if view == "layer" else "bed (shell, radial projection)"
        # at an integer time the next action is U, at a half time W
        for ax, q, when, action in ((axes[0], pts, f"{s.fl_iterations}", "U"),
                                    (axes[1], half, f"{s.fl_iterations} + 1/2", "W")):
            lay = np.asarray(fl.in_layer(q, p, action, s.eps), dtype=bool)
            sel = lay if view == "layer" else ~lay
            counts[when] = int(sel.sum())
            _draw_raster(ax, _hits(q[sel & (col == 0)], s.raster, view),
                         _hits(q[sel & (col == 1)], s.raster, view))
            _frame(ax, f"{what}\nafter {when} iterations")
        fig.suptitle(f"{name}: ({tz}°, {tx}°), eps = {s.eps:g}, bottom views", fontsize=10)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        return {"files": [path.name],
                "numbers": {"protocol": [tz, tx], "eps": s.eps, "view": view,
                            "points_shown": counts, "points_total": int(len(pts))}, "claims": []}

    return Panel(name, f"{view} views, ({tz}, {tx}), eps = 0.15", (tz, tx), FL_NEEDS, make, caption)


def _video_panel(name, tz, tx, caption):
    def make(ctx, out_dir):
        import flowing_layer as fl
        from matplotlib.animation import FuncAnimation, PillowWriter

        s = ctx.settings
        p = ctx.protocol(tz, tx)
        pts, col = _views(ctx, tz, tx, 30_000 if s.quick else 200_000)
        raster = min(s.raster, 500)
        cur = pts.copy()
        frames = [(cur.copy(), "U", "t = 0")]
        for it in range(s.video_iterations):
            for k, action in enumerate("UW"):
                act = p.actions[k]
                if act.identity:
                    continue
                h = act.theta / s.video_frames_per_action
                for j in range(s.video_frames_per_action):
                    cur = fl.flow(cur, p, action, s.eps, h)
                    frames.append((cur.copy(), action, f"iteration {it + 1}, {action} "
                                                       f"{j + 1}/{s.video_frames_per_action}"))
        ctx.progress(f"  {name}: rendering {len(frames)} frames")
        fig, (a1, a2) = _new_figure(2, size=3.6)

        def draw(i):
            a1.clear()
            a2.clear()
            q, action, label = frames[i]
            _draw_views(a1, a2, p, q, col, s.eps, action, raster)
            _frame(a1, f"({tz}°, {tx}°) bed, bottom view\n{label}")
            _frame(a2, f"flowing layer of {action}, bottom view\neps = {s.eps:g}")
            return []

        draw(0)
        fig.tight_layout()
        anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
        path = out_dir / f"{name}.gif"
        atomic_write(path, lambda tmp: anim.save(tmp, writer=PillowWriter(fps=8)))
        return {"files": [path.name], "numbers": {"protocol": [tz, tx], "eps": s.eps,
                                                  "frames": len(frames), "points": int(len(pts)),
                                                  "iterations": s.video_iterations}, "claims": []}

    return Panel(name, f"animation, ({tz}, {tx}), eps = 0.15", (tz, tx), FL_NEEDS, make, caption)


# ---- simulated experiments (diffusion) -------------------------------------------------
SIM_NEEDS = ("diffusion.StochasticModel", "diffusion.TracerState", "diffusion.RegionSet",
             "diffusion.DEFAULT_DIAMETER")

_EXPERIMENT = {
    (57, 57, 1): "Fig. 1a (experiment): 500 of 500 iterations in A1-A3",
    (57, 57, 2): "Fig. 1b (experiment): 326 iterations in A, 101 in B, 73 outside",
    (90, 90, 1): "Fig. 2a (experiment): 263 iterations in A1-A2 (37.6 per visit), 46 in B1-B2 "
                 "(11.5 per visit)",
}


def _sim_panel(name, tz, tx, run, caption):
    """A simulated 500-iteration tracer itinerary replacing an experiment.

    Model: the diffusion package's stochastic model, one Gaussian kick of
    rms d per layer pass on the r = 0.9 shell, at the paper's eps = 0.15 with
    the two largest FL island orbits (``flowing_layer.find_islands``) as A and
    B; without the island finder, at eps = 0 with the two largest exact PWI
    orbits.  Run 1 starts at the centre of A1, run 2 at that of B1."""

    def make(ctx, out_dir):
        import diffusion as D

        s = ctx.settings
        p = ctx.protocol(tz, tx)
        islands = _islands(ctx, tz, tx, s.eps)
        if islands is not None:
            eps = s.eps
            io, _ = _island_orbits(islands)
            rank = {o["orbit"]: k for k, o in enumerate(io[:2])}
            big = sorted([i for i in islands if i.orbit in rank and i.kind == "elliptic" and i.area > 0],
                         key=lambda i: (rank[i.orbit], i.member))
            centres = [[i.center / np.linalg.norm(i.center) for i in big if rank[i.orbit] == k]
                       for k in range(len(rank))]
        else:
            eps = 0.0
            orbits = order_orbits(p, ctx.cells(tz, tx))[:2]
            big = [c for _, seq in orbits for c in seq]
            centres = [[c.center_float for c in seq] for _, seq in orbits]
        model = D.StochasticModel(p, eps, D.DEFAULT_DIAMETER, radial="fixed")
        rs = D.RegionSet(big, mapper=model.map_deterministic) if big else None
        if centres:
            start = centres[(run - 1) % len(centres)][0] * s.radius
        else:
            v = np.array([0.3, -0.8, 0.2])
            start = v / np.linalg.norm(v) * s.radius
        st = D.TracerState.at(start[None, :], seed=s.seed + 17 * run + 1000 * tz + tx)
        traj = [st.positions[0].copy()]
        for _ in range(s.experiment_iterations):
            model.advance(st, 1)
            traj.append(st.positions[0].copy())
        traj = np.array(traj)
        unit = traj / np.linalg.norm(traj, axis=1)[:, None]
        if rs is not None:
            lab = rs.classify(unit)
            sets = np.where(lab >= 0, rs.set_of[np.maximum(lab, 0)], -1)
            names = list(rs.names)
        else:
            sets, names = np.full(len(traj), -1), []
        xy = bottom_view(unit)
        fig, (ax,) = _new_figure()
        ax.plot(xy[:, 0], xy[:, 1], color="0.75", lw=0.4)
        colors = ["tab:blue", "tab:red"]
        per = {names[k]: int((sets[1:] == k).sum()) for k in range(len(names))}
        for k in range(len(names)):
            m = sets == k
            ax.scatter(xy[m, 0], xy[m, 1], s=9, facecolors="none", edgecolors=colors[k % 2], lw=0.6,
                       label=f"in {names[k]}: {per[names[k]]} it.")
        m = sets == -1
        outside = int(m[1:].sum())
        ax.scatter(xy[m, 0], xy[m, 1], s=9, facecolors="none", edgecolors="k", lw=0.6,
                   label=f"outside: {outside} it.")
        if eps > 0:
            _draw_islands(ax, big, color="0.5")
        else:
            draw_cells(ax, p, big, color="0.5")
        ax.legend(fontsize=6, loc="lower left")
        what = f"FL model, eps = {eps:g}" if eps > 0 else "PWI (eps = 0)"
        _frame(ax, f"{name}: SIMULATED tracer, ({tz}°, {tx}°), {s.experiment_iterations} it.\n"
                   f"{what} + collisional kicks (rms {D.DEFAULT_DIAMETER:.4f} R per pass)")
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        visits = {}
        for k in range(len(names)):
            m = np.concatenate([[0], (sets[1:] == k).astype(int)])
            visits[names[k]] = int(np.count_nonzero(np.diff(m) == 1))
        nums = {"protocol": [tz, tx], "simulated": True, "eps": eps, "diameter": D.DEFAULT_DIAMETER,
                "islands": "flowing_layer.find_islands" if eps > 0 else "pwi_geom.find_cells",
                "iterations": s.experiment_iterations, "iterations_in": per,
                "iterations_outside": outside, "visits": visits,
                "mean_per_visit": {k: (per[k] / visits[k] if visits[k] else None) for k in per}}
        claims = []
        ref = _EXPERIMENT.get((tz, tx, run))
        if ref:
            claims.append(_claim(name, ref, f"one simulated run: in {per}, outside {outside}, "
                                            f"visits {visits} (one stochastic run; the statistics "
                                            "are in the residence-time section)", None))
        return {"files": [path.name], "numbers": nums, "claims": claims}

    return Panel(name, f"simulated tracer itinerary, ({tz}, {tx})", (tz, tx),
                 SIM_NEEDS + ("pwi_geom.find_cells",), make, caption)


RES_NEEDS = ("diffusion.run_study", "diffusion.virtual_experiment", "diffusion.SequentialExecutor",
             )


def _sim_regions(ctx, tz, tx, eps):
    """Islands A and B for the stochastic model: the two largest elliptic FL
    island orbits (eps > 0) or None (eps = 0: the diffusion package's default,
    the PWI cells)."""
    if eps == 0:
        return None
    islands = _islands(ctx, tz, tx, eps)
    if islands is None:
        return None
    key = ("sim_regions", tz, tx, eps)
    if key in ctx.cache:
        return ctx.cache[key]
    io, _ = _island_orbits(islands)
    rank = {o["orbit"]: k for k, o in enumerate(io[:2])}
    chosen = sorted([i for i in islands if i.orbit in rank and i.kind == "elliptic" and i.area > 0],
                    key=lambda i: (rank[i.orbit], i.member))
    # membership by the cross-section at the tracer's radius (the island tube), as
    # diffusion.default_regions does, not by the cone through the section sphere
    from flowing_layer import island_tube

    ctx.progress(f"island tubes ({tz}, {tx}), eps = {eps:g}: {len(chosen)} islands")
    ctx.cache[key] = [island_tube(ctx.protocol(tz, tx), eps, i) for i in chosen]
    return ctx.cache[key]


def _residence_panel(name, caption):
    """Residence times in the islands: an ensemble study per protocol and the
    paper's experiments repeated, at eps = 0 (PWI cells) and, when the FL
    island finder exists, at the paper's eps = 0.15 (FL islands)."""

    def make(ctx, out_dir):
        import diffusion as D

        s = ctx.settings
        n_tr = s.residence_tracers
        n_it = s.residence_iterations
        eps_list = [0.0] + ([s.eps] if model_available("flowing_layer.find_islands") is None else [])
        fig, axes = _new_figure(2, size=3.8)
        numbers = {"eps": eps_list, "diameter": D.DEFAULT_DIAMETER, "tracers": n_tr,
                   "iterations": n_it, "studies": {}, "virtual_experiments": {}}
        claims = []
        est = PAPER_ESTIMATE_5757
        for ax, (tz, tx) in zip(axes, ((57, 57), (90, 90))):
            p = ctx.protocol(tz, tx)
            xt, xl = [], []
            for k, eps in enumerate(eps_list):
                key = f"({tz}, {tx}), eps = {eps:g}"
                regions = _sim_regions(ctx, tz, tx, eps)
                if eps > 0 and not regions:
                    numbers["studies"][key] = (f"no elliptic FL island of period <= "
                                               f"{s.island_max_period} found")
                    continue
                ctx.progress(f"residence study ({tz}, {tx}), eps = {eps:g}: {n_tr} tracers x {n_it} it.")
                res = D.run_study(p, eps=eps, regions=regions, n_tracers=n_tr,
                                  n_iter=n_it, seed=s.seed, executor=D.SequentialExecutor(),
                                  progress=False)
                summ = res.summary()
                numbers["studies"][key] = [
                    {kk: d.get(kk) for kk in ("name", "period", "size", "mean_residence", "ci95",
                                              "n_sojourns", "n_censored", "mean_per_visit",
                                              "diffusive_estimate", "hops")} for d in summ]
                for j, d in enumerate(summ):
                    x = 3 * k + j
                    ax.bar(x, d["mean_residence"], color="tab:blue" if j == 0 else "tab:red")
                    lo, hi = d["ci95"]
                    ax.plot([x, x], [lo, hi], color="k")
                    ax.plot(x, d["diffusive_estimate"], "k*", ms=7)
                    xt.append(x)
                    xl.append(f"{d['name']}\neps={eps:g}")
                if (tz, tx) == (57, 57) and summ:
                    txt = "; ".join(f"{d['name']}: mean {d['mean_residence']:.0f} it. (95% CI "
                                    f"{d['ci95'][0]:.0f}-{d['ci95'][1]:.0f}), (size/d)^2 = "
                                    f"{d['diffusive_estimate']:.0f}" for d in summ)
                    mid = float(np.mean([d["mean_residence"] for d in summ]))
                    ok = bool(est / 3 <= mid <= 3 * est) if np.isfinite(mid) else None
                    claims.append(_claim(name, f"p. 4: a mean residence time of about {est:.0f} "
                                               "iterations is expected in the (57, 57) islands",
                                         f"eps = {eps:g}: {txt} (criterion: the model's mean within a "
                                         f"factor 3 of {est:.0f})", ok))
            ax.set_xticks(xt, xl, fontsize=6)
            ax.set_title(f"({tz}°, {tx}°): mean residence (95% CI)\n* (size/d)^2; "
                         f"{n_tr} simulated tracers", fontsize=8)
            ax.set_ylabel("iterations")
        fig.suptitle(f"{name}: SIMULATED residence times, deterministic model + collisional kicks",
                     fontsize=9)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        for key, exp in PAPER_EXPERIMENTS.items():
            p = ctx.protocol(*exp["protocol"])
            for eps in eps_list:
                regions = _sim_regions(ctx, *exp["protocol"], eps)
                if eps > 0 and not regions:
                    continue
                ctx.progress(f"virtual experiment '{key}', eps = {eps:g}: {s.virtual_repeats} repeats")
                sim = D.virtual_experiment(p, eps, regions,
                                           n_repeats=s.virtual_repeats, n_iter=exp["n_iter"],
                                           seed=s.seed + 1, executor=D.SequentialExecutor(),
                                           progress=False)
                names = list(sim["names"])
                q = {n: [round(v, 1) for v in sim["quantiles"][n]] for n in names}
                q["outside"] = [round(v, 1) for v in sim["quantiles"]["outside"]]
                pct = {}
                for j, n in enumerate(names):
                    e = exp["in"].get(n)
                    if e is not None:
                        pct[n] = float(np.mean(sim["time_in"][:, j] <= e))
                numbers["virtual_experiments"][f"{key}, eps = {eps:g}"] = {
                    "experiment": exp, "quantiles_5_50_95": q,
                    "share_of_repeats_at_or_below_experiment": pct}
                claims.append(_claim(name, f"experiment {key}: {exp['in']} iterations in the island "
                                           "sets" + (f", {exp['outside']} outside" if "outside" in exp
                                                     else "")
                                     + (f", per visit {exp['mean_per_visit']}" if "mean_per_visit" in exp
                                        else ""),
                                     f"eps = {eps:g}, {s.virtual_repeats} simulated repeats, 5/50/95% "
                                     f"quantiles of the iterations: {q}; share of repeats at or below "
                                     "the experiment: " + ", ".join(f"{n} {v:.2f}" for n, v in pct.items()),
                                     None))
        ctx.cache["residence"] = numbers
        return {"files": [path.name], "numbers": numbers, "claims": claims}

    return Panel(name, "residence times in the islands (simulated)", (57, 57),
                 RES_NEEDS + ("pwi_geom.find_cells",), make, caption)


def _pending(name, title, proto, needs, caption):
    """A panel whose drawing code waits for a model API (always reported as
    not available until that API exists and the panel is implemented)."""
    return Panel(name, title, proto, needs, None, caption)


_SIM = "simulated itinerary (virtual experiment of the diffusion package) replacing the experiment"


def _build_panels() -> dict[str, Panel]:
    P: list[Panel] = []
    # Fig. 1 (57, 57)
    P += [_sim_panel("fig1a", 57, 57, 1, "Fig. 1a: " + _SIM),
          _sim_panel("fig1b", 57, 57, 2, "Fig. 1b: " + _SIM),
          _fl_panel("fig1c", 57, 57, "Fig. 1c: FL section, eps = 0.15"),
          _pwi_panel("fig1d", 57, 57, "Fig. 1d: PWI exceptional set with its cells")]
    # Fig. 2 (90, 90)
    P += [_sim_panel("fig2a", 90, 90, 1, "Fig. 2a: " + _SIM),
          _fl_panel("fig2b", 90, 90, "Fig. 2b: FL section, eps = 0.15"),
          _pwi_panel("fig2c", 90, 90, "Fig. 2c: PWI: period-2 rearrangement of the whole domain"),
          _fl_panel("fig2d", 90, 90, "Fig. 2d: FL section after 500 + 1/2 iterations (A/B swap)", half=True)]
    # Fig. 3 (75, 60)
    P += [_sim_panel("fig3a", 75, 60, 1, "Fig. 3a: " + _SIM),
          _fl_panel("fig3b", 75, 60, "Fig. 3b: FL section, eps = 0.15"),
          _pwi_panel("fig3c", 75, 60, "Fig. 3c: PWI: mostly mixed, a few small cells")]
    # Fig. 4 (45, 45)
    P += [_sim_panel("fig4a", 45, 45, 1, "Fig. 4a: " + _SIM),
          _sim_panel("fig4b", 45, 45, 2, "Fig. 4b: " + _SIM),
          _fl_panel("fig4c", 45, 45, "Fig. 4c: FL section, eps = 0.15 (the mixing-barrier orbit is not extracted)"),
          _pwi_panel("fig4d", 45, 45, "Fig. 4d: PWI: arrowhead pattern of small cells")]
    # Fig. 5: eps series
    for letter, proto in zip("abc", ((57, 57), (90, 90), (45, 45))):
        P.append(_eps_series_panel(f"fig5{letter}", proto[0], proto[1],
                                   f"Fig. 5{letter}: eps series 0 .. 0.20"))
    # Fig. 6: bed and layer views
    for letter, proto, view in (("a", (57, 57), "bed"), ("b", (57, 57), "flowing layer"),
                                ("c", (45, 45), "bed"), ("d", (45, 45), "flowing layer")):
        P.append(_views_panel(f"fig6{letter}", proto[0], proto[1],
                              "layer" if view == "flowing layer" else "bed",
                              f"Fig. 6{letter}: bottom view of the {view}, eps = 0.15"))
    # Extended Data Fig. 1 (45, 15)
    P += [_sim_panel("ed1a", 45, 15, 1, "ED Fig. 1a: " + _SIM),
          _sim_panel("ed1b", 45, 15, 2, "ED Fig. 1b: " + _SIM),
          _eps_series_panel("ed1c", 45, 15, "ED Fig. 1c: FL sections with growing eps")]
    P += [_residence_panel("residence", "Residence times (p. 4 and Figs. 1a-b, 2a): simulated "
                                        "ensembles and the experiments repeated")]
    # SI videos
    P += [_video_panel("video1", 45, 45, "SI video 1: three iterations, bed and layer views, eps = 0.15"),
          _video_panel("video2", 57, 57, "SI video 2: three iterations, bed and layer views, eps = 0.15")]
    return {p.name: p for p in P}


PANELS: dict[str, Panel] = _build_panels()

GROUPS: dict[str, list[str]] = {"all": list(PANELS)}
for _n in PANELS:
    _g = _n.rstrip(string.ascii_lowercase) if not _n.startswith("video") else None
    if _n.startswith("ed1"):
        _g = "ed1"
    if _g and _g != _n:
        GROUPS.setdefault(_g, []).append(_n)
GROUPS["videos"] = ["video1", "video2"]


def accepted_names() -> list[str]:
    return sorted(set(GROUPS) | set(PANELS))


def resolve_names(names) -> list[str]:
    """Expand figure names and groups (``fig1``, ``all``, ``videos``) into
    panel names in paper order; raises ``ValueError`` for an unknown name."""
    if names is None or len(names) == 0:
        return list(PANELS)
    wanted: set[str] = set()
    for n in names:
        if not isinstance(n, str):
            raise ValueError(f"figure names must be strings, got {n!r}")
        key = n.strip().lower()
        if key in PANELS:
            wanted.add(key)
        elif key in GROUPS:
            wanted.update(GROUPS[key])
        else:
            raise ValueError(f"unknown figure {n!r}; accepted names: {', '.join(accepted_names())}")
    return [n for n in PANELS if n in wanted]


# --------------------------------------------------------------------------------------
# the job
# --------------------------------------------------------------------------------------
def _machine() -> dict:
    return {"python": sys.version.split()[0], "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count()}


def _summary_md(result) -> str:
    L = ["# tumbler reproduce: summary", "",
         f"Mode: {'quick (reduced tracer counts)' if result['settings']['quick'] else 'full (paper parameters)'}; "
         f"total {result['seconds']:.1f} s; tumbler {result['version']}; "
         f"python {result['machine']['python']} on {result['machine']['platform']}.", "",
         "Simulated panels replace the experimental ones (a, b of Figs. 1-4) and are labelled so.",
         "Cells are exact (certified area intervals); pictures are float renderings.", "",
         "## Panels", "", "| panel | status | files | seconds |", "|---|---|---|---|"]
    for name, r in result["panels"].items():
        L.append(f"| {name} | {r['status']} | {', '.join(r.get('files', []))} | "
                 f"{r.get('seconds', 0):.1f} |")
    L += ["", "## Claims, one by one", "",
          "| figure | paper says | models computed | verdict |", "|---|---|---|---|"]
    for c in result["claims"]:
        L.append(f"| {c['figure']} | {c['paper']} | {c['computed']} | {c['verdict']} |")
    L += ["", "## PWI cells per protocol (exact)", ""]
    for key, nums in result["cells"].items():
        lo, hi = nums["cells_area_fraction_interval"]
        L += [f"### ({key})", "",
              f"Search complete for {nums['search']['complete']}; {nums['n_cells']} cells in "
              f"{nums['n_orbits']} orbits; cells cover [{lo:.6f}, {hi:.6f}] of the hemisphere "
              f"(coverage <= {nums['coverage_upper_bound']:.6f}).", "",
              "| orbit | period | cells | shape | area each (sr) | radius (deg) | rotation of f^p (deg) |",
              "|---|---|---|---|---|---|---|"]
        for o in nums["orbits"]:
            rad = "" if o["radius_deg"] is None else f"{o['radius_deg']:.4f}"
            a_lo, a_hi = o["area_sr_interval_each"]
            L.append(f"| {o['label']} | {o['period']} | {o['n_cells']} | {o['shape']} | "
                     f"[{a_lo:.10f}, {a_hi:.10f}] | {rad} | {o['rotation_deg']:.6f} |")
        if "sampled_coverage" in nums:
            L += ["", f"Sampled coverage (paper's metric): {nums['sampled_coverage']['value']:.4f} "
                      f"({nums['sampled_coverage']['note']})."]
        L.append("")
    L += ["## Islands per protocol and eps (FL model)", ""]
    isl = result.get("islands")
    if isinstance(isl, dict):
        L += ["| protocol, eps | elliptic island orbits: period x members, area each (sr) | "
              "hyperbolic orbits |", "|---|---|---|"]
        for k in sorted(isl):
            v = isl[k]
            if "elliptic_orbits" in v:
                desc = "; ".join(f"{o['period']} x {o['n_members']}, {o['area_sr_each']:.4f}"
                                 for o in v["elliptic_orbits"]) or "none"
                L.append(f"| {k} | {desc} | {v['hyperbolic_orbits']} |")
            else:
                L.append(f"| {k} | (indicator only, see summary.json) | |")
        L += ["", f"Periods searched: <= {next(iter(isl.values())).get('max_period', '?')}; "
                  "areas are cross-sections on the r = 0.9 sphere.", ""]
    else:
        L += [str(isl), ""]
    L += ["## eps at which each PWI cell vanishes", ""]
    van = result.get("vanishing_eps")
    if isinstance(van, dict):
        L += ["| protocol | orbit (period) | alive up to eps | vanishes between | area by eps (sr) |",
              "|---|---|---|---|---|"]
        for k in sorted(van):
            for b in van[k].get("branches", []):
                br = b["vanish_bracket"] or ([b["last_alive"], b["vanishes_at"]]
                                             if b["vanishes_at"] is not None else None)
                L.append(f"| {k} | {b['orbit']} ({b['period']}) | {b['last_alive']} | "
                         f"{'persists' if br is None else f'{br[0]:.4f} and {br[1]:.4f}'} | "
                         + ", ".join(f"{e:g}: {a:.4f}" for e, a in b["area_by_eps"]) + " |")
            if not van[k].get("branches"):
                L.append(f"| {k} | no elliptic orbit of period <= 4 at eps = 0 (indicator in "
                         "summary.json) | | | |")
        L.append("")
    else:
        L += [str(van), ""]
    L += ["## Residence times (diffusion model)", ""]
    res = result.get("residence")
    if isinstance(res, dict):
        L += [f"Simulated: eps = {', '.join(f'{e:g}' for e in res['eps'])}, rms kick "
              f"{res['diameter']:.4f} R per pass, "
              f"{res['tracers']} tracers x {res['iterations']} iterations per protocol, started in "
              "the islands.", "",
              "| protocol | island set (period) | mean residence (it.) | 95% CI | sojourns (censored) | "
              "mean per visit | (size/d)^2 | hops |", "|---|---|---|---|---|---|---|---|"]
        for k, rows in res["studies"].items():
            if isinstance(rows, str):
                L.append(f"| {k} | {rows} | | | | | | |")
                continue
            for d in rows:
                ci = d["ci95"]
                L.append(f"| {k} | {d['name']} ({d['period']}) | {d['mean_residence']:.1f} | "
                         f"{ci[0]:.1f} - {ci[1]:.1f} | {d['n_sojourns']} ({d['n_censored']}) | "
                         f"{d['mean_per_visit']:.1f} | {d['diffusive_estimate']:.0f} | {d['hops']} |")
        L += ["", "The paper's experiments, repeated (5 / 50 / 95 % quantiles of the iterations "
                  "spent in each set):", "",
              "| experiment | measured | simulated quantiles | share of repeats <= measured |",
              "|---|---|---|---|"]
        for k, v in res["virtual_experiments"].items():
            L.append(f"| {k} | {v['experiment']['in']} | {v['quantiles_5_50_95']} | "
                     f"{ {n: round(x, 2) for n, x in v['share_of_repeats_at_or_below_experiment'].items()} } |")
        L.append("")
    else:
        L += [str(res), ""]
    return "\n".join(L) + "\n"


def reproduce(names=None, out_dir="paper-figures", quick=False, progress=True,
              settings: Settings | None = None) -> dict:
    """Regenerate the requested panels into ``out_dir``; write ``summary.md``
    and ``summary.json`` there; return the summary as a dict.

    Parameters
    ----------
    names : list of str, optional
        Panels or groups (see :func:`resolve_names`); all by default.
    out_dir : str or Path
        Output directory (created).
    quick : bool
        Reduced tracer counts (a few minutes in total).
    progress : bool
        Print progress lines to standard error.
    settings : Settings, optional
        Overrides the parameters chosen by ``quick``.
    """
    from tumbler import __version__

    panels = resolve_names(names)
    s = settings if settings is not None else Settings.for_mode(bool(quick))
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out must be a directory, {str(out)!r} is a file")
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()

    def say(msg):
        if progress:
            el = time.perf_counter() - t_start
            print(f"[reproduce {el:7.1f}s] {msg}", file=sys.stderr, flush=True)

    ctx = Context(s, say)
    result = {"version": __version__, "settings": s.to_dict(), "machine": _machine(),
              "panels": {}, "claims": [], "cells": {}}
    for i, name in enumerate(panels, 1):
        panel = PANELS[name]
        say(f"({i}/{len(panels)}) {name}: {panel.title}")
        reason = _missing(panel.needs)
        if reason is None and panel.make is None:
            reason = "the drawing code for this panel is not written yet"
        if reason is not None:
            result["panels"][name] = {"status": f"not available: {reason}", "caption": panel.caption}
            say(f"    not available: {reason}")
            continue
        t0 = time.perf_counter()
        try:
            r = panel.make(ctx, out)
        except Exception as exc:  # a failed panel must not hide the others
            result["panels"][name] = {"status": f"failed: {type(exc).__name__}: {exc}",
                                      "traceback": traceback.format_exc(), "caption": panel.caption}
            say(f"    FAILED: {type(exc).__name__}: {exc}")
            continue
        dt = time.perf_counter() - t0
        result["panels"][name] = {"status": "done", "files": r["files"], "seconds": dt,
                                  "caption": panel.caption, "numbers": r.get("numbers", {})}
        result["claims"].extend(r.get("claims", []))
        nums = r.get("numbers", {})
        if "orbits" in nums:
            result["cells"][f"{panel.protocol[0]}, {panel.protocol[1]}"] = nums
        say(f"    done in {dt:.1f} s: {', '.join(r['files'])}")
    result["islands"] = ctx.cache.get("islands") or \
        "not computed in this run (needs the FL section panels fig1c, fig2b, fig3b, fig4c)"
    result["vanishing_eps"] = ctx.cache.get("vanish") or \
        "not computed in this run (needs the eps-series panels fig5a-c, ed1c)"
    result["residence"] = ctx.cache.get("residence") or \
        "not computed in this run (needs the panel 'residence')"
    result["seconds"] = time.perf_counter() - t_start
    write_text(out / "summary.json", dumps_json(result, indent=1, default=str) + "\n")
    write_text(out / "summary.md", _summary_md(result))
    say(f"summary: {out / 'summary.md'}")
    return result
