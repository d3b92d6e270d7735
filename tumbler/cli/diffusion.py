"""``tumbler residence`` and ``tumbler track`` (registered by ``pwi_geom._cli``)."""

from __future__ import annotations

import sys

from .args import protocol_from_args


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "residence", help="Monte Carlo residence times of tracers in the islands (collisional diffusion)",
        description="Seed tracers in the islands of a protocol (PWI cells for eps = 0, flowing-layer "
                    "islands for eps > 0), apply one Gaussian kick of rms DIAMETER per layer pass, and "
                    "report the residence time in each island set with a 95% confidence interval.")
    p.add_argument("theta_z", help="angle of action U (degrees: 57, 57.5 or 115/2)")
    p.add_argument("theta_x", help="angle of action W (degrees)")
    p.add_argument("--eps", type=float, required=True, help="flowing layer thickness, 0 <= E < 0.5 (0: the PWI)")
    p.add_argument("--diameter", type=float, default=None,
                   help="rms displacement per layer pass in units of R (default 1.89/70)")
    p.add_argument("--tracers", type=int, default=1000, help="number of tracers (default 1000)")
    p.add_argument("--iterations", type=int, default=500, help="iterations per tracer (default 500)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: all CPUs)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask scheduler address (tcp://host:port) to run the chunks on a cluster")
    p.add_argument("--checkpoint", default=None, metavar="DIR",
                   help="checkpoint directory: an interrupted run resumes from it")
    p.add_argument("--where", choices=["islands", "everywhere"], default="islands",
                   help="seed tracers uniformly in the islands (default) or on the whole shell")
    p.add_argument("--shell", type=float, default=0.9, help="tracer radius in units of R (default 0.9)")
    p.add_argument("--radial", choices=["fixed", "free"], default=None,
                   help="kick tangentially keeping the radius, or in 3-D (default: fixed at eps=0, free otherwise)")
    p.add_argument("--max-period", type=int, default=4, help="largest island period (default 4)")
    p.add_argument("--min-area", type=float, default=0.01, help="smallest island area in sr (default 0.01)")
    p.add_argument("--axis-angle", default="90", help="angle of the second axis from z (degrees, default 90)")
    p.add_argument("--sense", choices=("paper", "right"), default="paper",
                   help="rotation senses: 'paper' (MODEL.md) or 'right' (both right-handed)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", default=None, metavar="FILE", help="write the residence-time distributions")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_residence)

    t = subparsers.add_parser(
        "track", help="classify an experimental tracer track into the islands and report its sojourns",
        description="Read a tracer track (CSV: iteration and x, y, z or bottom-view x, z; mm or units of R), "
                    "validate it, classify every iteration into the islands of a protocol and report "
                    "iterations in each island set, visits, mean per visit and residence times.")
    t.add_argument("file", help="CSV file of the track")
    t.add_argument("theta_z", help="angle of action U (degrees: 57, 57.5 or 115/2)")
    t.add_argument("theta_x", help="angle of action W (degrees)")
    t.add_argument("--eps", type=float, required=True, help="flowing layer thickness (0: PWI cells)")
    t.add_argument("--radius-mm", type=float, default=70.0, help="tumbler radius in mm (default 70)")
    t.add_argument("--units", choices=["mm", "R"], default="mm", help="units of the positions (default mm)")
    t.add_argument("--shell", type=float, default=0.9,
                   help="radius (units of R) a bottom-view point is lifted onto (default 0.9)")
    t.add_argument("--beyond-shell", choices=["error", "rim"], default="error",
                   help="bottom view: a point outside the shell's horizontal radius is an error "
                        "(default) or placed on the rim y = 0 (counted in the output)")
    t.add_argument("--axis-angle", default="90", help="angle of the second axis from z (degrees, default 90)")
    t.add_argument("--sense", choices=("paper", "right"), default="paper", help="rotation senses")
    t.add_argument("--max-period", type=int, default=4, help="largest island period (default 4)")
    t.add_argument("--min-area", type=float, default=0.01, help="smallest island area in sr (default 0.01)")
    t.add_argument("--compare", type=int, default=0, metavar="N",
                   help="also run N virtual experiments (same start, same length) and compare")
    t.add_argument("--diameter", type=float, default=None, help="rms per pass for --compare")
    t.add_argument("--seed", type=int, default=0, help="random seed of --compare (default 0)")
    t.add_argument("--workers", type=int, default=None, help="local worker processes for --compare "
                                                             "(default: all CPUs)")
    t.add_argument("--json", action="store_true", help="print the result as JSON")
    t.add_argument("--plot", default=None, metavar="FILE", help="write the itinerary coloured by island set")
    t.set_defaults(func=run_track)


def _protocol(args):
    return protocol_from_args(args)


def _check_out(path):
    import os

    if path is not None:
        d = os.path.dirname(os.path.abspath(path)) or "."
        if not os.path.isdir(d):
            raise ValueError(f"--plot: folder {d!r} does not exist")


