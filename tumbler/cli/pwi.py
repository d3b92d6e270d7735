"""Subcommands ``tumbler cells``, ``tumbler pwi`` and ``tumbler coverage``."""

from __future__ import annotations

import math
import sys

from .args import (add_deprecated_alias, add_json_arg, add_plot_arg, add_progress_arg, add_seed_arg, add_yes_arg,
                   check_outputs, parse_float, parse_int, parse_seed)
from .args import add_protocol_args as _protocol_args
from .args import progress_from_args, protocol_from_args


def register(sub):
    p = sub.add_parser("cells", help="exact periodic cells of the PWI (eps = 0)",
                       description="Find the periodic cells of the piecewise isometry exactly. "
                                   "Complete for every cell of period <= --max-period and area >= --min-area.")
    _protocol_args(p)
    p.add_argument("--max-period", default="12", metavar="P", help="largest period searched (default 12)")
    p.add_argument("--min-area", default="1e-4", metavar="A",
                   help="completeness threshold, steradians, 0 <= A < 2 pi (default 1e-4)")
    p.add_argument("--iterations", default="40", metavar="N",
                   help="iterations of the exceptional set drawn with --plot (default 40)")
    add_json_arg(p)
    add_plot_arg(p, "bottom view of the exceptional set with the cells")
    add_progress_arg(p)
    add_yes_arg(p)
    p.set_defaults(func=run_cells)

    q = sub.add_parser("pwi", help="the PWI exceptional set (blue/red), as the paper's Fig. 1d",
                       description="Push the U cut (blue) and W cut (red) forward exactly and draw them "
                                   "in the bottom view and the Lambert equal-area view.")
    _protocol_args(q)
    q.add_argument("--iterations", default="60", metavar="N", help="iterations (default 60)")
    add_plot_arg(q, "bottom and Lambert equal-area views of the exceptional set", required=True)
    q.add_argument("--cells", action="store_true", help="outline the cells of period <= 12")
    q.add_argument("--method", choices=("arcs", "points"), default="arcs",
                   help="'arcs': exact images of the cuts (default); 'points': the paper's float "
                        "picture, tracers seeded on the cuts and iterated (use for N in the thousands)")
    q.add_argument("--seeds", default="2000", metavar="S", help="tracers per cut for --method points")
    add_seed_arg(q, "where --method points places its tracers on the cuts")
    add_progress_arg(q)
    add_yes_arg(q)
    q.set_defaults(func=run_pwi)

    c = sub.add_parser("coverage", help="the mixing share pinned from both sides (certified bound, sampled estimate)",
                       description="Raise the period limit (then lower the area limit) of the exact cell search "
                                   "and the iterations of the sampled coverage outside the certified cells until "
                                   "coverage_upper - sampled_coverage <= --tolerance or a cap is reached.")
    _protocol_args(c)
    c.add_argument("--tolerance", default="0.02", metavar="T", help="target gap, 0 < T < 1 (default 0.02)")
    c.add_argument("--max-period-limit", default="40", metavar="PMAX",
                   help="cap on the period limit of the cell search (default 40)")
    c.add_argument("--min-area", default="1e-4", metavar="A",
                   help="area limit of the search to start with, steradians (default 1e-4)")
    c.add_argument("--min-area-limit", default=None, metavar="AMIN",
                   help="cap on lowering the area limit once PMAX is reached (default: --min-area, not lowered)")
    c.add_argument("--max-iterations", default="100000", metavar="NMAX",
                   help="cap on the backward iterations of the sampled estimate (default 100000)")
    c.add_argument("--surface-distance", default="1e-3", metavar="E",
                   help="angular distance to the free surface that counts, radians, 0 < E < pi/2 (default 1e-3)")
    add_deprecated_alias(c, "--eps", "--surface-distance", metavar="E")  # --eps is the layer thickness elsewhere
    c.add_argument("--pixels", default="400", metavar="N", help="pixels x pixels Lambert grid (default 400)")
    c.add_argument("--stall-gain", default=None, metavar="G",
                   help="double the iterations only while the last doubling raised the sampled estimate by at "
                        "least G, 0 <= G <= 1 (default: tolerance / 10; 0: always)")
    c.add_argument("--time-budget", default=None, metavar="S",
                   help="optional cap: no new round after S seconds (the result then depends on the machine)")
    add_json_arg(c)
    add_progress_arg(c)
    add_yes_arg(c)
    c.set_defaults(func=run_coverage)


