"""Growing layer thickness and the views of the bed and the layer.

The eps series of Fig. 5 and Extended Data Fig. 1c (the PWI picture at
``eps = 0``, FL sections beyond, and the ``eps`` at which each PWI cell
vanishes), the bottom views of the bed and of the flowing layer of Fig. 6,
and the SI videos (animated GIF files).
"""

from __future__ import annotations

import numpy as np

from .claims import series_claims, vanishing_verdict
from .common import Panel
from .drawing import (FL_COLOURS, PWI_COLOURS, colour_key, draw_islands, draw_raster, frame, hit_image,
                      new_figure, raster_coverage, save_figure)
from .orbits import island_orbits, order_orbits
from .sampling import EMPTY_NOTE, VANISH_THRESHOLD, disc_empty_fraction, indicator_raster, island_numbers

__all__ = ["eps_series_panel", "views_panel", "video_panel", "vanished_words"]


def vanished_words(eps, eps_list):
    """``eps`` at which a cell vanished, in words (None: it did not, up to the largest eps).

    >>> vanished_words(None, [0, 0.1, 0.2]), vanished_words(0.1, [0, 0.1, 0.2])
    ('did not vanish up to eps = 0.2', 'vanished at eps = 0.1')
    """
    if eps is None:
        return f"did not vanish up to eps = {max(eps_list):g}"
    return f"vanished at eps = {eps:g}"


def _bracket(b):
    return b["vanish_bracket"] or (b["last_alive"], b["vanishes_at"])


def eps_series_panel(name, tz, tx, caption):
    """One bottom view per ``eps`` of the series; the vanishing of the PWI cells."""

    def make(ctx, out_dir):
        s = ctx.settings
        p = ctx.protocol(tz, tx)
        cells = ctx.cells(tz, tx)
        eps_list = list(s.eps_series)
        fig, axes = new_figure(len(eps_list), size=3.0)
        table = []
        for ax, eps in zip(axes, eps_list):
            if eps == 0:
                bi, ri = ctx.exceptional(tz, tx)
                sub = "PWI, sampled"
                ind = bi | ri
                disc_img = ind
            else:
                b, r = ctx.section(tz, tx, eps)
                bi, ri = hit_image(b, s.raster), hit_image(r, s.raster)
                sub = "FL"
                ind = np.concatenate([b.reshape(-1, 3), r.reshape(-1, 3)])
                disc_img = hit_image(ind, indicator_raster(len(ind)))
            draw_raster(ax, bi, ri)
            frame(ax, f"eps = {eps:g} ({sub})")
            table.append({"eps": eps, "orbits": island_numbers(p, cells, ind),
                          "disc_empty_fraction": disc_empty_fraction(disc_img),
                          "sampled_coverage": raster_coverage(bi, ri)})
            if eps > 0:
                isl = ctx.islands(tz, tx, eps)
                orbits, n_hyp = island_orbits(isl)
                draw_islands(ax, isl)
                ctx.summary.setdefault("islands", {})[f"({tz}, {tx}), eps = {eps:g}"] = {
                    "elliptic_orbits": orbits, "hyperbolic_orbits": n_hyp,
                    "max_period": s.island_max_period, "method": "flowing_layer.find_islands"}
        if 0 in eps_list:
            colour_key(axes[eps_list.index(0)], PWI_COLOURS)
        if any(e > 0 for e in eps_list):
            colour_key(axes[-1], FL_COLOURS, extra=[("black outlines: FL islands", "k")])
        fig.suptitle(f"{name}: ({tz}°, {tx}°), growing layer thickness (bottom views)", fontsize=10)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        vanish = {}
        for k, (letter, seq) in enumerate(order_orbits(p, cells)[:4]):
            series = [(row["eps"], row["orbits"][k]["empty_fraction_mean"]) for row in table]
            gone = [e for e, f in series if e > 0 and not f >= VANISH_THRESHOLD]
            vanish[letter] = {"period": seq[0].period, "empty_fraction_by_eps": series,
                              "vanished_at_eps": gone[0] if gone else None}
        cont = ctx.continuation(tz, tx, eps_list)
        ctx.summary.setdefault("vanishing_eps", {})[f"({tz}, {tx})"] = {
            "method": "flowing_layer.continue_islands (Newton continuation of the elliptic "
                      "orbits found at eps = 0, island re-measured at each eps; vanishing eps "
                      "bracketed by bisection)",
            "branches": cont, "indicator": vanish, "indicator_note": EMPTY_NOTE}
        comp = "; ".join(f"{L} (period {v['period']}): tracer-free share "
                         + ", ".join(f"{f:.2f}" for _, f in v["empty_fraction_by_eps"])
                         + f" -> {vanished_words(v['vanished_at_eps'], eps_list)}" for L, v in vanish.items())
        comp = f"eps = {', '.join(f'{e:g}' for e in eps_list)}: " + comp
        comp += "; tracer-free share of the whole disc: " + ", ".join(
            f"{row['disc_empty_fraction']:.3f}" for row in table)
        firsts = [v["vanished_at_eps"] for v in vanish.values()]
        method = "sampled indicator, see note"
        if cont:
            # the continuation is the sharper measure: use it for the verdict
            firsts = [None if b["vanishes_at"] is None else _bracket(b)[1] for b in cont]
            comp = "continuation of the eps = 0 elliptic orbits: " + "; ".join(
                f"period {b['period']} orbit {b['orbit']}: alive up to eps = {b['last_alive']}, "
                + (f"persists up to eps = {max(eps_list):g}" if b["vanishes_at"] is None else
                   f"vanishes in {tuple(round(x, 4) for x in _bracket(b))}")
                for b in cont) + "; indicator: " + comp
            method = "flowing_layer.continue_islands"
        verdict = vanishing_verdict(tz, tx, firsts) if vanish else None
        return {"files": [path.name],
                "numbers": {"protocol": [tz, tx], "series": table, "vanishing": vanish, "note": EMPTY_NOTE},
                "claims": series_claims(ctx, name, tz, tx, comp, method, verdict, eps_list, cont)}

    return Panel(name, f"eps series, ({tz}, {tx})", (tz, tx), "series", make, caption)


