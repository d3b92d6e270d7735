"""Residence time against island size at eps > 0, island tubes against cones.

Not a benchmark (bench/run skips it): the study behind the "Scaling over eps"
table of docs/diffusion.md, about 3.5 minutes on 2 cores.

Run:  python bench/scaling_eps.py
"""

from __future__ import annotations

import time

from pwi_geom import Protocol
from diffusion import default_regions, scaling_study

CASES = [((57, 57), 0.05, 0.027), ((57, 57), 0.10, 0.027), ((57, 57), 0.15, 0.027), ((90, 90), 0.15, 0.027),
         ((57, 57), 0.15, 0.014)]


def main():
    for tubes in (True, False):
        t0 = time.perf_counter()
        cases = []
        for (tz, tx), eps, d in CASES:
            p = Protocol(tz, tx)
            regs = default_regions(p, eps, max_period=3 if (tz, tx) == (57, 57) else 2, tubes=tubes)
            cases.append({"protocol": p, "eps": eps, "diameter": d, "regions": regs, "radial": "free"})
        out = scaling_study(cases, tracers=1000, iterations=2000, seed=0, progress=False)
        print("tubes" if tubes else "cones", f"({time.perf_counter() - t0:.0f} s)")
        for pt in out["points"]:
            print(f"  ({pt['protocol']['theta_z']}, {pt['protocol']['theta_x']}, {pt['protocol']['axis_angle']}) eps {pt['eps']} d {pt['diameter']:.3f} {pt['name']} "
                  f"size/d {pt['size_R'] / pt['diameter']:.1f} T {pt['mean_residence']:.1f} "
                  f"[{pt['ci95'][0]:.1f}, {pt['ci95'][1]:.1f}] (size/d)^2 {pt['diffusive_estimate']:.0f}")
        f = out["fit"]
        if f:
            print(f"  fit exponent {f['exponent']:.2f} +- {f['exponent_err']:.2f} ({f['n']} points)")


if __name__ == "__main__":
    main()
