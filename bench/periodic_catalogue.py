"""The catalogue of periodic protocols on the plane theta_z = theta_x.

    python bench/periodic_catalogue.py OUT.json [--denominators 2,3,4,5,6,8,10,12] [--senses right,paper]
        [--max-period 60] [--resume]

Writes the JSON of :func:`tumbler.periodic.periodic_catalogue` (rewritten after
every candidate, so an interrupted run keeps what it decided).  The docs page
``docs/periodic.md`` quotes the run recorded in ``docs/periodic_catalogue.json`` (denominators up to 12, levels up to 60, stopped after 76 of 132 candidates).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from pwi_geom import dumps_json
from tumbler.periodic import decide_candidate, plane_candidates


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--denominators", default="2,3,4,5,6,8,10,12")
    ap.add_argument("--senses", default="right")
    ap.add_argument("--max-period", type=int, default=60)
    ap.add_argument("--max-atoms", type=int, default=4000)
    ap.add_argument("--resume", action="store_true", help="keep the candidates OUT already holds")
    a = ap.parse_args(argv)
    dens = tuple(int(x) for x in a.denominators.split(","))
    senses = tuple(a.senses.split(","))
    cands = plane_candidates(dens, senses)
    # cheapest fields first (by the lcm of the two denominators), so that a run stopped early
    # has decided whole classes of denominators rather than a prefix in alpha
    from math import lcm

    cands.sort(key=lambda c: (lcm(c.alpha.denominator, c.beta.denominator), c.sense, c.alpha, c.beta))
    rows, counts, t0 = [], {}, time.monotonic()
    done = {}
    if a.resume and os.path.exists(a.out):  # candidates an earlier run of the same settings decided
        with open(a.out) as fh:
            old = json.load(fh)
        if (old["denominators"], old["senses"], old["max_period"], old["max_atoms"]) != (
                list(dens), list(senses), a.max_period, a.max_atoms):
            raise SystemExit(f"{a.out} was made with other settings; not resumed")
        done = {(r["sense"], r["alpha"], r["beta"]): r for r in old["candidates"]}
    for i, c in enumerate(cands):
        key = (c.sense, str(c.alpha), str(c.beta))
        if key in done:
            rows.append(done[key])
            counts[done[key]["verdict"]] = counts.get(done[key]["verdict"], 0) + 1
            continue
        r = decide_candidate(c, a.max_period, a.max_atoms)
        r.pop("tiles", None) if r.get("verdict") != "periodic" else None
        rows.append({"sense": c.sense, "alpha": str(c.alpha), "beta": str(c.beta), "theta": c.theta,
                     "axis_angle": c.axis_angle, "theta_deg": c.theta_deg, "axis_angle_deg": c.axis_angle_deg, **r})
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
        print(f"{i + 1}/{len(cands)} {c.sense} {c.alpha} {c.beta} {c.theta_deg:.4f} {c.axis_angle_deg:.4f} "
              f"{r['verdict']} {r.get('periodic_period', '')} {r.get('seconds', '')}", file=sys.stderr, flush=True)
        out = {"denominators": list(dens), "senses": list(senses), "max_period": a.max_period,
               "max_atoms": a.max_atoms, "n_candidates": len(cands), "done": i + 1, "counts": counts,
               "seconds": round(time.monotonic() - t0, 1), "candidates": rows}
        with open(a.out + ".tmp", "w") as fh:
            fh.write(dumps_json(out, indent=1) + "\n")
        os.replace(a.out + ".tmp", a.out)


if __name__ == "__main__":
    main()
