"""PWI panels (``eps = 0``): the exceptional set with the exact cells (Figs. 1d, 2c, 3c, 4d)."""

from __future__ import annotations

import math

from .claims import pwi_claims
from .common import Panel
from .drawing import (PWI_COLOURS, bottom_view, colour_key, draw_cells, draw_raster, frame, new_figure,
                      raster_coverage, save_figure)
from .orbits import order_orbits

__all__ = ["pwi_panel", "cells_numbers"]


def cells_numbers(ctx, tz, tx):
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
            "area_sr_each": c0.area_sr, "area_interval_sr_each": list(c0.area_interval_sr),
            "radius_deg": c0.radius_deg, "rotation_deg": c0.rotation_deg,
            "rotation_order": c0.rotation_order,
            "centers_bottom_view": [[round(float(v), 6) for v in bottom_view(c.center_float)[0]]
                                    for c in seq],
        })
    total_lo = sum(c.area_interval_sr[0] for c in cells)
    total_hi = sum(c.area_interval_sr[1] for c in cells)
    return {
        "protocol": [tz, tx],
        "search": {"max_period": s.max_period, "min_area_sr": s.min_area,
                   "complete": f"every cell of period <= {s.max_period} and area >= {s.min_area:g} sr",
                   "seconds": round(ctx.cells_seconds(tz, tx), 3)},
        "n_cells": len(cells),
        "n_orbits": len(orbits),
        "cells_area_fraction_interval": [total_lo / (2 * math.pi), total_hi / (2 * math.pi)],
        "coverage_upper_bound": coverage_upper(cells),
        "orbits": orbits,
    }


def pwi_panel(name, tz, tx, caption):
    """The sampled exceptional set (the paper's picture) and the exact arcs, with the exact cells."""

    def make(ctx, out_dir):
        from pwi_geom import exceptional_set, plot_exceptional

        p = ctx.protocol(tz, tx)
        cells = ctx.cells(tz, tx)
        blue, red = ctx.exceptional(tz, tx)
        s = ctx.settings
        ctx.progress(f"exact exceptional arcs of ({tz}, {tx}): {s.exact_arc_iterations} iterations")
        ex = exceptional_set(p, s.exact_arc_iterations)
        fig, (ax, ax2) = new_figure(2)
        draw_raster(ax, blue, red)
        draw_cells(ax, p, cells)
        frame(ax, f"{name}: PWI ({tz}°, {tx}°), eps = 0: paper's method\n"
                  f"{s.pwi_iterations} iterations of seeds on the cuts (float)")
        colour_key(ax, PWI_COLOURS, extra=[("black outlines: exact cells", "k")])
        plot_exceptional(ax2, ex["blue"], "tab:blue", lw=0.25)
        plot_exceptional(ax2, ex["red"], "tab:red", lw=0.25)
        draw_cells(ax2, p, cells)
        frame(ax2, f"exact arcs f^k(cuts), k <= {s.exact_arc_iterations}, and exact cells\n"
                   f"(periods <= {s.max_period}, area >= {s.min_area:g} sr)")
        colour_key(ax2, ("blue: exact images f^k of the U cut", "red: exact images f^k of the W cut"))
        ax2.set_xlabel("")
        ax2.set_ylabel("")
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        nums = cells_numbers(ctx, tz, tx)
        nums["exact_arcs"] = {"iterations": s.exact_arc_iterations, "blue": len(ex["blue"]),
                              "red": len(ex["red"])}
        nums["sampled_coverage"] = {
            "value": raster_coverage(blue, red),
            "note": (f"fraction of {s.raster}x{s.raster} bottom-view pixels hit after "
                     f"{s.pwi_iterations} iterations of {s.pwi_seeds} seeds per cut; depends on "
                     "resolution and iterations (the paper's metric); compare the exact bound "
                     "coverage_upper_bound"),
        }
        ref = None
        if (tz, tx) in ((75, 60), (45, 45)):
            ref_orbits = cells_numbers(ctx, 57, 57)["orbits"]
            ref = ref_orbits[0]["area_sr_each"] if ref_orbits else None
        return {"files": [path.name], "numbers": nums, "claims": pwi_claims(name, tz, tx, nums, ref)}

    return Panel(name, f"PWI exceptional set and cells, ({tz}, {tx})", (tz, tx), "pwi", make, caption)
