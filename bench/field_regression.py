"""Rational-degree protocols keep the cyclotomic fast path.

Times ``find_cells(Protocol(57, 57), max_period=P, min_area=1e-4)`` in the code
of this tree and in a base checkout beside it (for example a git worktree of
the commit before the general number field), the two run alternately in
separate processes, ``--repeat`` times each; prints the times and the median
ratio new/base.

    git worktree add /tmp/tumbler-base <base-commit>
    python -m bench.field_regression --base /tmp/tumbler-base --repeat 5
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


def run(tree: str, P: int) -> tuple[float, int]:
    env = dict(os.environ, PYTHONPATH=tree)
    out = subprocess.run([sys.executable, "-c", CODE.format(P=P)], env=env, capture_output=True, text=True,
                         check=True, cwd=tree).stdout.split()
    return float(out[0]), int(out[1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="checkout of the base commit")
    ap.add_argument("--new", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--max-period", type=int, default=20)
    a = ap.parse_args(argv)
    base, new = [], []
    for i in range(a.repeat):
        tb, nb = run(a.base, a.max_period)
        tn, nn = run(a.new, a.max_period)
        if nb != nn:
            raise SystemExit(f"different results: {nb} cells (base) and {nn} (new)")
        base.append(tb)
        new.append(tn)
        print(f"run {i + 1}: base {tb:.2f} s, new {tn:.2f} s ({nn} cells)", flush=True)
    ratio = statistics.median(n / b for n, b in zip(new, base))
    print(f"median ratio new/base: {ratio:.3f} (P <= {a.max_period}, {a.repeat} runs each)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