def view_points(ctx, tz, tx, n_max):
    """Point cloud of the paper's videos and Fig. 6: the stroboscopic points
    of the blue and red sections (subsampled to ``n_max``), colour per point
    (0 blue, 1 red)."""
    s = ctx.settings
    b, r = ctx.section(tz, tx, s.eps)
    pts = np.concatenate([b.reshape(-1, 3), r.reshape(-1, 3)])
    col = np.concatenate([np.zeros(b.shape[0] * b.shape[1], int), np.ones(r.shape[0] * r.shape[1], int)])
    if len(pts) > n_max:
        idx = np.random.default_rng(s.seed).choice(len(pts), n_max, replace=False)
        pts, col = pts[idx], col[idx]
    return pts, col


#: Points shown in the views of Fig. 6 and in the videos (quick, full).
VIEW_POINTS = (60_000, 400_000)
VIDEO_POINTS = (30_000, 200_000)


def _draw_views(ax_bed, ax_layer, p, pts, col, eps, action, raster):
    import flowing_layer as fl

    lay = np.asarray(fl.in_layer(pts, p, action, eps), dtype=bool)
    bed = ~lay
    draw_raster(ax_bed, hit_image(pts[bed & (col == 0)], raster), hit_image(pts[bed & (col == 1)], raster))
    draw_raster(ax_layer, hit_image(pts[lay & (col == 0)], raster, "layer"),
                hit_image(pts[lay & (col == 1)], raster, "layer"))
    return int(lay.sum())


def views_panel(name, tz, tx, view, caption):
    """Fig. 6: bottom views of the bed (``view="bed"``, radial projection of the
    shell) or of the planar flowing layer (``"layer"``), after ``fl_iterations``
    and a further half iteration."""

    def make(ctx, out_dir):
        import flowing_layer as fl

        s = ctx.settings
        p = ctx.protocol(tz, tx)
        pts, col = view_points(ctx, tz, tx, VIEW_POINTS[0] if s.quick else VIEW_POINTS[1])
        half = fl.flow(pts, p, "U", s.eps, p.actions[0].theta)
        fig, axes = new_figure(2)
        counts = {}
        what = "planar flowing layer (x, z)" if view == "layer" else "bed (shell, radial projection)"
        # at an integer time the next action is U, at a half time W
        for ax, q, when, action in ((axes[0], pts, f"{s.fl_iterations}", "U"),
                                    (axes[1], half, f"{s.fl_iterations} + 1/2", "W")):
            lay = np.asarray(fl.in_layer(q, p, action, s.eps), dtype=bool)
            sel = lay if view == "layer" else ~lay
            counts[when] = int(sel.sum())
            draw_raster(ax, hit_image(q[sel & (col == 0)], s.raster, view),
                        hit_image(q[sel & (col == 1)], s.raster, view))
            frame(ax, f"{what}\nafter {when} iterations")
            colour_key(ax, FL_COLOURS)
        fig.suptitle(f"{name}: ({tz}°, {tx}°), eps = {s.eps:g}, bottom views", fontsize=10)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        return {"files": [path.name],
                "numbers": {"protocol": [tz, tx], "eps": s.eps, "view": view,
                            "points_shown": counts, "points_total": int(len(pts))}, "claims": []}

    return Panel(name, f"{view} views, ({tz}, {tx}), eps = 0.15", (tz, tx), "views", make, caption)


def video_frames(settings, protocol):
    """Number of frames of an SI video."""
    n = sum(1 for a in protocol.actions if not a.identity)
    return 1 + settings.video_iterations * n * settings.video_frames_per_action


def video_panel(name, tz, tx, caption):
    """An SI video: ``video_iterations`` iterations of the bed and layer views."""

    def make(ctx, out_dir):
        import flowing_layer as fl
        from matplotlib.animation import FuncAnimation, PillowWriter

        from pwi_geom import atomic_write

        s = ctx.settings
        p = ctx.protocol(tz, tx)
        pts, col = view_points(ctx, tz, tx, VIDEO_POINTS[0] if s.quick else VIDEO_POINTS[1])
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
        fig, (a1, a2) = new_figure(2, size=3.6)

        def draw(i):
            a1.clear()
            a2.clear()
            q, action, label = frames[i]
            _draw_views(a1, a2, p, q, col, s.eps, action, raster)
            frame(a1, f"({tz}°, {tx}°) bed, bottom view\n{label}")
            frame(a2, f"flowing layer of {action}, bottom view\neps = {s.eps:g}")
            colour_key(a1, FL_COLOURS)
            return []

        draw(0)
        fig.tight_layout()
        anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
        path = out_dir / f"{name}.gif"
        atomic_write(path, lambda tmp: anim.save(tmp, writer=PillowWriter(fps=8)))
        return {"files": [path.name], "numbers": {"protocol": [tz, tx], "eps": s.eps,
                                                  "frames": len(frames), "points": int(len(pts)),
                                                  "iterations": s.video_iterations}, "claims": []}

    return Panel(name, f"animation, ({tz}, {tx}), eps = 0.15", (tz, tx), "video", make, caption)
