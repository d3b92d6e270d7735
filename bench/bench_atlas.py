"""Atlas benchmarks (printed figures, not timed tests).

1. Protocols per second of the exact atlas (cells complete to P <= 20,
   A >= 1e-4 sr, certified periodicity) on a seeded sample of the 1-degree
   domain [0, 90]^2 at G = 90, and the projected time of all 8,281 grid
   points on this machine's workers: the atlas computes one protocol per
   class of the mirrors and the exchange (4,186) and fills the rest.
2. A dask LocalCluster with 1 and with 2 worker processes on the same
   blocks (4 protocols each): speed-up, and the task overhead (round trip
   of an empty task) as a share of a block's time.
3. Phi: pixel-iterations per second of the compiled kernel against the
   plain numpy version, same protocol, same pixels, same run.
4. Time per protocol of the exact cells against Phi at 400 x 400 pixels,
   1000 iterations, eps = 1e-3 (one of the field's settings), same protocols.

5. With ``--full-domain``: the whole 1-degree G = 90 domain through
   :func:`tumbler.atlas.atlas` on 2 worker processes (about 8 minutes on a
   quiet 2-core machine), its wall time and its ratio to the 15-minute target.

Output lines ``RESULT <name> <value> <unit>``.  Run:
``python bench/bench_atlas.py [--quick] [--full-domain]``.
"""

import argparse
import random
import time


def _sample(n, seed=0):
    rng = random.Random(seed)
    return [(rng.randint(0, 90), rng.randint(0, 90)) for _ in range(n)]


def _work(pts, P, A):
    from pwi_geom import Protocol
    from tumbler.atlas import protocol_summary

    return [protocol_summary(Protocol(tz, tx), P, A) for tz, tx in pts]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--full-domain", action="store_true", help="also time the whole 1-degree G = 90 domain")
    a = ap.parse_args()
    if a.full_domain:
        from tumbler.atlas import atlas

        t = time.perf_counter()
        ds = atlas(range(91), range(91), [90], max_period=20, min_area=1e-4, workers=2)
        dt = time.perf_counter() - t
        print(f"RESULT atlas_g90_1deg_domain_2workers {dt:.0f} s")
        print(f"RESULT atlas_g90_1deg_domain_computed {int(ds.computed.sum())} protocol")
        print(f"RESULT atlas_g90_1deg_domain_over_15min_target {dt / 900:.3f} ratio")
    n = 24 if a.quick else 80
    P, A = 20, 1e-4
    from pwi_geom import Protocol, backward_coverage
    from tumbler.atlas import protocol_summary

    pts = _sample(n)
    _work(pts[:1], P, A)
    t = time.perf_counter()
    _work(pts, P, A)
    dt = time.perf_counter() - t
    rate = n / dt
    print(f"RESULT atlas_g90_P20_protocols_per_s {rate:.2f} protocol/s")
    from tumbler.atlas.core import representatives

    ang = list(range(91))
    rep = representatives(ang, ang, [90])
    n_comp = int((rep.ravel() == range(rep.size)).sum())
    print(f"RESULT atlas_g90_1deg_computed_protocols {n_comp} protocol")
    print(f"RESULT atlas_g90_1deg_projected_1worker {n_comp / rate:.0f} s")
    print(f"RESULT atlas_g90_1deg_projected_2workers {n_comp / rate / 2:.0f} s")

    # -- dask LocalCluster: 1 and 2 worker processes ---------------------------
    try:
        import distributed
    except ImportError:  # pragma: no cover
        distributed = None
    if distributed is not None:
        blocks = [pts[i:i + 4] for i in range(0, min(n, 24), 4)]
        t = time.perf_counter()
        for b in blocks:
            _work(b, P, A)
        t_inproc = time.perf_counter() - t
        walls = {}
        for w in (1, 2):
            with distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                          dashboard_address=None) as cl, distributed.Client(cl) as c:
                c.submit(_work, pts[:1], 2, A).result()  # warm the workers
                t = time.perf_counter()
                futs = [c.submit(_work, b, P, A, pure=False) for b in blocks]
                c.gather(futs)
                walls[w] = time.perf_counter() - t
                if w == 1:  # round trip of an empty task: the per-task overhead
                    t = time.perf_counter()
                    for _ in range(20):
                        c.submit(_work, [], P, A, pure=False).result()
                    t_task = (time.perf_counter() - t) / 20
        print(f"RESULT atlas_localcluster_speedup_1_to_2 {walls[1] / walls[2]:.2f} ratio")
        t_block = t_inproc / len(blocks)
        print(f"RESULT atlas_block_seconds {t_block:.2f} s")
        print(f"RESULT atlas_task_overhead_seconds {t_task:.4f} s")
        print(f"RESULT atlas_task_overhead_share_4_protocol_block {t_task / (t_task + t_block):.4f} fraction")

    # -- Phi: compiled kernel against numpy ------------------------------------
    p = Protocol(57, 57)
    px, it = (100, 100) if a.quick else (160, 200)
    backward_coverage(p, 1e-3, 2, 10)  # compile
    t = time.perf_counter()
    backward_coverage(p, 1e-3, it, px, method="numba")
    t_nb = time.perf_counter() - t
    t = time.perf_counter()
    backward_coverage(p, 1e-3, it, px, method="numpy")
    t_np = time.perf_counter() - t
    work = px * px * it  # nominal (pixels that hit early stop early, the same in both)
    print(f"RESULT phi_kernel_pixel_iterations_per_s {work / t_nb:.3e} pixel-iterations/s")
    print(f"RESULT phi_numpy_pixel_iterations_per_s {work / t_np:.3e} pixel-iterations/s")
    print(f"RESULT phi_kernel_speedup_vs_numpy {t_np / t_nb:.1f} ratio")

    # -- exact cells against Phi at N = 1000 ------------------------------------
    some = pts[:4 if a.quick else 10]
    t = time.perf_counter()
    for tz, tx in some:
        protocol_summary(Protocol(tz, tx), P, A)
    t_cells = (time.perf_counter() - t) / len(some)
    t = time.perf_counter()
    for tz, tx in some:
        backward_coverage(Protocol(tz, tx), 1e-3, 1000, 400)
    t_phi = (time.perf_counter() - t) / len(some)
    print(f"RESULT atlas_exact_cells_seconds_per_protocol {t_cells:.3f} s")
    print(f"RESULT phi_default_seconds_per_protocol {t_phi:.3f} s")
    print(f"RESULT phi_default_over_exact_cells {t_phi / t_cells:.2f} ratio")


if __name__ == "__main__":
    main()
