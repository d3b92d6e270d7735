"""Subcommands ``tumbler section`` and ``tumbler islands`` (flowing-layer model)."""

from __future__ import annotations

import sys

from .args import (add_json_arg, add_model_args, add_plot_arg, add_progress_arg, add_protocol_args, add_seed_arg,
                   add_radius_arg, add_yes_arg)
from .args import check_outputs, parse_seed, progress_from_args, protocol_from_args
from .args import parse_float as _float
from .args import parse_int as _int


def _protocol_args(p):
    add_protocol_args(p)
    add_model_args(p)


def register(sub):
    p = sub.add_parser("section", help="Poincare section of the flowing-layer model (blue/red tracers)",
                       description="Seed tracers on the layer interface on the shell |p| = R (blue at t = 0, "
                                   "red at t = 1/2), iterate, and save/draw the stroboscopic section "
                                   "(bottom view).")
    _protocol_args(p)
    add_radius_arg(p, "radius of the seed sphere |p| = R, units of the tumbler radius (default 0.9)")
    p.add_argument("--tracers", default="1000", metavar="N", help="tracers of each colour (default 1000)")
    p.add_argument("--iterations", default="500", metavar="N", help="iterations (default 500)")
    add_seed_arg(p, "turns the seed circle by a random angle")
    add_plot_arg(p, "bed and flowing-layer bottom views")
    p.add_argument("--cells", action="store_true", help="overlay the PWI cells on --plot")
    p.add_argument("--npz", metavar="FILE", help="save the section (float32 blue/red arrays, .npz)")
    add_progress_arg(p)
    add_yes_arg(p)
    p.set_defaults(func=run_section)

    q = sub.add_parser("islands", help="periodic orbits and islands of the flowing-layer model",
                       description="Find periodic orbits (Newton on f^p(x) = x), classify them by the "
                                   "eigenvalues of D f^p, and measure the islands of the elliptic ones.")
    _protocol_args(q)
    q.add_argument("--max-period", default="4", metavar="P", help="largest period (default 4)")
    add_radius_arg(q, "radius of the section sphere |p| = R, units of the tumbler radius (default 0.9)")
    q.add_argument("--grid", default="6000", metavar="N", help="scan points on the hemisphere (default 6000)")
    q.add_argument("--cells", action="store_true",
                   help="also start Newton from the PWI cell centres (and draw the cells on --plot)")
    add_json_arg(q)
    q.add_argument("--tubes", action="store_true",
                   help="also follow each elliptic island through the ball (its area on spheres "
                        "|p| = 0.05, 0.10, ..., 0.95; about 0.5 s per island)")
    add_plot_arg(q, "the section with the island boundaries")
    add_progress_arg(q)
    add_yes_arg(q)
    q.set_defaults(func=run_islands)


def run_section(args) -> int:
    from flowing_layer import poincare_section, save_section

    from .resources import (BASE_BYTES, SECTION_BYTES, SECTION_PLOT_BYTES, SECTION_TRACER_ITERATIONS_PER_S,
                            check_memory, check_time)

    proto = protocol_from_args(args)
    check_outputs(args, figures=["--plot"], files={"--npz": (".npz",)})
    eps = _float(args.eps, "--eps", 0.0, 0.5)
    r = _float(args.radius, "--radius", 0.0, 1.0, lo_open=True, hi_open=False)
    n = _int(args.tracers, "--tracers", 1, 10 ** 7)
    it = _int(args.iterations, "--iterations", 0, 10 ** 7)
    seed = parse_seed(args.seed)
    if args.cells and not args.plot:
        raise ValueError("--cells needs --plot")
    units = 2 * n * (it + 1)
    what = f"--tracers {args.tracers} --iterations {args.iterations}"
    check_memory(BASE_BYTES + units * (SECTION_PLOT_BYTES if args.plot else SECTION_BYTES) / 2, what,
                 "reduce --tracers or --iterations")
    check_time(units / SECTION_TRACER_ITERATIONS_PER_S, what, args.yes)
    sec = poincare_section(proto, eps, radius=r, tracers=n, iterations=it, seed=seed,
                           interface=args.interface, progress=progress_from_args(args))
    if args.npz:
        save_section(sec, args.npz)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from flowing_layer.plotting import plot_section_figure

        plot_section_figure(sec, args.plot, cells=True if args.cells else None)
    print(f"{args.protocol_label} eps={eps:g} interface={args.interface} radius={r:g} seed={seed}: "
          f"{n} blue + {n} red tracers, {it} iterations" + (f"; saved {args.npz}" if args.npz else "")
          + (f"; figure {args.plot}" if args.plot else ""))
    return 0


