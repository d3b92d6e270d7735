"""Converged coverage benchmarks (printed figures, not timed tests).

1. The backward kernel against the first version of the Phi kernel (kept
   here, verbatim, for this comparison only), same protocol, same pixels,
   same process: pixel-iterations per second (the iterations actually done,
   pixels stop at their first hit), serial and on numba threads; the hits
   are checked identical.
2. The sampled coverage outside the certified cells against the plain
   backward method at the same N (time and pixel-iterations ratios), and the
   doubling schedule 1000, 2000, ..., N continued against fresh runs.
3. The cost model of the domain run on a sample of the 1-degree G = 90
   domain (``theta_z <= theta_x``): per protocol the seconds, the period and
   iterations reached, the pixel share left after the skip, converged or
   not, and the projection to the 4,186 computed protocols on 2 workers.

Output lines ``RESULT <name> <value> <unit>``.  Run:
``python bench/bench_coverage.py [--quick] [--sample K]``.
"""

import argparse
import math
import random
import time
from functools import lru_cache

import numpy as np


@lru_cache(maxsize=None)
def first_kernel(parallel=False):
    """The first, plain Phi kernel, kept as the baseline of the benchmark."""
    import numba

    from pwi_geom.numba_cache import njit_variant

    def kernel(pts, n_iter, sin_eps, normals, mats, ident):
        n = pts.shape[0]
        out = np.zeros(n, dtype=np.int8)
        for i in numba.prange(n):
            x0, x1, x2 = pts[i, 0], pts[i, 1], pts[i, 2]
            hit = 0
            for _ in range(n_iter):
                for h in range(2):
                    a = 1 - h
                    if not ident[a]:
                        s = normals[a, 0] * x0 + normals[a, 1] * x1 + normals[a, 2] * x2
                        k = 1 if s > 0.0 else 0
                        M = mats[a, k]
                        y0 = M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2
                        y1 = M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2
                        y2 = M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2
                        x0, x1, x2 = y0, y1, y2
                    if abs(x1) < sin_eps:
                        hit = 1
                        break
                if hit:
                    break
            out[i] = hit
        return out

    return njit_variant(kernel, parallel=parallel, cache=False, fastmath=False)


def _best(f, reps, clock=time.perf_counter):
    best = math.inf
    for _ in range(reps):
        t = clock()
        f()
        best = min(best, clock() - t)
    return best


def kernels(quick):
    from pwi_geom import BackwardSampler, Protocol
    from pwi_geom.backward_coverage import _inverse_arrays

    p = Protocol(57, 57)
    px, N, eps = (120, 400, 1e-3) if quick else (200, 1000, 1e-3)
    s = BackwardSampler(p, eps, px)
    arr = _inverse_arrays(p)
    pts = np.ascontiguousarray(s.points)
    for par in (False, True):
        first_kernel(par)(pts[:8].copy(), 2, math.sin(eps), *arr)
        BackwardSampler(p, eps, 8, parallel=par).run(2)
    ref = BackwardSampler(p, eps, px).run(N)
    work = ref.work
    old = first_kernel(False)(pts, N, math.sin(eps), *arr)
    assert np.array_equal(old.astype(bool), ref.hits()), "the kernels disagree"
    reps = 2 if quick else 3
    t = {"first_serial": _best(lambda: first_kernel(False)(pts, N, math.sin(eps), *arr), reps),
         "first_parallel": _best(lambda: first_kernel(True)(pts, N, math.sin(eps), *arr), reps),
         "new_serial": _best(lambda: BackwardSampler(p, eps, px).run(N), reps),
         "new_parallel": _best(lambda: BackwardSampler(p, eps, px, parallel=True).run(N), reps)}
    for k, v in t.items():
        print(f"RESULT coverage_kernel_{k}_pixel_iterations_per_s {work / v:.3e} pixel-iterations/s")
    # serial rates in CPU time of this thread: on a machine shared with other jobs the wall time
    # measures the share of the core this process got, the CPU time the kernel's own speed
    cpu = {"first_serial": _best(lambda: first_kernel(False)(pts, N, math.sin(eps), *arr), reps, time.thread_time),
           "new_serial": _best(lambda: BackwardSampler(p, eps, px).run(N), reps, time.thread_time)}
    for k, v in cpu.items():
        print(f"RESULT coverage_kernel_{k}_cpu_pixel_iterations_per_s {work / v:.3e} pixel-iterations/s")
    print(f"RESULT coverage_kernel_new_serial_over_first_serial_cpu {cpu['first_serial'] / cpu['new_serial']:.2f} ratio")
    print(f"RESULT coverage_kernel_new_parallel_over_first_serial {t['first_serial'] / t['new_parallel']:.2f} ratio")
    print(f"RESULT coverage_kernel_new_serial_over_first_serial {t['first_serial'] / t['new_serial']:.2f} ratio")
    print(f"RESULT coverage_kernel_new_parallel_over_first_parallel "
          f"{t['first_parallel'] / t['new_parallel']:.2f} ratio")
    # (57, 57) is at G = 90, where the kernel's aligned variant runs (2 x 2 products); at G = 60 the
    # general one: its serial CPU rate against the first kernel on the same protocol
    g = Protocol(30, 60, axis_angle=60)
    s, arr = BackwardSampler(g, eps, px), _inverse_arrays(g)
    pts = np.ascontiguousarray(s.points)
    first_kernel(False)(pts[:8].copy(), 2, math.sin(eps), *arr)
    BackwardSampler(g, eps, 8).run(2)
    ref = BackwardSampler(g, eps, px).run(N)
    assert np.array_equal(first_kernel(False)(pts, N, math.sin(eps), *arr).astype(bool), ref.hits())
    c_old = _best(lambda: first_kernel(False)(pts, N, math.sin(eps), *arr), reps, time.thread_time)
    c_new = _best(lambda: BackwardSampler(g, eps, px).run(N), reps, time.thread_time)
    print(f"RESULT coverage_kernel_g60_new_serial_cpu_pixel_iterations_per_s {ref.work / c_new:.3e} "
          "pixel-iterations/s")
    print(f"RESULT coverage_kernel_g60_new_serial_over_first_serial_cpu {c_old / c_new:.2f} ratio")


