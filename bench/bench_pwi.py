"""PWI benchmarks (printed figures, not timed tests).

1. Time to find all cells of (57, 57) with area >= 1e-5 of the hemisphere and
   period <= 50, and the share of predicates that needed the exact path.
2. The cell search of (57, 57) to P = 30 (A = 1e-4 sr) with each orbit's cells
   carried from its first cell by ``f^s`` (the default) against the same
   search computing every cell from its atom (``CellSearch._carry_orbits =
   False``), same process: the ratio, and that the cells are the same.
3. Throughput of the float point map (points per second): compiled kernel
   against the plain numpy implementation, same points, same run.

Output lines ``RESULT <name> <value> <unit>``.  Run: ``python bench/bench_pwi.py``.
"""

import math
import time

import numpy as np

from pwi_geom import CellSearch, Protocol, forward, forward_fast, predicate_stats, reset_predicate_stats
from pwi_geom.cells import coverage_upper


def main():
    p = Protocol(57, 57)
    reset_predicate_stats()
    t = time.perf_counter()
    s = CellSearch(p, max_period=50, min_area=1e-5 * 2 * math.pi)
    cells = s.run()
    dt = time.perf_counter() - t
    st = predicate_stats()
    print(f"RESULT pwi_cells_5757_P50_seconds {dt:.3f} s")
    print(f"RESULT pwi_cells_5757_P50_count {len(cells)} cells")
    print(f"RESULT pwi_cells_5757_P50_exact_share {st['exact_share']:.3e} fraction")
    print(f"RESULT pwi_cells_5757_P50_predicates {st['total']} predicates")
    print(f"RESULT pwi_cells_5757_P50_coverage_upper {coverage_upper(cells):.6f} fraction")

    times = {}
    words = {}
    for carry in (False, True, False, True):
        s = CellSearch(p, max_period=30, min_area=1e-4)
        s._carry_orbits = carry
        t = time.perf_counter()
        s.run()
        times.setdefault(carry, []).append(time.perf_counter() - t)
        words[carry] = [(c.word, c.area_interval_sr) for c in s.sorted_cells()]
    assert words[True] == words[False]
    t_direct, t_carry = min(times[False]), min(times[True])
    print(f"RESULT pwi_cells_5757_P30_direct_seconds {t_direct:.3f} s")
    print(f"RESULT pwi_cells_5757_P30_carried_seconds {t_carry:.3f} s")
    print(f"RESULT pwi_cells_carry_speedup {t_direct / t_carry:.2f} ratio")

    rng = np.random.default_rng(0)
    pts = rng.normal(size=(200_000, 3))
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    pts[:, 1] = -np.abs(pts[:, 1])
    n = 20
    forward_fast(pts[:10], p, 1)  # compile
    t = time.perf_counter()
    a = forward(pts, p, n)
    t_np = time.perf_counter() - t
    t = time.perf_counter()
    b = forward_fast(pts, p, n)
    t_nb = time.perf_counter() - t
    assert np.allclose(a, b, atol=1e-12)
    print(f"RESULT pwi_map_numpy_points_per_s {len(pts) * n / t_np:.4g} point-iterations/s")
    print(f"RESULT pwi_map_compiled_points_per_s {len(pts) * n / t_nb:.4g} point-iterations/s")
    print(f"RESULT pwi_map_speedup_vs_numpy {t_np / t_nb:.2f} ratio")


if __name__ == "__main__":
    main()
