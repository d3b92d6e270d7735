"""Why a converged-coverage gap stays open: raise each cap alone on a sample.

    python bench/coverage_gap_cause.py docs/coverage_domain_g90.json [--sample 12] [--seed 1]
        [--max-period-limit 60] [--max-iterations 128000] [--min-area-limit 1e-5] [--json OUT.json]
        [--caps period,area,iterations] [--open] [--workers 2]

Takes, from a domain record written by ``bench/coverage_domain.py --json``,
a seeded random sample of the protocols whose run stopped with the sampled
side standing still and the period cap reached (``sampled_stalled`` and
``max_period_limit``, off the single-axis lines), and reruns each at the
record's tolerance and pixels three times, raising one cap at a time:

* ``period``: ``--max-period-limit`` (the exact side searches cells of higher
  period: if the gap is held by cells of period above the record's cap, the
  bound falls);
* ``area``: the area limit lowered to ``--min-area-limit`` at the record's
  period cap (smaller cells);
* ``iterations``: the sampled side iterated to ``--max-iterations`` with no
  stall rule (if the gap is held by orbits that fill slowly, the sampled
  estimate rises).

Prints per protocol the gap and both sides for the record and each rerun,
and ``RESULT`` lines: the median change of each side per cap, and how many
sampled gaps each cap closes to the tolerance.

``--sample 0`` takes every such protocol; ``--open`` every protocol whose gap
is open (the single-axis lines and the slow filling ones too), and then
also reports the record's share pinned within the tolerance if each rerun
replaced its protocol.  ``--json`` is rewritten after every protocol and a
rerun of the same command resumes from it; ``--workers`` processes share
the protocols (the numbers do not depend on it).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import time


def _rerun(tz, tx, G, tol, pixels, **kw):
    from pwi_geom import Protocol, converged_coverage

    t0 = time.monotonic()
    r = converged_coverage(Protocol(tz, tx, G), tol, pixels=pixels, **kw)
    return {k: r[k] for k in ("coverage_upper", "sampled_coverage", "gap", "max_period", "min_area", "iterations",
                              "n_cells", "stopped_by")} | {"seconds": round(time.monotonic() - t0, 2)}


def _protocol_runs(task):
    tz, tx, G, tol, pixels, caps, P0, a = task
    out = {}
    if "period" in caps:
        out["period"] = _rerun(tz, tx, G, tol, pixels, max_period_limit=a["max_period_limit"])
    if "area" in caps:
        out["area"] = _rerun(tz, tx, G, tol, pixels, max_period_limit=P0, min_area_limit=a["min_area_limit"])
    if "iterations" in caps:
        out["iterations"] = _rerun(tz, tx, G, tol, pixels, max_period_limit=P0,
                                   max_iterations=a["max_iterations"], stall_gain=0.0)
    return out


def _cell(x, cap, side):
    return f"{x[cap][side]:.4f}, {x[cap]['gap']:.4f}" if cap in x else "-"


def main(argv=None):
    from diffusion import Runner

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("record", help="a domain record (bench/coverage_domain.py --json)")
    ap.add_argument("--sample", type=int, default=12, help="protocols sampled (0: all)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--open", action="store_true", help="every open gap, not only the stalled ones")
    ap.add_argument("--caps", default="period,area,iterations")
    ap.add_argument("--max-period-limit", type=int, default=60)
    ap.add_argument("--max-iterations", type=int, default=128000)
    ap.add_argument("--min-area-limit", type=float, default=1e-5)
    ap.add_argument("--pixels", type=int, default=200, help="the record's pixels (default 200)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", default=None, metavar="OUT.json")
    a = ap.parse_args(argv)
    caps = tuple(c for c in a.caps.split(",") if c)
    if not caps or set(caps) - {"period", "area", "iterations"}:
        raise SystemExit(f"--caps: a comma-separated subset of period,area,iterations, got {a.caps!r}")
    with open(a.record) as fh:
        rec = json.load(fh)
    tol = rec["tolerance"]
    settings = {"record": a.record, "tolerance": tol, "seed": a.seed, "sample": a.sample, "open": a.open,
                "caps": list(caps), "max_period_limit": a.max_period_limit, "max_iterations": a.max_iterations,
                "min_area_limit": a.min_area_limit, "pixels": a.pixels}
    done = {}
    if a.json and os.path.exists(a.json):
        with open(a.json) as fh:
            old = json.load(fh)
        if {k: old.get(k) for k in settings} != settings:
            raise SystemExit(f"{a.json} was made with other settings; not resumed")
        done = {(r["theta_z"], r["theta_x"], r["axis_angle"]): r for r in old["runs"]}
    kw = {"max_period_limit": a.max_period_limit, "min_area_limit": a.min_area_limit,
          "max_iterations": a.max_iterations}
    runs, totals = [], []
    for grid in rec["axis_angles"]:
        f = grid["protocol_fields"]
        rows = [dict(zip(f, p)) for p in grid["protocols"]]
        if a.open:
            chosen = [r for r in rows if r["gap"] > tol]
        else:
            chosen = [r for r in rows if {"sampled_stalled", "max_period_limit"} <= set(r["stopped_by"])
                      and r["gap"] > tol and r["theta_z"] % 180 and r["theta_x"] % 180]
        pick = chosen if a.sample == 0 else random.Random(a.seed).sample(chosen, min(a.sample, len(chosen)))
        G = grid["G"]
        totals.append((G, len(rows), sum(r["gap"] <= tol for r in rows), pick))
        print(f"G = {G:g}: {len(chosen)} protocols chosen, {len(pick)} rerun")
        print("| theta_z, theta_x | record: bound, sampled, gap | P <= %d: bound, gap | A >= %g: bound, gap "
              "| N <= %d: sampled, gap |" % (a.max_period_limit, a.min_area_limit, a.max_iterations))
        print("|---|---|---|---|---|")
        todo = []
        for r in pick:
            key = (r["theta_z"], r["theta_x"], G)
            if key in done:
                runs.append(done[key])
            else:
                todo.append(r)

        def show(x):
            r = x["record"]
            print(f"| {x['theta_z']:g}, {x['theta_x']:g} | {r['coverage_upper']:.4f}, {r['sampled_coverage']:.4f}, "
                  f"{r['gap']:.4f} | {_cell(x, 'period', 'coverage_upper')} | {_cell(x, 'area', 'coverage_upper')} "
                  f"| {_cell(x, 'iterations', 'sampled_coverage')} |", flush=True)

        for x in runs:
            show(x)
        with Runner(None, a.workers, max_tasks=max(1, len(todo))) as run:
            def on_done(i, res):
                r = todo[i]
                x = {"theta_z": r["theta_z"], "theta_x": r["theta_x"], "axis_angle": G, "record": r, **res}
                runs.append(x)
                show(x)
                if a.json:
                    from pwi_geom import atomic_write_text, dumps_json

                    atomic_write_text(a.json, dumps_json({**settings, "runs": runs}, indent=1) + "\n")

            queue = list(range(len(todo)))
            while queue or run.in_flight:
                while queue and not run.full:
                    i = queue.pop(0)
                    r = todo[i]
                    run.submit(i, _protocol_runs, (r["theta_z"], r["theta_x"], G, tol, a.pixels, caps,
                                                   r["max_period"], kw))
                run.wait(on_done)
    if not runs:
        return

    def med(vals):
        return statistics.median(vals)

    print(f"RESULT gap_cause_sample {len(runs)} protocols")
    for cap, side in (("period", "coverage_upper"), ("area", "coverage_upper"), ("iterations", "sampled_coverage")):
        if cap not in caps:
            continue
        d = [x[cap][side] - x["record"][side] for x in runs]
        closed = sum(x[cap]["gap"] <= tol for x in runs)
        print(f"RESULT gap_cause_{cap}_median_change_of_{side} {med(d):+.4f} share")
        print(f"RESULT gap_cause_{cap}_median_gap {med([x[cap]['gap'] for x in runs]):.4f} share")
        print(f"RESULT gap_cause_{cap}_closed {closed} of {len(runs)}")
        print(f"RESULT gap_cause_{cap}_median_seconds {med([x[cap]['seconds'] for x in runs]):.1f} s")
        if a.open and a.sample == 0:
            for G, n, pinned, pick in totals:
                c = sum(x[cap]["gap"] <= tol for x in runs if x["axis_angle"] == G)
                print(f"RESULT gap_cause_G{G:g}_pinned_within_{tol:g}_with_{cap}_raised {(pinned + c) / n:.4f} "
                      f"fraction (was {pinned / n:.4f}; {c} of {len(pick)} open gaps closed)")


if __name__ == "__main__":
    main()