def islands_json(proto, eps: float, interface: str, radius: float, max_period: int, islands) -> dict:
    """The object ``tumbler islands --json`` prints (without ``--tubes``)."""
    return {"protocol": proto.to_dict(), "eps": eps, "interface": interface, "radius": radius,
            "max_period": max_period,
            "size_measure": {"area_sr": "solid angle (steradians) of the island cross-section on the named "
                                        "surface (area on that sphere / its radius^2)",
                             "radius_deg": "angular radius (degrees) of the cap of equal solid angle; "
                                           "null for hyperbolic orbits"},
            "islands": [i.to_dict() for i in islands]}


def run_islands(args) -> int:
    from flowing_layer import find_islands

    from .resources import BASE_BYTES, ISLANDS_GRID_BYTES, ISLANDS_GRID_PERIOD2_PER_S, check_memory, check_time

    proto = protocol_from_args(args)
    check_outputs(args, figures=["--plot"])
    eps = _float(args.eps, "--eps", 0.0, 0.5)
    P = _int(args.max_period, "--max-period", 1, 50)
    r = _float(args.radius, "--radius", 0.0, 1.0, lo_open=True)
    g = _int(args.grid, "--grid", 100, 10 ** 7)
    what = f"--grid {args.grid} --max-period {args.max_period}"
    check_memory(BASE_BYTES + ISLANDS_GRID_BYTES * g, what, "reduce --grid")
    check_time(g * P * P / ISLANDS_GRID_PERIOD2_PER_S, what, args.yes)
    progress = progress_from_args(args)
    isl = find_islands(proto, eps, max_period=P, radius=r, interface=args.interface, grid=g,
                       use_cells=args.cells, progress=progress)
    tubes = {}
    if args.tubes:
        from flowing_layer import island_tube

        tubes = {id(i): island_tube(proto, eps, i, progress=progress) for i in isl if i.kind == "elliptic"}
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from flowing_layer import poincare_section
        from flowing_layer.plotting import plot_section_figure

        sec = poincare_section(proto, eps, radius=r if r > eps else 0.9, tracers=500, iterations=300,
                               interface=args.interface)
        plot_section_figure(sec, args.plot, islands=[i for i in isl if i.kind == "elliptic"],
                            cells=True if args.cells else None)
    if args.json:
        out = islands_json(proto, eps, args.interface, r, P, isl)
        if args.tubes:
            out["size_measure"]["tube"] = ("cross-sections of the island on spheres |p| = radius (area as "
                                           "above, on that sphere), where the family of periodic points reaches")
            for d, i in zip(out["islands"], isl):
                if id(i) in tubes:
                    d["tube"] = tubes[id(i)].to_dict()["sections"]
        from pwi_geom import dumps_json

        sys.stdout.write(dumps_json(out, indent=1) + "\n")
        return 0
    print(f"{args.protocol_label} eps={eps:g} interface={args.interface}: {len(isl)} periodic points "
          f"(period <= {P}, section sphere r = {r:g})")
    print(f"{'period':>6} {'orbit':>5} {'kind':>10} {'area_sr':>9} {'+-':>7} {'radius_deg':>10}  center  [surface]")
    for i in isl:
        c = ", ".join(f"{v:+.4f}" for v in i.center)
        err = f"{i.area_error_sr:>7.4f}" if i.kind == "elliptic" else f"{'':>7}"
        rd = "" if i.radius_deg is None else f"{i.radius_deg:.4f}"
        print(f"{i.period:>6} {i.orbit:>5} {i.kind:>10} {i.area_sr:>9.4f} {err} {rd:>10}  ({c})  "
              f"[{i.surface}]" + ("  (below resolution)" if i.below_resolution else ""))
        if id(i) in tubes:
            t = tubes[id(i)]
            print("         tube: " + ", ".join(f"{r:.2f}: {s.area_sr:.4f}" for r, s in zip(t.radii, t.sections))
                  + " (|p|: area_sr)")
    return 0
