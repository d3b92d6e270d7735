"""FL panels (``eps > 0``): Poincare sections with their islands (Figs. 1c, 2b, 2d, 3b, 4c)."""

from __future__ import annotations

import numpy as np

from .claims import claim, fl_island_claims
from .common import Panel
from .drawing import (FL_COLOURS, bottom_view, colour_key, draw_cells, draw_islands, draw_raster, frame,
                      hit_image, new_figure, raster_coverage, save_figure)
from .orbits import island_orbits, order_orbits
from .sampling import EMPTY_NOTE, empty_fraction, indicator_raster, island_numbers

__all__ = ["fl_panel"]


def _half_swap(ctx, name, tz, tx, orb, blue, red, islands):
    """Fig. 2d: after a further half iteration the A and B regions swap (PWI centres,
    FL tracer-free shares, FL island centres)."""
    import flowing_layer as fl
    from pwi_geom import half_map

    s = ctx.settings
    p = ctx.protocol(tz, tx)
    nums, claims = {}, []
    # the half-iteration swap: U maps the A cells onto the B cells (PWI), and
    # the tracer-free regions of the FL section follow
    moved = {}
    for letter, seq in orb:
        ims = half_map(np.array([c.center_float for c in seq]), p)
        moved[letter] = {L2: int(sum(bool(c2.contains(q[None])[0]) for q in ims for c2 in seq2))
                         for L2, seq2 in orb}
    both = np.concatenate([blue.reshape(-1, 3), red.reshape(-1, 3)])
    coarse = hit_image(both, indicator_raster(len(both)))
    empt = {letter: float(np.nanmean([empty_fraction(coarse, c) for c in seq])) for letter, seq in orb}
    nums["half_iteration_pwi_centres"] = moved
    nums["empty_fraction_after_half"] = empt
    (a, sa), (b, sb) = orb
    ok = moved[a][b] == len(sa) and moved[b][a] == len(sb)
    io, _ = island_orbits(islands)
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
        claims.append(claim(name, "Fig. 2d (FL): the B islands are the half-period offset of the A islands",
                            f"U maps every FL island centre of each of the two largest island orbits "
                            f"into an island of the other: {bool(ok_fl)}", bool(ok_fl)))
    claims.append(claim(name, "Fig. 2d: after a further half iteration the A and B non-mixing regions swap",
                        f"PWI: U maps the {len(sa)} centres of {a} into {b} ({moved[a]}) and "
                        f"those of {b} into {a} ({moved[b]}); FL tracer-free share of the "
                        f"cells at 500 + 1/2: {a} {empt[a]:.2f}, {b} {empt[b]:.2f}", ok))
    return nums, claims


def fl_panel(name, tz, tx, caption, *, half=False):
    """The FL Poincare section at ``eps`` (after ``fl_iterations``, or a further
    half iteration with ``half``), with the PWI cells, the FL islands and, for
    (45, 45), the mixing-barrier orbit."""

    def make(ctx, out_dir):
        s = ctx.settings
        p = ctx.protocol(tz, tx)
        blue, red = ctx.section(tz, tx, s.eps)
        if half:
            import flowing_layer as fl

            th = p.actions[0].theta
            blue = fl.flow(blue.reshape(-1, 3), p, "U", s.eps, th)
            red = fl.flow(red.reshape(-1, 3), p, "U", s.eps, th)
        bi, ri = hit_image(blue, s.raster), hit_image(red, s.raster)
        fig, (ax,) = new_figure()
        draw_raster(ax, bi, ri)
        cells = ctx.cells(tz, tx)
        orb = order_orbits(p, cells)[:2]
        islands = ctx.islands(tz, tx, s.eps)
        barrier = None
        marks = []
        if not half:
            draw_cells(ax, p, [c for _, seq in orb for c in seq], color="0.6", label_orbits=0)
            draw_islands(ax, islands)
            marks = [("grey outlines: PWI cells (eps = 0)", "0.6")]
            if islands:
                marks.append(("black outlines: FL islands", "k"))
            if (tz, tx) == (45, 45):
                import flowing_layer as fl

                seed, barrier = fl.find_barrier(ctx.poincare(tz, tx, s.eps), iterations=s.fl_iterations)
                if barrier is not None:
                    xy = bottom_view(barrier / np.linalg.norm(barrier, axis=1)[:, None])
                    ax.scatter(xy[:, 0], xy[:, 1], s=1.5, color="0.45", zorder=3)
                    marks.append(("grey dots: mixing-barrier orbit", "0.45"))
        when = f"{s.fl_iterations} + 1/2" if half else f"{s.fl_iterations}"
        extra = "" if half else ("\ngrey: PWI cells" + ("; black: FL islands" if islands else "")
                                 + ("; grey dots: barrier orbit" if barrier is not None else ""))
        frame(ax, f"{name}: FL model ({tz}°, {tx}°), eps = {s.eps:g}, r = {s.radius}\n"
                  f"section after {when} iterations" + extra)
        colour_key(ax, FL_COLOURS, extra=marks)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        nums = {"protocol": [tz, tx], "eps": s.eps, "iterations": s.fl_iterations,
                "seeds_per_colour": s.fl_seeds, "half_iteration": half,
                "sampled_coverage": raster_coverage(bi, ri), "note": EMPTY_NOTE}
        claims = []
        if not half:
            isl = island_numbers(p, cells, np.concatenate([blue.reshape(-1, 3), red.reshape(-1, 3)]))
            nums["pwi_cells_in_section"] = isl
            orbits, n_hyp = island_orbits(islands)
            nums["fl_islands"] = {"elliptic_orbits": orbits, "hyperbolic_orbits": n_hyp,
                                  "max_period": s.island_max_period, "method": "flowing_layer.find_islands"}
            ctx.summary.setdefault("islands", {})[f"({tz}, {tx}), eps = {s.eps:g}"] = nums["fl_islands"]
            claims += fl_island_claims(name, tz, tx, s.eps, orbits, n_hyp)
            if barrier is not None:
                nums["barrier_orbit_points"] = int(len(barrier))
                claims.append(claim(name, "Fig. 4c: a mixing barrier separates the red- and "
                                          "blue-dominated halves", "flowing_layer.find_barrier found "
                                          f"a seed between them; its orbit ({len(barrier)} points) is "
                                          "drawn in grey", None))
        elif len(orb) == 2:
            n2, c2 = _half_swap(ctx, name, tz, tx, orb, blue, red, islands)
            nums.update(n2)
            claims += c2
        return {"files": [path.name], "numbers": nums, "claims": claims}

    return Panel(name, f"FL Poincare section{' at + 1/2' if half else ''}, ({tz}, {tx})", (tz, tx),
                 "fl_half" if half else "fl", make, caption)