def cells_json(proto, search, shown, max_period: int, min_area: float) -> dict:
    """The object ``tumbler cells --json`` prints: ``search`` has run (a
    :class:`pwi_geom.CellSearch`), ``shown`` are its cells of area upper bound
    ``>= min_area`` in the printed order.  ``periodic``/``periodic_period``
    and ``periodicity`` are the exact verdict of :func:`pwi_geom.periodicity`
    up to the level searched; a certified periodic protocol has
    ``coverage_upper`` exactly 0 (every point periodic)."""
    from pwi_geom import coverage_upper, periodicity, predicate_stats

    v = periodicity(search, search.level, stop=False, tiles=False)  # no further level: the verdict so far
    return {
        "protocol": proto.to_dict(),
        "max_period": max_period,
        "min_area_sr": min_area,
        "complete": f"all cells of period <= {max_period} and area >= {min_area} sr",
        "cells": [c.to_dict() for c in shown],
        "coverage_upper": 0.0 if v.periodic else coverage_upper(search.cells),
        "periodic": v.periodic,
        "periodic_period": v.level,
        "periodicity": v.to_dict(tiles=False),
        "coverage_by_period": [{"max_period": p, "cells": n, "coverage_upper": cv}
                               for p, n, cv in search.history],
        "atoms_final": len(search.partition.atoms),
        "predicates": predicate_stats(),
    }


def run_cells(args) -> int:
    from pwi_geom import CellSearch, coverage_upper

    proto = protocol_from_args(args)
    check_outputs(args, figures=["--plot"])
    P = parse_int(args.max_period, "--max-period", 1, 100000)
    A = parse_float(args.min_area, "--min-area", 0.0, 2 * math.pi)
    N = parse_int(args.iterations, "--iterations", 0, 100000)
    from .resources import check_time

    check_time(cell_search_seconds(P, A), f"--max-period {args.max_period} --min-area {args.min_area}", args.yes)
    search = CellSearch(proto, max_period=P, min_area=A)
    progress = progress_from_args(args)
    search.run(progress=progress)
    cells = search.sorted_cells()
    shown = search.sorted_cells(above_min_area=True)
    level = search.periodic_level  # certified periodic: every point periodic, coverage exactly 0
    cov = 0.0 if level else coverage_upper(cells)
    if args.plot:
        from pwi_geom import exceptional_set
        from pwi_geom import figure_cells

        figure_cells(proto, shown, args.plot, exceptional=exceptional_set(proto, N))
    if args.json:
        from pwi_geom import dumps_json

        out = cells_json(proto, search, shown, P, A)
        sys.stdout.write(dumps_json(out, indent=1) + "\n")
    else:
        print(f"{args.protocol_label}: {len(shown)} cells of period <= {P} with area >= {A} sr "
              f"(complete); coverage <= {cov:.6f}")
        if level:
            print(f"certified periodic at level {level}: every atom of f^{level} maps onto itself, coverage 0 exactly")
        print(f"{'period':>6} {'orbit':>5} {'shape':>7} {'radius_deg':>10} {'area_sr':>12} "
              f"{'rotation_deg':>12}  center")
        for c in shown:
            r = "" if c.radius_deg is None else f"{c.radius_deg:.6f}"
            print(f"{c.period:>6} {c.orbit:>5} {c.shape:>7} {r:>10} {c.area_sr:>12.6g} "
                  f"{c.rotation_deg:>12.6f}  ({c.center_float[0]:+.5f}, {c.center_float[1]:+.5f}, "
                  f"{c.center_float[2]:+.5f})")
        if args.plot:
            print(f"figure written to {args.plot}")
    return 0


def run_pwi(args) -> int:
    from pwi_geom import exceptional_set
    from pwi_geom import figure_exceptional

    from .resources import BASE_BYTES, PWI_POINTS_BYTES, PWI_POINTS_PER_S, check_memory, check_time

    proto = protocol_from_args(args)
    check_outputs(args, figures=["--plot"])
    if args.method == "points":
        N = parse_int(args.iterations, "--iterations", 1, 10 ** 6)
        S = parse_int(args.seeds, "--seeds", 1, 10 ** 7)
        seed = parse_seed(args.seed)
        what = f"--method points --iterations {args.iterations} --seeds {args.seeds}"
        check_memory(BASE_BYTES + PWI_POINTS_BYTES * N * S, what, "reduce --iterations or --seeds")
        check_time(2 * N * S / PWI_POINTS_PER_S, what, args.yes)
    else:
        N = parse_int(args.iterations, "--iterations", 0, 100000)
    cells = None
    if args.cells:
        from pwi_geom import find_cells
        cells = find_cells(proto, max_period=12, min_area=1e-4)
    if args.method == "points":
        from pwi_geom import exceptional_points
        from pwi_geom.plotting import figure_exceptional_points

        ex = exceptional_points(proto, N, S, seed=seed, progress=progress_from_args(args))
        figure_exceptional_points(proto, ex, args.plot, cells=cells)
        print(f"{args.protocol_label}: {ex['blue'].shape[1]} blue and {ex['red'].shape[1]} red tracers, "
              f"{N} iterations, seed {seed}; figure written to {args.plot}")
        return 0
    ex = exceptional_set(proto, N, progress=progress_from_args(args))
    figure_exceptional(proto, ex, args.plot, cells=cells)
    print(f"{args.protocol_label}: {len(ex['blue'])} blue and {len(ex['red'])} red arcs; figure written to {args.plot}")
    return 0


