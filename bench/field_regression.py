"""Rational-degree protocols keep the cyclotomic fast path.

Two workloads (``--workload``), each timed in the code of this tree and in a
base checkout beside it (for example a git worktree of the commit before the
general number field), the two run alternately in separate processes,
``--repeat`` times each; prints the times and the median ratio new/base:

* ``cells``: ``find_cells(Protocol(57, 57), max_period=P, min_area=1e-4)``;
* ``atlas``: the seeded sample of the 1-degree G = 90 domain of
  ``bench/bench_atlas.py`` (``--sample`` protocols, the atlas quantities of each
  by ``tumbler.atlas.protocol_summary`` at P <= 20, A >= 1e-4 sr), after one
  warm-up protocol.

The results (cell counts; the sample's bounds) must agree, or the run stops.

    git worktree add /tmp/tumbler-base <base-commit>
    python -m bench.field_regression --base /tmp/tumbler-base --repeat 5 [--workload atlas]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys

CODE = """
import time
from pwi_geom import Protocol, find_cells
p = Protocol(57, 57)
p.exact_actions
t = time.perf_counter()
cells = find_cells(p, max_period={P}, min_area=1e-4)
print(time.perf_counter() - t, len(cells))
"""


ATLAS_CODE = """
import random, time
from pwi_geom import Protocol
from tumbler.atlas import protocol_summary
rng = random.Random(0)
pts = [(rng.randint(0, 90), rng.randint(0, 90)) for _ in range({n})]
protocol_summary(Protocol(*pts[0]), 20, 1e-4)
t = time.perf_counter()
res = [protocol_summary(Protocol(tz, tx), 20, 1e-4) for tz, tx in pts]
print(time.perf_counter() - t, hash(tuple(round(r["coverage_upper"], 12) for r in res)))
"""


def run(tree: str, P: int, workload: str = "cells", sample: int = 24) -> tuple[float, int]:
    env = dict(os.environ, PYTHONPATH=tree)
    code = CODE.format(P=P) if workload == "cells" else ATLAS_CODE.format(n=sample)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=tree).stdout.split()
    return float(out[0]), int(out[1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="checkout of the base commit")
    ap.add_argument("--new", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--max-period", type=int, default=20)
    ap.add_argument("--workload", choices=["cells", "atlas"], default="cells")
    ap.add_argument("--sample", type=int, default=24, help="protocols of the atlas workload")
    a = ap.parse_args(argv)
    base, new = [], []
    for i in range(a.repeat):
        tb, nb = run(a.base, a.max_period, a.workload, a.sample)
        tn, nn = run(a.new, a.max_period, a.workload, a.sample)
        if nb != nn:
            raise SystemExit(f"different results: {nb} (base) and {nn} (new)")
        base.append(tb)
        new.append(tn)
        what = f"{nn} cells" if a.workload == "cells" else f"{a.sample} protocols, same bounds"
        print(f"run {i + 1}: base {tb:.2f} s, new {tn:.2f} s ({what})", flush=True)
    ratio = statistics.median(n / b for n, b in zip(new, base))
    setting = f"P <= {a.max_period}" if a.workload == "cells" else f"atlas sample of {a.sample}, P <= 20"
    print(f"median ratio new/base: {ratio:.3f} ({setting}, {a.repeat} runs each)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
