"""Subcommand ``tumbler periodic``: certified periodic protocols of the plane theta_z = theta_x."""

from __future__ import annotations

import sys

from .args import (add_out_arg, add_progress_arg, add_workers_arg, add_yes_arg, check_outputs, parse_int,
                   parse_workers, progress_from_args)

#: seconds per candidate for the estimate (the recorded catalogue, denominators up to 12 on the
#: 2-core machine: 0.04 to 700 s, median 4 s, mean 26 s; below the median so that a refusal is sure)
SECONDS_PER_CANDIDATE = 2.0


def register(sub):
    p = sub.add_parser("periodic", help="certified periodic protocols on the plane theta_z = theta_x",
                       description="Enumerate the protocols of the plane theta_z = theta_x whose half map "
                                   "g = W o M has both rotoreflection angles rational multiples of pi "
                                   "(denominators from --denominators), and decide each exactly: certified "
                                   "periodic (least level n, tiles, pointwise period), certified non-periodic "
                                   "(a disc cell of infinite-order rotation) or undecided up to --max-period.")
    p.add_argument("--denominators", default="2,3,4,6", metavar="Q,...",
                   help="denominators q of the rotoreflection angles pi*a/q, integers in [2, 60] "
                        "(default 2,3,4,6; 5, 8, 10, 12 add angles whose cosines need square roots)")
    p.add_argument("--alpha", default=None, metavar="A,...",
                   help="only the candidates whose smaller rotoreflection angle is pi*A, A fractions in (0, 1) "
                        "(e.g. 1/3,1/5; any denominator); default: every angle of --denominators")
    p.add_argument("--sense", choices=("right", "paper", "both"), default="both",
                   help="rotation senses enumerated (default both)")
    p.add_argument("--max-period", default="60", metavar="P",
                   help="largest level searched per candidate, 1 <= P <= 200 (default 60; the pi/5, 3 pi/5 candidate is periodic at level 30)")
    p.add_argument("--max-atoms", default="4000", metavar="N",
                   help="a candidate whose partition exceeds N atoms is undecided at that level (default 4000)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_out_arg(p, "FILE.json", "also write the catalogue to FILE.json, rewritten after every decided candidate; "
                                "if FILE.json holds a catalogue of the same settings, its decided candidates are "
                                "kept (an interrupted run resumes)")
    add_workers_arg(p, "local worker processes deciding candidates (the verdicts do not depend on it)")
    add_progress_arg(p)
    add_yes_arg(p)
    p.set_defaults(func=run_periodic)


def _denominators(text: str) -> tuple[int, ...]:
    parts = [s.strip() for s in str(text).split(",") if s.strip()]
    if not parts:
        raise ValueError(f"--denominators must be integers in [2, 60] separated by commas, got {text!r}")
    return tuple(sorted({parse_int(s, "--denominators", 2, 60) for s in parts}))


def run_periodic(args) -> int:
    from pwi_geom import dumps_json

    from ..periodic import periodic_catalogue

    dens = _denominators(args.denominators)
    P = parse_int(args.max_period, "--max-period", 1, 200)
    N = parse_int(args.max_atoms, "--max-atoms", 1, 10 ** 6)
    from .resources import usable_cpus

    workers = parse_workers(args.workers) or usable_cpus()  # the default of every subcommand
    senses = ("right", "paper") if args.sense == "both" else (args.sense,)
    alphas = None if args.alpha is None else [a.strip() for a in str(args.alpha).split(",") if a.strip()]
    check_outputs(args, files={"--out": (".json",)})
    from ..periodic import count_plane_candidates
    from .resources import check_time

    try:
        n = count_plane_candidates(dens, senses, alphas)  # checks the alphas, as the library says them
    except ValueError as exc:
        if not str(exc).startswith("alphas must"):
            raise
        raise ValueError("--alpha" + str(exc)[len("alphas"):]) from None
    check_time(SECONDS_PER_CANDIDATE * n / workers, f"--denominators {','.join(map(str, dens))}: {n} candidates "
               f"on {workers} worker(s)", args.yes)
    try:
        cat = periodic_catalogue(dens, senses, P, N, alphas=alphas, workers=workers, out=args.out,
                                 progress=progress_from_args(args))
    except ValueError as exc:
        if not str(exc).startswith("out: "):
            raise
        raise ValueError("--" + str(exc)) from None
    rows, counts = cat["candidates"], cat["counts"]
    if args.json:
        sys.stdout.write(dumps_json(cat, indent=1) + "\n")
        return 0
    print(f"{len(rows)} candidates ({cat['family']}): " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
    for r in rows:
        head = (f"{r['sense']:>5} alpha=pi*{r['alpha']} beta=pi*{r['beta']}: theta_z = theta_x = {r['theta_z']} "
                f"({r['theta_deg']:.6f}), G = {r['axis_angle']} ({r['axis_angle_deg']:.6f}): {r['verdict']}")
        if r["verdict"] == "periodic":
            print(f"{head} at level {r['periodic_period']}, {r['n_tiles']} tiles, pointwise period "
                  f"{r['pointwise_period']}")
            for t in r["tiles"]:
                area = t["area"] or f"[{t['area_interval_sr'][0]:.12f}, {t['area_interval_sr'][1]:.12f}]"
                print(f"      tile {t['word']}: {t['shape']}, area {area} sr, f^{r['periodic_period']} of order "
                      f"{t['rotation_order']}, orbit {t['orbit']} of {t['orbit_length']} tiles, period {t['period']}")
        elif r["verdict"] == "non-periodic":
            w = r["witness"]
            print(f"{head}: disc cell of period {w['period']} (radius {w['radius_deg']:.4f} deg), rotation "
                  f"{w['rotation_deg']:.6f} deg of infinite order")
        elif r["verdict"] == "undecided":
            print(f"{head} up to level {r['searched_period']}" + (f" ({r['stopped_by']})" if r.get("stopped_by") else ""))
        else:
            print(f"{head}: {r['reason']}")
    return 0
