"""``tumbler residence`` and ``tumbler track`` (collisional diffusion)."""

from __future__ import annotations

import math

from .args import (add_json_arg, add_model_args, add_plot_arg, add_progress_arg, add_protocol_args, add_seed_arg,
                   add_radius_arg, add_workers_arg)
from .args import add_yes_arg, check_outputs, parse_float, parse_int, parse_seed, parse_workers
from .args import progress_from_args, protocol_from_args


def _island_args(p):
    p.add_argument("--max-period", default="4", metavar="P", help="largest island period (default 4)")
    p.add_argument("--min-area", default="0.01", metavar="A",
                   help="smallest island area in steradians, 0 <= A < 2 pi (default 0.01)")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "residence", help="Monte Carlo residence times of tracers in the islands (collisional diffusion)",
        description="Seed tracers in the islands of a protocol (PWI cells for eps = 0, flowing-layer "
                    "islands for eps > 0), apply one Gaussian kick of rms DIAMETER per layer pass, and "
                    "report the residence time in each island set with a 95% confidence interval.")
    add_protocol_args(p)
    add_model_args(p)
    p.add_argument("--diameter", default=None, metavar="D",
                   help="rms displacement per layer pass in units of R (default 1.89/70)")
    p.add_argument("--tracers", default="1000", metavar="N", help="number of tracers (default 1000)")
    p.add_argument("--iterations", default="500", metavar="N", help="iterations per tracer (default 500)")
    add_seed_arg(p, workers=True)
    add_workers_arg(p)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask scheduler address (tcp://host:port) to run the chunks on a cluster")
    p.add_argument("--checkpoint", default=None, metavar="DIR",
                   help="checkpoint directory: an interrupted run resumes from it")
    p.add_argument("--where", choices=["islands", "everywhere"], default="islands",
                   help="seed tracers uniformly in the islands (default) or on the whole shell")
    add_radius_arg(p, "radius of the tracers' shell |p| = R, units of the tumbler radius (default 0.9)")
    p.add_argument("--radial", choices=["fixed", "free"], default=None,
                   help="kick tangentially keeping the radius, or in 3-D (default: fixed at eps=0, free otherwise)")
    _island_args(p)
    add_json_arg(p)
    add_plot_arg(p, "the residence-time distributions")
    add_progress_arg(p)
    add_yes_arg(p)
    p.set_defaults(func=run_residence)

    t = subparsers.add_parser(
        "track", help="classify an experimental tracer track into the islands and report its sojourns",
        description="Read a tracer track (CSV: iteration and x, y, z or bottom-view x, z; mm or units of R), "
                    "validate it, classify every iteration into the islands of a protocol and report "
                    "iterations in each island set, visits, mean per visit and residence times.")
    t.add_argument("file", metavar="FILE", help="CSV file of the track")
    add_protocol_args(t)
    add_model_args(t)
    t.add_argument("--radius-mm", default="70", metavar="MM", help="tumbler radius in mm (default 70)")
    t.add_argument("--units", choices=["mm", "R"], default="mm", help="units of the positions (default mm)")
    add_radius_arg(t, "radius (units of R) a bottom-view point is lifted onto (default 0.9)")
    t.add_argument("--beyond-shell", choices=["error", "rim"], default="error",
                   help="bottom view: a point outside the shell's horizontal radius is an error "
                        "(default) or placed on the rim y = 0 (counted in the output)")
    _island_args(t)
    t.add_argument("--compare", default="0", metavar="N",
                   help="also run N virtual experiments (same start, same length) and compare (default 0)")
    t.add_argument("--diameter", default=None, metavar="D", help="rms per pass for --compare (units of R)")
    add_seed_arg(t, "of --compare", workers=True)
    add_workers_arg(t, "local worker processes for --compare")
    add_json_arg(t)
    add_plot_arg(t, "the itinerary coloured by island set")
    add_progress_arg(t)
    add_yes_arg(t)
    t.set_defaults(func=run_track)


def _model_numbers(args):
    """``--eps``, ``--max-period``, ``--min-area``, ``--diameter`` (None: the library's default)."""
    eps = parse_float(args.eps, "--eps", 0.0, 0.5)
    P = parse_int(args.max_period, "--max-period", 1, 50)
    A = parse_float(args.min_area, "--min-area", 0.0, 2 * math.pi)
    # the upper bound is the library's (diffusion checks --diameter before computing)
    d = None if args.diameter is None else parse_float(args.diameter, "--diameter", 0.0, math.inf)
    return eps, P, A, d


def _check_run(what, eps, n_tracers, n_iter, workers, yes):
    """Memory and time of ``n_tracers x n_iter`` tracer-iterations on ``workers`` processes."""
    from diffusion import check_resources, estimate_resources, usable_cpus

    # the library's estimate, made here before the islands are searched; the
    # fastest kind of each model, so that only surely absurd runs are refused
    nw = workers or usable_cpus()
    est = estimate_resources(n_tracers, n_iter, 1, record=False, n_chunks=nw, workers=nw,
                             processes=nw if nw > 1 else 0, kind="pwi_discs" if eps == 0 else "flowing_layer")
    check_resources(est, confirm=yes, what=what, how="pass --yes")


def _save_plot(path, title, plot, *plot_args, **plot_kw):
    """Draw ``plot(*plot_args, **plot_kw)`` (an Axes-returning diffusion plot) with ``title`` into ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    from pwi_geom import save_figure

    ax = plot(*plot_args, **plot_kw)
    ax.set_title(title)
    ax.figure.tight_layout()
    save_figure(ax.figure, path, dpi=120, close=True)


def run_residence(args) -> int:
    prot = protocol_from_args(args)
    check_outputs(args, figures=["--plot"], folders=["--checkpoint"])
    eps, P, A, d = _model_numbers(args)
    n_tracers = parse_int(args.tracers, "--tracers", 1, 10 ** 9)
    n_iter = parse_int(args.iterations, "--iterations", 1, 10 ** 15)
    seed = parse_seed(args.seed)
    radius = parse_float(args.radius, "--radius", 0.0, 1.0, lo_open=True, hi_open=False)
    workers = None if args.scheduler else parse_workers(args.workers)
    if args.scheduler and args.workers is not None:
        workers = parse_int(args.workers, "--workers", 1, 10 ** 6)
    if not args.scheduler:  # a cluster's size and speed are not known here
        _check_run(f"--tracers {args.tracers} --iterations {args.iterations}", eps, n_tracers, n_iter,
                   workers, args.yes)

    import concurrent.futures as cf

    from diffusion import DEFAULT_DIAMETER, run_study
    from diffusion import connect
    from pwi_geom import dumps_json

    d = DEFAULT_DIAMETER if d is None else d

    client = connect(args.scheduler, name="--scheduler") if args.scheduler else None
    try:
        res = run_study(prot, eps, diameter=d, tracers=n_tracers, iterations=n_iter,
                        seed=seed, where=args.where, radius=radius, radial=args.radial,
                        executor=client, workers=workers, checkpoint=args.checkpoint,
                        progress=progress_from_args(args), max_period=P, min_area=A,
                        interface=args.interface, confirm=args.yes)
    except cf.BrokenExecutor as exc:
        hint = f"; rerun the same command to resume from {args.checkpoint}" if args.checkpoint else \
            "; use --checkpoint DIR to make runs resumable"
        raise ValueError(f"a worker process died ({exc}){hint}") from None
    finally:
        if client is not None:
            client.close()
    out = res.to_dict()
    if args.plot:
        from diffusion.plotting import plot_residence_distribution

        _save_plot(args.plot, f"{args.protocol_label}, eps = {eps:g}, d = {d:.4g}", plot_residence_distribution,
                   res.stats, kind="initial" if args.where == "islands" else "all")
    if args.json:
        print(dumps_json(out, indent=1))
        return 0
    print(f"{args.protocol_label}  eps = {out['eps']}  d = {out['diameter']:.4g} R  tracers = {out['tracers']}  "
          f"iterations = {out['iterations']}  seed = {out['seed']}  passes/iteration = "
          f"{out['passes_per_iteration']:.3f}")
    if not out["islands"]:
        print("no islands")
    print(f"{'set':>4} {'period':>6} {'size':>7} {'mean_res':>9} {'ci95':>21} {'n':>6} {'cens':>6} "
          f"{'escape/it':>9} {'(size/d)^2':>10}")
    size_key = "size_R"
    for isl in out["islands"]:
        ci = isl["ci95"]
        fmt = lambda x: "inf" if x is None else f"{x:.4g}"
        print(f"{isl['name']:>4} {isl['period']:>6} {isl[size_key]:>7.4f} {fmt(isl['mean_residence']):>9} "
              f"{'[' + fmt(ci[0]) + ', ' + fmt(ci[1]) + ']':>21} {isl['n_sojourns']:>6} "
              f"{isl['n_censored']:>6} {fmt(isl['escape_rate']):>9} {fmt(isl['diffusive_estimate']):>10}")
    for isl in out["islands"]:
        hops = ", ".join(f"{k}: {v}" for k, v in isl["hops"].items())
        print(f"  after leaving {isl['name']}, next island entered: {hops}")
    return 0


def run_track(args) -> int:
    import os

    prot = protocol_from_args(args)
    check_outputs(args, figures=["--plot"])
    eps, P, A, d = _model_numbers(args)
    radius_mm = parse_float(args.radius_mm, "--radius-mm", 0.0, 1e6, lo_open=True)
    radius = parse_float(args.radius, "--radius", 0.0, 1.0, lo_open=True, hi_open=False)
    n_compare = parse_int(args.compare, "--compare", 0, 10 ** 7)
    seed = parse_seed(args.seed)
    workers = parse_workers(args.workers)
    if not os.path.isfile(args.file):
        raise ValueError(f"FILE: no track file {args.file!r}")

    import numpy as np

    from diffusion import DEFAULT_DIAMETER, comparison_table, read_track, track_statistics, virtual_experiment
    from pwi_geom import dumps_json

    tr = read_track(args.file, units=args.units, radius_mm=radius_mm, radius=radius,
                    beyond_shell=args.beyond_shell)
    if n_compare:
        _check_run(f"--compare {args.compare} on a track of {tr.n_iter} iterations", eps, n_compare,
                   tr.n_iter, workers, args.yes)
    stats, labels, rs = track_statistics(tr, prot, eps, max_period=P, min_area=A)
    summ = stats.summary("all")
    out = {"file": args.file, "protocol": prot.to_dict(), "eps": eps, "view": tr.view,
           "iterations": tr.n_iter, "first_iteration": int(tr.iteration[0]), "n_on_rim": tr.n_on_rim,
           "outside": int(stats.outside_time()[0]),
           "islands": [{**s, "orbit": d["orbit"], "members": d["members"], "size_R": d["size_R"]}
                       for s, d in zip(summ, rs.describe(radius=radius))],
           "labels": [int(x) for x in labels]}
    if n_compare:
        d = DEFAULT_DIAMETER if d is None else d
        ve = virtual_experiment(prot, eps, rs, n_repeats=n_compare, iterations=tr.n_iter,
                                start=tr.positions[0], radius=float(np.linalg.norm(tr.positions[0])),
                                seed=seed, diameter=d, workers=workers, progress=progress_from_args(args),
                                interface=args.interface, confirm=args.yes)
        out["comparison"] = comparison_table(stats, ve)
    if args.plot:
        from diffusion.plotting import plot_itinerary

        _save_plot(args.plot, f"{args.file}: {prot!r}", plot_itinerary, tr.positions, labels, rs)
    if args.json:
        print(dumps_json(out, indent=1))
        return 0
    print(f"{args.file}: {tr.view} track, {tr.n_iter} iterations, {args.protocol_label}, eps = {eps:g}"
          + (f" ({tr.n_on_rim} points beyond the shell placed on the rim)" if tr.n_on_rim else ""))
    for s in out["islands"]:
        print(f"  {s['name']} (period {s['period']}): {s['time_in']} iterations in {s['visits']} visits "
              f"(mean {s['mean_per_visit']:.3g} per visit)")
    print(f"  outside: {out['outside']} iterations")
    for r in out.get("comparison", []):
        def g(x):
            return "-" if x is None else format(x, ".4g")

        m = r["model_median"]
        rng = "" if r["model_p5"] is None and r["model_p95"] is None else \
            f" [5-95%: {g(r['model_p5'])}, {g(r['model_p95'])}]"
        print(f"  {r['quantity']:<28} experiment {r['experiment']:>8.4g}   model median {g(m):>8}{rng}")
    return 0