def run_residence(args) -> int:

    from diffusion.executor import connect
    from diffusion import DEFAULT_DIAMETER
    from diffusion import run_study
    from pwi_geom import dumps_json

    prot = _protocol(args)
    _check_out(args.plot)
    for name in ("tracers", "iterations"):
        v = getattr(args, name)
        if v < 1:
            raise ValueError(f"--{name} must be an integer >= 1, got {v}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    d = DEFAULT_DIAMETER if args.diameter is None else args.diameter
    import concurrent.futures as cf

    client = connect(args.scheduler) if args.scheduler else None
    try:
        res = run_study(prot, args.eps, diameter=d, n_tracers=args.tracers, n_iter=args.iterations,
                        seed=args.seed, where=args.where, shell=args.shell, radial=args.radial,
                        executor=client, workers=args.workers, checkpoint=args.checkpoint,
                        progress=not (args.no_progress or args.json) and sys.stderr.isatty(),
                        max_period=args.max_period, min_area=args.min_area)
    except cf.BrokenExecutor as exc:
        hint = f"; rerun the same command to resume from {args.checkpoint}" if args.checkpoint else \
            "; use --checkpoint DIR to make runs resumable"
        raise ValueError(f"a worker process died ({exc}){hint}") from None
    finally:
        if client is not None:
            client.close()
    out = res.to_dict()
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from diffusion.plotting import plot_residence_distribution
        from pwi_geom import save_figure

        ax = plot_residence_distribution(res.stats, kind="initial" if args.where == "islands" else "all")
        ax.set_title(f"{prot!r}, eps = {args.eps}, d = {d:.4g}")
        ax.figure.tight_layout()
        save_figure(ax.figure, args.plot, dpi=120, close=True)
    if args.json:
        print(dumps_json(out, indent=1))
        return 0
    print(f"{prot!r}  eps = {out['eps']}  d = {out['diameter']:.4g} R  tracers = {out['n_tracers']}  "
          f"iterations = {out['n_iter']}  seed = {out['seed']}  passes/iteration = "
          f"{out['passes_per_iteration']:.3f}")
    if not out["islands"]:
        print("no islands")
    print(f"{'set':>4} {'period':>6} {'size':>7} {'mean_res':>9} {'ci95':>21} {'n':>6} {'cens':>6} "
          f"{'escape/it':>9} {'(size/d)^2':>10}")
    for isl in out["islands"]:
        ci = isl["ci95"]
        fmt = lambda x: "inf" if x is None else f"{x:.4g}"
        print(f"{isl['name']:>4} {isl['period']:>6} {isl['size']:>7.4f} {fmt(isl['mean_residence']):>9} "
              f"{'[' + fmt(ci[0]) + ', ' + fmt(ci[1]) + ']':>21} {isl['n_sojourns']:>6} "
              f"{isl['n_censored']:>6} {fmt(isl['escape_rate']):>9} {fmt(isl['diffusive_estimate']):>10}")
    for isl in out["islands"]:
        hops = ", ".join(f"{k}: {v}" for k, v in isl["hops"].items())
        print(f"  after leaving {isl['name']}, next island entered: {hops}")
    return 0


def run_track(args) -> int:

    from diffusion import DEFAULT_DIAMETER
    from diffusion import virtual_experiment
    from pwi_geom import dumps_json
    from diffusion import comparison_table, read_track, track_statistics

    import os

    prot = _protocol(args)
    _check_out(args.plot)
    if not os.path.isfile(args.file):
        raise ValueError(f"FILE: no track file {args.file!r}")
    tr = read_track(args.file, units=args.units, radius_mm=args.radius_mm, shell=args.shell,
                    beyond_shell=args.beyond_shell)
    stats, labels, rs = track_statistics(tr, prot, args.eps, max_period=args.max_period,
                                         min_area=args.min_area)
    summ = stats.summary("all")
    out = {"file": args.file, "protocol": prot.to_dict(), "eps": args.eps, "view": tr.view,
           "n_iter": tr.n_iter, "first_iteration": int(tr.iterations[0]), "n_on_rim": tr.n_on_rim,
           "outside": int(stats.outside_time()[0]),
           "islands": [{**s, "orbit": d["orbit"], "members": d["members"], "size": d["size"] * args.shell}
                       for s, d in zip(summ, rs.describe())],
           "labels": [int(x) for x in labels]}
    if args.compare:
        d = DEFAULT_DIAMETER if args.diameter is None else args.diameter
        ve = virtual_experiment(prot, args.eps, rs, n_repeats=args.compare, n_iter=tr.n_iter,
                                start=tr.positions[0], shell=float(__import__("numpy").linalg.norm(tr.positions[0])),
                                seed=args.seed, diameter=d, workers=args.workers, progress=False)
        out["comparison"] = comparison_table(stats, ve)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from diffusion.plotting import plot_itinerary
        from pwi_geom import save_figure

        ax = plot_itinerary(tr.positions, labels, rs)
        ax.set_title(f"{args.file}: {prot!r}")
        ax.figure.tight_layout()
        save_figure(ax.figure, args.plot, dpi=120, close=True)
    if args.json:
        print(dumps_json(out, indent=1))
        return 0
    print(f"{args.file}: {tr.view} track, {tr.n_iter} iterations, {prot!r}, eps = {args.eps}"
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
