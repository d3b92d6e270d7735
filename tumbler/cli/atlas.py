"""Subcommand ``tumbler atlas``: exact cells and mixing over a grid of protocols."""

from __future__ import annotations

import math
import sys
from fractions import Fraction

#: values of one range (START:STOP:STEP) at the most
MAX_POINTS = 10 ** 6


#: angles of a grid are limited to a million degrees (the grid's labels are floats)
MAX_ANGLE = 10 ** 6


def parse_range(text, name: str, *, lo=None, hi=None, lo_open: bool = False) -> list[Fraction]:
    """``START:STOP:STEP`` (degrees, STOP included) or one angle, as exact Fractions.

    Errors (one line, naming the option): empty, non-numeric, step <= 0,
    STOP < START, values outside ``[lo, hi]``.
    """
    from pwi_geom import format_degrees, parse_degrees
    from pwi_geom.angles import AngleBoundError

    s = "" if text is None else str(text).strip()
    form = "an angle or START:STOP:STEP in degrees (e.g. 0:90:1)"
    if not s:
        raise ValueError(f"{name} must be {form}, got an empty range")
    parts = s.split(":")
    if len(parts) not in (1, 3):
        raise ValueError(f"{name} must be {form}, got {s!r}")
    try:
        vals = [parse_degrees(p.strip(), name) for p in parts]
    except AngleBoundError:
        raise  # the shared bound, as every subcommand says it
    except (ValueError, TypeError):
        raise ValueError(f"{name} must be {form} with numbers, got {s!r}") from None
    if len(vals) == 1:
        out = vals
    else:
        a, b, step = vals
        if step <= 0:
            raise ValueError(f"{name}: STEP must be > 0, got {format_degrees(step)} in {s!r}")
        if b < a:
            raise ValueError(f"{name}: STOP {format_degrees(b)} is below START {format_degrees(a)} in {s!r} "
                             "(ranges go up and include STOP)")
        n = int((b - a) // step) + 1
        if n > MAX_POINTS:
            raise ValueError(f"{name}: {s!r} has {n} values, more than {MAX_POINTS}")
        if (b - a) % step:
            last = a + (n - 1) * step
            raise ValueError(f"{name}: STOP {format_degrees(b)} is not START plus a whole number of STEPs in "
                             f"{s!r} (the range would end at {format_degrees(last)}); use STOP "
                             f"{format_degrees(last)} or {format_degrees(last + step)}")
        out = [a + k * step for k in range(n)]
    for v in out:
        if abs(v) > MAX_ANGLE:
            raise ValueError(f"{name} values must be in [-{MAX_ANGLE}, {MAX_ANGLE}] degrees, got {s[:40]!r}")
        if (lo is not None and (v <= lo if lo_open else v < lo)) or (hi is not None and v >= hi):
            lb = "(" if lo_open else "["
            raise ValueError(f"{name} values must be in {lb}{lo}, {hi}) degrees, got {format_degrees(v)} in {s!r}")
    return out


#: option -> the parameter of tumbler.atlas.atlas it sets (its default and range are the library's)
PARAMETERS = {"--theta-z": "theta_z", "--theta-x": "theta_x", "--axis-angle": "axis_angle", "--sense": "sense",
              "--max-period": "max_period", "--min-area": "min_area", "--phi": "phi",
              "--phi-surface-distance": "phi_surface_distance",
              "--phi-iterations": "phi_iterations", "--phi-pixels": "phi_pixels", "--eps": "eps",
              "--out": "store", "--workers": "workers", "--block-size": "block_size", "--no-symmetry": "symmetry",
              "--progress": "progress", "--yes": "confirm"}


def library_values() -> dict:
    """The defaults of :func:`tumbler.atlas.atlas` and the ranges of its integer
    parameters (``{"max_period": {"default": 20, "lo": 1, "hi": 100000}, ...}``)."""
    import importlib
    import inspect

    from tumbler.atlas import INT_RANGES, MAX_POINTS

    atlas = importlib.import_module("tumbler.atlas.atlas").atlas  # the module's (tumbler.atlas.atlas is the function)
    out = {}
    for name, par in inspect.signature(atlas).parameters.items():
        lo, hi = INT_RANGES.get(name, (None, None))
        out[name] = {"default": par.default, "lo": lo, "hi": hi}
    out["max_points"] = MAX_POINTS
    return out


def register(sub):
    from .args import add_deprecated_alias, add_json_arg, add_out_arg, add_plot_arg, add_progress_arg, add_workers_arg, add_yes_arg

    p = sub.add_parser("atlas", help="exact cells and mixing over a grid of protocols",
                       description="Evaluate every protocol of a grid (theta_z x theta_x x axis angle): exact "
                                   "cells complete to --max-period and --min-area, the certified mixing bound, "
                                   "certified periodicity, optionally Phi and flowing-layer islands. Ranges "
                                   "are START:STOP:STEP in degrees and include STOP. Points conjugate by a "
                                   "mirror or by the exchange theta_z <-> theta_x are filled from a computed "
                                   "protocol (the cells; Phi by the mirrors only; the islands never).")
    templates = []  # (action, help with {default}, {lo}, {hi} of the library parameter), filled when shown

    def lib(action, template):
        templates.append((action, template))
        return action

    p.add_argument("--theta-z", required=True, metavar="START:STOP:STEP", help="U angles, degrees")
    p.add_argument("--theta-x", required=True, metavar="START:STOP:STEP", help="W angles, degrees")
    p.add_argument("--axis-angle", default="90", metavar="G|START:STOP:STEP",
                   help="axis angles, 0 < G < 180 degrees (default 90)")
    p.add_argument("--sense", choices=("paper", "right"), default="paper",
                   help="rotation senses: 'paper' (the default: U left-handed, W right-handed) or 'right' "
                        "(both actions right-handed)")
    lib(p.add_argument("--max-period", default=None, metavar="P"),
        "largest period of the cells, an integer in [{lo}, {hi}] (default {default})")
    lib(p.add_argument("--min-area", default=None, metavar="A"),
        "completeness threshold, steradians, 0 <= A < 2 pi (default {default})")
    p.add_argument("--phi", action="store_true", help="also the sampled coverage Phi (backward pixel method)")
    lib(p.add_argument("--phi-surface-distance", default=None, metavar="E"),
        "Phi: distance to the free surface, radians, 0 < E < pi/2 (default {default})")
    add_deprecated_alias(p, "--phi-eps", "--phi-surface-distance", metavar="E")
    lib(p.add_argument("--phi-iterations", default=None, metavar="N"),
        "Phi: backward iterations, an integer in [{lo}, {hi}] (default {default})")
    lib(p.add_argument("--phi-pixels", default=None, metavar="N"),
        "Phi: N x N pixels, an integer in [{lo}, {hi}] (default {default})")
    lib(p.add_argument("--eps", action="append", default=None, metavar="E"),
        "flowing-layer islands at layer thickness E, 0 <= E < 0.5 (repeatable; periods <= {fl_max_period}, "
        "section r = 0.9)")
    p.add_argument("--tolerance", default=None, metavar="T",
                   help="also the converged coverage of every protocol, as tumbler coverage: the period limit and "
                        "the iterations are raised until the gap is at most T, 0 < T < 1, or a cap is reached "
                        "(filled by the mirrors only)")
    p.add_argument("--max-period-limit", default=None, metavar="PMAX",
                   help="--tolerance: cap on the period limit (default 40)")
    p.add_argument("--min-area-limit", default=None, metavar="AMIN",
                   help="--tolerance: cap on lowering the area limit once PMAX is reached (default: --min-area)")
    p.add_argument("--max-iterations", default=None, metavar="NMAX",
                   help="--tolerance: cap on the backward iterations (default 100000)")
    p.add_argument("--coverage-surface-distance", default=None, metavar="E",
                   help="--tolerance: distance to the free surface, radians (default 1e-3)")
    p.add_argument("--coverage-pixels", default=None, metavar="N", help="--tolerance: N x N pixels (default 400)")
    add_out_arg(p, "STORE.zarr", "zarr store (a name ending in .zarr; an empty folder is used), written as "
                "computed by one run at a time; rerun to continue")
    g = p.add_mutually_exclusive_group()
    add_workers_arg(g)
    g.add_argument("--scheduler", default=None, metavar="ADDRESS", help="dask scheduler address")
    lib(p.add_argument("--block-size", default=None, metavar="N"),
        "protocols to compute per task, in whole theta_z rows, an integer in [{lo}, {hi}] (default {default})")
    p.add_argument("--no-symmetry", dest="symmetry", action="store_false",
                   help="compute every grid point (no filling by symmetry)")
    add_plot_arg(p, "maps over (theta_z, theta_x), one row per axis angle")
    add_json_arg(p, "grid and protocols")
    lib(add_yes_arg(p, "a grid of more than {max_points} points"), None)
    add_progress_arg(p)
    p.set_defaults(func=run_atlas)

    def fill_help():
        from .args import _fmt_bound

        values = library_values()
        for action, template in templates:
            if template is None:
                template = action.help
            param = values[PARAMETERS[action.option_strings[0]]]
            action.help = template.format(default=param["default"], lo=_fmt_bound(param["lo"]),
                                          hi=_fmt_bound(param["hi"]), max_points=_fmt_bound(values["max_points"]),
                                          fl_max_period=values["fl_max_period"]["default"])
        p.help_hook = None  # once

    p.help_hook = fill_help


def run_atlas(args) -> int:
    from pwi_geom import FIGURE_SUFFIXES, check_output_path, check_output_paths, dumps_json

    from .args import parse_float, parse_int, parse_workers, progress_from_args

    lib = library_values()

    def given(opt, parse):
        """The option's value parsed, or the library's default when it is not given."""
        v = getattr(args, opt.lstrip("-").replace("-", "_"))
        par = lib[PARAMETERS[opt]]
        return par["default"] if v is None else parse(v, opt, par)

    def integer(v, opt, par):
        return parse_int(v, opt, par["lo"], par["hi"])

    tz = parse_range(args.theta_z, "--theta-z")
    tx = parse_range(args.theta_x, "--theta-x")
    G = parse_range(args.axis_angle, "--axis-angle", lo=0, hi=180, lo_open=True)

    n = len(tz) * len(tx) * len(G)
    if n > lib["max_points"] and not args.yes:
        raise ValueError(f"the grid has {n} protocols, more than {lib['max_points']}; add --yes to run it")
    P = given("--max-period", integer)
    A = given("--min-area", lambda v, opt, par: parse_float(v, opt, 0.0, 2 * math.pi))
    phi_given = [o for o in ("--phi-surface-distance", "--phi-iterations", "--phi-pixels")
                 if getattr(args, o.lstrip("-").replace("-", "_")) is not None]
    if phi_given and not args.phi:
        raise ValueError(f"{phi_given[0]} sets Phi, which is computed only with --phi; add --phi or leave it out")
    phi_distance = given("--phi-surface-distance", lambda v, opt, par: parse_float(v, opt, 0.0, math.pi / 2, lo_open=True))
    phi_n = given("--phi-iterations", integer)
    phi_px = given("--phi-pixels", integer)
    conv = {}
    conv_given = [o for o, v in (("--max-period-limit", args.max_period_limit), ("--min-area-limit", args.min_area_limit),
                            ("--max-iterations", args.max_iterations), ("--coverage-surface-distance", args.coverage_surface_distance),
                            ("--coverage-pixels", args.coverage_pixels)) if v is not None]
    if conv_given and args.tolerance is None:
        raise ValueError(f"{conv_given[0]} sets the converged coverage, which is computed only with --tolerance; add "
                         "--tolerance or leave it out")
    if args.tolerance is not None:
        conv["tolerance"] = parse_float(args.tolerance, "--tolerance", 0.0, 1.0, lo_open=True)
        conv["max_period_limit"] = parse_int(args.max_period_limit or "40", "--max-period-limit", 1, 100000)
        if args.min_area_limit is not None:
            conv["min_area_limit"] = parse_float(args.min_area_limit, "--min-area-limit", 0.0, A, hi_open=False)
        conv["max_iterations"] = parse_int(args.max_iterations or "100000", "--max-iterations", 1, 10 ** 7)
        conv["coverage_surface_distance"] = parse_float(args.coverage_surface_distance or "1e-3", "--coverage-surface-distance", 0.0, math.pi / 2,
                                           lo_open=True)
        conv["coverage_pixels"] = parse_int(args.coverage_pixels or "400", "--coverage-pixels", 2, 20000)
    eps = [parse_float(e, "--eps", 0.0, 0.5) for e in (args.eps or [])]
    if len(set(eps)) != len(eps):
        raise ValueError("--eps must not repeat a thickness")
    workers = parse_workers(args.workers)
    if workers is None and args.scheduler is None:
        from .resources import usable_cpus

        workers = usable_cpus()  # the default of every subcommand: all usable CPUs
    block_size = given("--block-size", integer)
    check_output_paths({"--plot": args.plot}, {"--plot": FIGURE_SUFFIXES})
    check_output_path(args.out, "--out", directory=True, suffixes=(".zarr",))
    client = None
    if args.scheduler is not None:
        from diffusion import connect

        client = connect(args.scheduler, name="--scheduler")
    progress = progress_from_args(args)
    from tumbler.atlas import atlas, atlas_json, figure_atlas

    import warnings

    from tumbler.atlas import AtlasStoreWarning

    shown = warnings.showwarning

    def note(message, category, *rest, **kw):  # what the run mended in a store: one line each
        if issubclass(category, AtlasStoreWarning):
            print(f"tumbler atlas: note: {message}", file=sys.stderr)
        else:
            shown(message, category, *rest, **kw)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", AtlasStoreWarning)
            warnings.showwarning = note
            ds = atlas(tz, tx, G, sense=args.sense, max_period=P, min_area=A, phi=args.phi, phi_surface_distance=phi_distance,
                       phi_iterations=phi_n, phi_pixels=phi_px, eps=eps, symmetry=args.symmetry, store=args.out,
                       executor=client, workers=workers, block_size=block_size, progress=progress,
                       confirm=args.yes, names={param: opt for opt, param in PARAMETERS.items()}, **conv)
    finally:
        if client is not None:
            client.close()
    _note_reduced(tz, tx)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        plt.close(figure_atlas(ds, args.plot))
    if args.json:
        sys.stdout.write(dumps_json(atlas_json(ds)) + "\n")
    else:
        c = ds["computed"].values
        print(f"atlas of {n} protocol{'s' if n != 1 else ''} (cells of {int(c.sum())} computed, {int(n - c.sum())} filled by symmetry); "
              f"cells complete to period {P}, area {A} sr")
        for line in _summary_lines(ds):
            print(line)
        if args.out:
            print(f"store: {args.out}")
        if args.plot:
            print(f"figure written to {args.plot}")
    return 0


def _summary_lines(ds) -> list[str]:
    """The text summary: the least bound and the periodic protocols among those
    that turn about both axes (single-axis protocols are trivially periodic),
    Phi's range and, per eps, where islands survive."""
    import numpy as np

    tz, tx, G = (ds[d].values for d in ("theta_z", "theta_x", "axis_angle"))
    both = ((tz % 180 != 0)[:, None, None] & (tx % 180 != 0)[None, :, None]) & np.ones(len(G), bool)

    def at(idx):
        i, j, k = idx
        return f"(theta_z, theta_x, G) = ({tz[i]:g}, {tx[j]:g}, {G[k]:g})"

    out = []
    per = ds["periodic"].values
    per_both = np.argwhere(per & both)
    shown = ", ".join(at(p) for p in per_both[:5]) + (", ..." if len(per_both) > 5 else "")
    out.append(f"certified periodic: {int(per.sum())} of {per.size}, {len(per_both)} of them turning about both "
               f"axes{': ' + shown if len(per_both) else ''}")
    cov = np.where(both & ~per, ds["coverage_upper"].values, np.inf)
    if np.isfinite(cov).any():
        i = np.unravel_index(int(np.argmin(cov)), cov.shape)
        out.append(f"least coverage bound of a non-periodic two-axis protocol: {cov[i]:.6f} at {at(i)}")
    if "phi" in ds:
        phi = ds["phi"].values
        out.append(f"Phi: {np.nanmin(phi):.4f} to {np.nanmax(phi):.4f} (median {np.nanmedian(phi):.4f})")
    if "converged" in ds:
        conv, gap = ds["converged"].values, ds["coverage_gap"].values
        out.append(f"converged coverage: {int(conv.sum())} of {conv.size} within the tolerance; gap "
                   f"{np.nanmin(gap):+.4f} to {np.nanmax(gap):+.4f} (median {np.nanmedian(gap):+.4f})")
    if "fl_island_area_sr" in ds:
        for e, ev in enumerate(ds["eps"].values):
            area = ds["fl_island_area_sr"].values[..., e]
            ok = both & np.isfinite(area)
            n_isl = int((area[ok] >= 0.01).sum())
            line = f"eps = {ev:g}: islands of at least 0.01 sr at {n_isl} of {int(ok.sum())} two-axis protocols"
            if n_isl:
                i = np.unravel_index(int(np.nanargmax(np.where(ok, area, -1))), area.shape)
                line += f"; the most, {area[i]:.3f} sr, at {at(i)}"
            out.append(line)
    return out


def _note_reduced(tz, tx) -> None:
    """As the model subcommands: say which angles were computed reduced modulo
    180 (the grid keeps its labels)."""
    from pwi_geom import format_degrees

    for name, vals in (("--theta-z", tz), ("--theta-x", tx)):
        off = [v for v in vals if not 0 <= v < 180]
        if off:
            print(f"tumbler atlas: note: {name} {format_degrees(off[0])} is computed as "
                  f"{format_degrees(off[0] % 180)} (angles reduced modulo 180; {len(off)} such value"
                  f"{'s' if len(off) > 1 else ''}, the grid keeps them as given)", file=sys.stderr)