# lower bounds of the cost of tumbler coverage (measured on the 2-core machine, rounded up in speed):
# the cell search of (57, 57) took 1.4 s to P = 20 and 23 s to P = 40 at A = 1e-4 (about P^4);
# the sampler ran 3e7 to 6e7 pixel-iterations per second and thread.
COVERAGE_CELL_SECONDS_P20 = 0.1
COVERAGE_PIXEL_ITERATIONS_PER_S = 2e8
COVERAGE_BYTES_PER_PIXEL = 120


def cell_search_seconds(max_period: int, min_area: float | None = None) -> float:
    """A lower bound of the time of the exact cell search to ``max_period`` (about
    ``P^4``; ``min_area`` 0 prunes nothing: ten times longer at least)."""
    return COVERAGE_CELL_SECONDS_P20 * (max_period / 20) ** 4 * (10 if min_area == 0 else 1)


def run_coverage(args) -> int:
    from pwi_geom import converged_coverage, converged_cost, dumps_json

    from .resources import BASE_BYTES, check_memory, check_time

    proto = protocol_from_args(args)
    T = parse_float(args.tolerance, "--tolerance", 0.0, 1.0, lo_open=True)
    P = parse_int(args.max_period_limit, "--max-period-limit", 1, 100000)
    A = parse_float(args.min_area, "--min-area", 0.0, 2 * math.pi)
    Amin = A if args.min_area_limit is None else parse_float(args.min_area_limit, "--min-area-limit", 0.0, A,
                                                             hi_open=False)
    N = parse_int(args.max_iterations, "--max-iterations", 1, 10 ** 7)
    distance = parse_float(args.surface_distance, "--surface-distance", 0.0, math.pi / 2, lo_open=True)
    px = parse_int(args.pixels, "--pixels", 2, 20000)
    budget = None if args.time_budget is None else parse_float(args.time_budget, "--time-budget", 0.0, 1e9,
                                                               lo_open=True)
    what = f"--max-period-limit {args.max_period_limit} --max-iterations {args.max_iterations} --pixels {args.pixels}"
    seconds, nbytes = converged_cost(P, A, Amin, px, N)  # at the caps, as the atlas
    check_memory(BASE_BYTES + nbytes, what, "reduce --pixels")
    if budget is not None:
        seconds = min(seconds, budget)
    check_time(seconds, what, args.yes)
    show = progress_from_args(args)

    def progress(rec):
        if show:
            print(f"P <= {rec['max_period']}, A >= {rec['min_area']:g}: coverage_upper {rec['coverage_upper']:.4f}; "
                  f"N = {rec['iterations']}: sampled_coverage {rec['sampled_coverage']:.4f}; gap {rec['gap']:+.4f}",
                  file=sys.stderr)

    stall = None if args.stall_gain is None else parse_float(args.stall_gain, "--stall-gain", 0.0, 1.0,
                                                             hi_open=False)
    r = converged_coverage(proto, T, P, min_area=A, min_area_limit=Amin, surface_distance=distance, pixels=px, max_iterations=N,
                           stall_gain=stall,
                           time_budget=budget, progress=progress)
    if args.json:
        sys.stdout.write(dumps_json(r, indent=1) + "\n")
        return 0
    if r["periodic"]:
        print(f"{args.protocol_label}: certified periodic at level {r['periodic_period']} (every point periodic): "
              f"coverage 0 exactly")
        return 0
    state = "converged" if r["converged"] else f"not converged (stopped by {', '.join(r['stopped_by'])})"
    print(f"{args.protocol_label}: coverage in [{r['sampled_coverage']:.4f}, {r['coverage_upper']:.4f}], "
          f"gap {r['gap']:+.4f}, {state}")
    print(f"  coverage_upper {r['coverage_upper']:.6f}: certified, {r['n_cells']} cells of period <= "
          f"{r['max_period']} (complete for area >= {r['min_area']:g} sr)")
    print(f"  sampled_coverage {r['sampled_coverage']:.6f}: surface distance {r['surface_distance']:g} rad, N = {r['iterations']}, "
          f"{r['pixels']} x {r['pixels']} pixels ({r['outside_share']:.4f} of them outside the cells)")
    return 0
