"""A panel of the paper (:class:`Panel`) and the computations panels share (:class:`Context`).

The context computes each model result once per run and keeps it: the exact
PWI cells and the sampled exceptional set per protocol, the FL Poincare
sections, islands and island continuations per protocol and ``eps``; panels
drawing the same protocol reuse them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .sampling import sampled_exceptional_set
from .settings import Settings

__all__ = ["Panel", "Context", "PANEL_KINDS"]

#: What a panel computes (used by the memory estimate of a run).
PANEL_KINDS = ("pwi", "fl", "fl_half", "series", "views", "video", "sim", "residence")


@dataclass
class Panel:
    """One panel of the paper.

    ``make(ctx, out_dir) -> dict`` draws the panel and returns
    ``{"files": [...], "numbers": {...}, "claims": [...]}``; ``kind`` (one of
    :data:`PANEL_KINDS`) says what it computes.
    """

    name: str
    title: str
    protocol: tuple
    kind: str
    make: Callable
    caption: str = ""

    def __post_init__(self):
        if self.kind not in PANEL_KINDS:
            raise ValueError(f"kind must be one of {', '.join(PANEL_KINDS)}, got {self.kind!r}")


@dataclass
class Context:
    """Settings, a progress callback and the model results computed so far.

    ``summary`` collects the cross-panel tables of the summary
    (``islands``, ``vanishing_eps``, ``residence``).
    """

    settings: Settings
    progress: Callable = lambda msg: None
    cache: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)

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

    def cells_seconds(self, tz, tx):
        """Time the exact cell search of ``(tz, tx)`` took."""
        self.cells(tz, tx)
        return self.cache[("cells", tz, tx)][1]

    def exceptional(self, tz, tx):
        """The sampled exceptional set, two boolean bottom-view images (cached)."""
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

    def poincare(self, tz, tx, eps):
        """The FL Poincare section (:func:`flowing_layer.poincare_section`, cached):
        ``fl_seeds`` tracers per colour on the ``radius`` shell, ``fl_iterations``."""
        key = ("flsec", tz, tx, float(eps))
        if key not in self.cache:
            import flowing_layer as fl

            s = self.settings
            self.progress(f"FL section of ({tz}, {tx}), eps = {eps:g}: {s.fl_seeds} seeds per colour, "
                          f"{s.fl_iterations} iterations")
            self.cache[key] = fl.poincare_section(self.protocol(tz, tx), eps, radius=s.radius,
                                                  tracers=s.fl_seeds, iterations=s.fl_iterations)
        return self.cache[key]

    def section(self, tz, tx, eps):
        """The section's blue and red points after iterations ``1 .. fl_iterations``
        (the seeds dropped), float64 arrays ``(fl_iterations, fl_seeds, 3)``."""
        key = ("fl", tz, tx, float(eps))
        if key not in self.cache:
            blue, red = self.poincare(tz, tx, eps)
            self.cache[key] = (np.asarray(blue[1:], dtype=float), np.asarray(red[1:], dtype=float))
        return self.cache[key]

    def islands(self, tz, tx, eps):
        """:func:`flowing_layer.find_islands` (cached)."""
        key = ("isl", tz, tx, float(eps))
        if key not in self.cache:
            import flowing_layer as fl

            s = self.settings
            self.progress(f"FL islands of ({tz}, {tx}), eps = {eps:g}: periods <= {s.island_max_period}")
            self.cache[key] = fl.find_islands(self.protocol(tz, tx), eps, max_period=s.island_max_period,
                                              radius=s.radius, grid=s.island_grid)
        return self.cache[key]

    def continuation(self, tz, tx, eps_list):
        """:func:`flowing_layer.continue_islands` over ``eps_list`` (cached), as dicts:
        ``orbit, period, last_alive, vanishes_at, vanish_bracket, area_by_eps``."""
        key = ("cont", tz, tx, tuple(eps_list))
        if key not in self.cache:
            import flowing_layer as fl

            s = self.settings
            self.progress(f"FL island continuation of ({tz}, {tx}) over eps = {list(eps_list)}")
            br = fl.continue_islands(self.protocol(tz, tx), list(eps_list), max_period=s.island_max_period,
                                     radius=s.radius, grid=s.island_grid)
            self.cache[key] = [{"orbit": int(b["orbit"]), "period": int(b["period"]),
                                "last_alive": b["last_alive"], "vanishes_at": b["vanishes_at"],
                                "vanish_bracket": None if b["vanish_bracket"] is None else
                                [float(x) for x in b["vanish_bracket"]],
                                "area_by_eps": [(pt["eps"], pt["area"]) for pt in b["points"]]}
                               for b in br]
        return self.cache[key]
