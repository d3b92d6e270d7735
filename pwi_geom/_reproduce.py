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
>>> from pwi_geom._reproduce import resolve_names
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
import json
import math
import os
import platform
import string
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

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
                   min_area=1e-4, fl_seeds=200, fl_iterations=150, video_frames_per_action=6)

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
def _atomic_path(path: Path):
    """A temporary path in the same directory (same suffix) for ``path``."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual mode
    return Path(tmp)


def _umask() -> int:
    old = os.umask(0o22)
    os.umask(old)
    return old


_UMASK = _umask()


def save_figure(fig, path: Path, **kw) -> Path:
    """Save a matplotlib figure atomically (temporary file, then ``os.replace``)."""
    tmp = _atomic_path(path)
    try:
        fig.savefig(tmp, **kw)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_text(path: Path, text: str) -> Path:
    tmp = _atomic_path(path)
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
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
    from .pwi_map import _apply_action_float

    U, W = protocol.actions
    blue = _cut_seeds(U.cut_normal, n_seeds) if not U.identity else np.zeros((0, 3))
    red = _cut_seeds(W.cut_normal, n_seeds) if not W.identity else np.zeros((0, 3))
    red = _apply_action_float(W, red)
    imgs = [np.zeros((raster, raster), dtype=bool) for _ in range(2)]

    def hit(img, pts):
        j = np.clip(((pts[:, 0] + 1) * 0.5 * raster).astype(int), 0, raster - 1)
        i = np.clip(((pts[:, 2] + 1) * 0.5 * raster).astype(int), 0, raster - 1)
        img[i, j] = True

    for k in range(n_iter + 1):
        hit(imgs[0], blue)
        hit(imgs[1], red)
        blue = _apply_action_float(W, _apply_action_float(U, blue))
        red = _apply_action_float(W, _apply_action_float(U, red))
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
    from .pwi_map import forward

    by_orbit: dict[int, list] = {}
    for c in cells:
        by_orbit.setdefault(c.orbit, []).append(c)
    ordered = []
    for orb, cs in by_orbit.items():
        seq = [cs[0]]
        rest = cs[1:]
        while rest:
            nxt = forward(protocol, seq[-1].center_float, 1)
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
        from .protocol import Protocol

        return Protocol(tz, tx)

    def cells(self, tz, tx):
        """Exact cells (cached per protocol)."""
        key = ("cells", tz, tx)
        if key not in self.cache:
            from .cells import find_cells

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
    from .cells import coverage_upper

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
        from . import exceptional_set, plot_exceptional  # noqa: F401  (the models used)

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


def _pending(name, title, proto, needs, caption):
    """A panel whose drawing code waits for a model API (always reported as
    not available until that API exists and the panel is implemented)."""
    return Panel(name, title, proto, needs, None, caption)


_SIM = "simulated itinerary (virtual experiment of the diffusion package) replacing the experiment"


def _build_panels() -> dict[str, Panel]:
    P: list[Panel] = []
    # Fig. 1 (57, 57)
    P += [_pending("fig1a", "simulated tracer itinerary, run 1", (57, 57),
                   ("diffusion.virtual_experiment",), "Fig. 1a: " + _SIM),
          _pending("fig1b", "simulated tracer itinerary, run 2", (57, 57),
                   ("diffusion.virtual_experiment",), "Fig. 1b: " + _SIM),
          _pending("fig1c", "FL Poincare section, eps = 0.15", (57, 57),
                   ("flowing_layer.poincare_section",), "Fig. 1c"),
          _pwi_panel("fig1d", 57, 57, "Fig. 1d: PWI exceptional set with its cells")]
    # Fig. 2 (90, 90)
    P += [_pending("fig2a", "simulated tracer itinerary", (90, 90),
                   ("diffusion.virtual_experiment",), "Fig. 2a: " + _SIM),
          _pending("fig2b", "FL Poincare section, eps = 0.15", (90, 90),
                   ("flowing_layer.poincare_section",), "Fig. 2b"),
          _pwi_panel("fig2c", 90, 90, "Fig. 2c: PWI: period-2 rearrangement of the whole domain"),
          _pending("fig2d", "FL section after 500 + 1/2 iterations (A/B swap)", (90, 90),
                   ("flowing_layer.poincare_section",), "Fig. 2d")]
    # Fig. 3 (75, 60)
    P += [_pending("fig3a", "simulated tracer itinerary", (75, 60),
                   ("diffusion.virtual_experiment",), "Fig. 3a: " + _SIM),
          _pending("fig3b", "FL Poincare section, eps = 0.15", (75, 60),
                   ("flowing_layer.poincare_section",), "Fig. 3b"),
          _pwi_panel("fig3c", 75, 60, "Fig. 3c: PWI: mostly mixed, a few small cells")]
    # Fig. 4 (45, 45)
    P += [_pending("fig4a", "simulated tracer itinerary (red fingers)", (45, 45),
                   ("diffusion.virtual_experiment",), "Fig. 4a: " + _SIM),
          _pending("fig4b", "simulated tracer itinerary (blue fingers)", (45, 45),
                   ("diffusion.virtual_experiment",), "Fig. 4b: " + _SIM),
          _pending("fig4c", "FL Poincare section with the mixing barrier, eps = 0.15", (45, 45),
                   ("flowing_layer.poincare_section",), "Fig. 4c"),
          _pwi_panel("fig4d", 45, 45, "Fig. 4d: PWI: arrowhead pattern of small cells")]
    # Fig. 5: eps series
    for letter, proto in zip("abc", ((57, 57), (90, 90), (45, 45))):
        P.append(_pending(f"fig5{letter}", f"eps series 0 .. 0.20, {proto}", proto,
                          ("flowing_layer.poincare_section",), f"Fig. 5{letter}"))
    # Fig. 6: bed and layer views
    for letter, proto, view in (("a", (57, 57), "bed"), ("b", (57, 57), "flowing layer"),
                                ("c", (45, 45), "bed"), ("d", (45, 45), "flowing layer")):
        P.append(_pending(f"fig6{letter}", f"bottom view of the {view}, eps = 0.15", proto,
                          ("flowing_layer.poincare_section",), f"Fig. 6{letter}"))
    # Extended Data Fig. 1 (45, 15)
    P += [_pending("ed1a", "simulated tracer itinerary", (45, 15),
                   ("diffusion.virtual_experiment",), "ED Fig. 1a: " + _SIM),
          _pending("ed1b", "simulated tracer itinerary", (45, 15),
                   ("diffusion.virtual_experiment",), "ED Fig. 1b: " + _SIM),
          _pending("ed1c", "FL sections with growing eps", (45, 15),
                   ("flowing_layer.poincare_section",), "ED Fig. 1c")]
    # SI videos
    P += [_pending("video1", "SI video 1: three iterations, bed and layer, eps = 0.15", (45, 45),
                   ("flowing_layer.poincare_section",), "SI video 1"),
          _pending("video2", "SI video 2: three iterations, bed and layer, eps = 0.15", (57, 57),
                   ("flowing_layer.poincare_section",), "SI video 2")]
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
    for title, key in (("Islands per protocol and eps (FL model)", "islands"),
                       ("eps at which each PWI cell vanishes", "vanishing_eps"),
                       ("Residence times (diffusion model)", "residence")):
        L += [f"## {title}", ""]
        sec = result.get(key)
        L.append(sec if isinstance(sec, str) else "```\n" + json.dumps(sec, indent=1) + "\n```")
        L.append("")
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
    from . import __version__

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
    result["islands"] = _missing(("flowing_layer.find_islands",)) and \
        f"not available: {_missing(('flowing_layer.find_islands',))}"
    result["vanishing_eps"] = _missing(("flowing_layer.find_islands",)) and \
        f"not available: {_missing(('flowing_layer.find_islands',))}"
    result["residence"] = _missing(("diffusion.residence_times",)) and \
        f"not available: {_missing(('diffusion.residence_times',))}"
    result["seconds"] = time.perf_counter() - t_start
    write_text(out / "summary.json", json.dumps(result, indent=1, default=str) + "\n")
    write_text(out / "summary.md", _summary_md(result))
    say(f"summary: {out / 'summary.md'}")
    return result