def skip_and_continuation(quick):
    from pwi_geom import BackwardSampler, Protocol, find_cells, inside_cells

    p = Protocol(57, 57)
    px, N = (120, 4000) if quick else (200, 16000)
    cells = find_cells(p, 20, 1e-4)
    t = time.perf_counter()
    plain = BackwardSampler(p, 1e-3, px, parallel=True).run(N)
    t_plain = time.perf_counter() - t
    t = time.perf_counter()
    s = BackwardSampler(p, 1e-3, px, parallel=True)
    s.skip(inside_cells(cells, s.points))
    s.run(N)
    t_skip = time.perf_counter() - t
    print(f"RESULT coverage_skip_pixels_left {np.mean(~s.skipped):.4f} fraction")
    print(f"RESULT coverage_skip_over_plain_time {t_plain / t_skip:.2f} ratio")
    print(f"RESULT coverage_skip_over_plain_pixel_iterations {plain.work / s.work:.2f} ratio")
    print(f"RESULT coverage_phi_N{N} {plain.coverage():.4f} fraction")
    print(f"RESULT coverage_sampled_N{N} {s.sampled_coverage():.4f} fraction")
    # doubling 1000, 2000, ..., N: continued against fresh runs (both with the skip)
    sched = [1000 * 2 ** k for k in range(int(math.log2(N / 1000)) + 1)]
    fresh = 0
    for n in sched:
        f = BackwardSampler(p, 1e-3, px)
        f.skip(s.skipped)
        fresh += f.run(n).work
    print(f"RESULT coverage_continued_over_fresh_pixel_iterations {fresh / s.work:.2f} ratio")


def cost_model(k, quick):
    from pwi_geom import Protocol, converged_coverage

    rng = random.Random(18)
    pts = []
    while len(pts) < k:
        a, b = rng.randint(1, 90), rng.randint(1, 90)
        if a <= b:
            pts.append((a, b))
    tot = 0.0
    conv = 0
    for tz, tx in pts:
        t = time.perf_counter()
        r = converged_coverage(Protocol(tz, tx), 0.02, 40, pixels=200 if quick else 400, parallel=False)
        dt = time.perf_counter() - t
        tot += dt
        conv += r["converged"]
        print(f"# ({tz}, {tx}): {dt:.1f} s, P {r['max_period']}, N {r['iterations']}, left "
              f"{r['outside_share']:.3f}, bound {r['coverage_upper']:.4f}, sampled {r['sampled_coverage']:.4f}, "
              f"gap {r['gap']:+.4f}, converged {r['converged']}", flush=True)
    print(f"RESULT coverage_domain_sample_seconds_per_protocol {tot / k:.2f} s")
    print(f"RESULT coverage_domain_sample_converged_share {conv / k:.3f} fraction")
    print(f"RESULT coverage_domain_projected_seconds_2_workers {tot / k * 4186 / 2:.0f} s")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sample", type=int, default=None, help="protocols of the cost-model sample")
    a = ap.parse_args()
    kernels(a.quick)
    skip_and_continuation(a.quick)
    cost_model(a.sample or (4 if a.quick else 12), a.quick)


if __name__ == "__main__":
    main()
