"""Diffusion benchmarks (printed figures, not timed tests).

1. Tracer-iterations per second of a residence study with diffusion and island
   bookkeeping, (57, 57), eps = 0, d = 1.89/70, tracers seeded in the cells:
   one process (one thread); the same at eps = 0.15 with the flowing_layer
   islands; then the target run of 1e5 tracers x 1e3
   iterations on a local process pool of 2 workers (target: < 60 s, pool
   start-up included).
2. Scaling with the number of workers on a dask ``LocalCluster`` (processes,
   one thread each): 1 and 2 workers, same run, identical results checked.
3. Science figures (skip with ``--no-science``): the residence-time scaling
   fit over (45,45), (54,54), (57,57), (60,60) and d, and the (57, 57)
   virtual experiment (2000 repeats of 500 iterations from the centre of A1)
   against the paper's two runs.

Output lines ``RESULT <name> <value> <unit>``.  Run: ``python bench/bench_diffusion.py``
(``--quick`` for a 10x smaller target run).
"""

import os
import sys
import time

import numpy as np


def main(quick: bool = False):
    from pwi_geom import Protocol

    from diffusion import SequentialExecutor, as_executor, run_study

    p = Protocol(57, 57)
    # 1a. one process, warm (compile outside the timing)
    run_study(p, 0.0, tracers=50, iterations=20, seed=0, executor=SequentialExecutor(), progress=False)
    n, N = 20_000, 500
    t = time.perf_counter()
    run_study(p, 0.0, tracers=n, iterations=N, seed=1, executor=SequentialExecutor(),
                   chunk_size=n, progress=False)
    dt = time.perf_counter() - t
    print(f"RESULT diffusion_serial_throughput {n * N / dt:.4g} tracer-iterations/s")

    # 1c. eps = 0.15 (flowing_layer flow, kick at the layer exit), FL islands
    try:
        from diffusion import default_regions

        regs = default_regions(p, 0.15, max_period=3)
        run_study(p, 0.15, regs, tracers=20, iterations=2, seed=0, executor=SequentialExecutor(),
                  progress=False)
        n, N = 2000, 50
        t = time.perf_counter()
        run_study(p, 0.15, regs, tracers=n, iterations=N, seed=1, executor=SequentialExecutor(),
                  chunk_size=n, progress=False)
        dt = time.perf_counter() - t
        print(f"RESULT diffusion_fl_eps015_serial_throughput {n * N / dt:.4g} tracer-iterations/s")
    except ValueError as exc:  # flowing_layer islands not available
        print(f"# eps > 0 skipped: {exc}")

    # 1b. the target: 1e5 x 1e3 on 2 local worker processes
    n, N = (10_000, 1000) if quick else (100_000, 1000)
    t = time.perf_counter()
    ex = as_executor(None, workers=2)
    try:
        r2 = run_study(p, 0.0, tracers=n, iterations=N, seed=2, executor=ex, workers=2,
                       chunk_size=5000, progress=False)
    finally:
        ex.shutdown()
    dt = time.perf_counter() - t
    print(f"RESULT diffusion_target_{n}x{N}_2workers_seconds {dt:.2f} s")
    print(f"RESULT diffusion_pool2_throughput {n * N / dt:.4g} tracer-iterations/s")
    s = r2.summary()
    print(f"# (57,57) eps=0 d=1.89/70: mean residence A {s[0]['mean_residence']:.1f} "
          f"[{s[0]['ci95'][0]:.1f}, {s[0]['ci95'][1]:.1f}], B {s[1]['mean_residence']:.1f}; "
          f"passes/iteration {r2.passes.mean() / N:.3f}")

    # 2. LocalCluster scaling
    try:
        import distributed
    except ImportError:  # pragma: no cover
        print("# dask.distributed not installed: no LocalCluster scaling")
        return
    n, N = 40_000, 500
    times = {}
    ref = None
    for w in (1, 2):
        with distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                      dashboard_address=":0") as cl, distributed.Client(cl) as c:
            c.run(lambda: __import__("diffusion"))  # import + load cached kernels
            run_study(p, 0.0, tracers=200, iterations=10, seed=0, executor=c, progress=False)
            t = time.perf_counter()
            r = run_study(p, 0.0, tracers=n, iterations=N, seed=3, executor=c, chunk_size=2500,
                          progress=False)
            times[w] = time.perf_counter() - t
        if ref is None:
            ref = r
        else:
            assert np.array_equal(ref.positions, r.positions), "worker count changed the result"
        print(f"RESULT diffusion_localcluster_{w}w_throughput {n * N / times[w]:.4g} tracer-iterations/s")
    print(f"RESULT diffusion_localcluster_speedup_2w {times[1] / times[2]:.3f} ratio")
    print(f"# machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")


def science():
    from pwi_geom import Protocol

    from diffusion import scaling_study, virtual_experiment

    cases = [{"protocol": Protocol(a, a)} for a in (45, 54, 57, 60)]
    cases += [{"protocol": Protocol(57, 57), "diameter": d} for d in (0.014, 0.054)]
    out = scaling_study(cases, tracers=2000, iterations=3000, seed=1, workers=2, progress=False)
    f = out["fit"]
    print(f"RESULT diffusion_scaling_exponent {f['exponent']:.4f} exponent")
    print(f"RESULT diffusion_scaling_exponent_err {f['exponent_err']:.4f} exponent")
    print(f"RESULT diffusion_scaling_prefactor {f['prefactor']:.4f} iterations")
    for pt in out["points"]:
        if pt["protocol"] == "Protocol(57, 57)" and abs(pt["diameter"] - 1.89 / 70) < 1e-12 and pt["name"] == "A":
            print(f"RESULT diffusion_5757_A_mean_residence {pt['mean_residence']:.2f} iterations")
            print(f"RESULT diffusion_5757_A_diffusive_estimate {pt['diffusive_estimate']:.2f} iterations")
    ve = virtual_experiment(Protocol(57, 57), 0.0, n_repeats=2000, iterations=500, seed=7, workers=2,
                            progress=False)
    tin, outside = ve["time_in"], ve["outside"]
    print(f"RESULT diffusion_ve5757_median_in_A {np.median(tin[:, 0]):.1f} iterations")
    print(f"RESULT diffusion_ve5757_P_all500_in_A {np.mean(tin[:, 0] == 500):.4f} fraction")
    print(f"RESULT diffusion_ve5757_P_A_ge_326 {np.mean(tin[:, 0] >= 326):.4f} fraction")
    print(f"RESULT diffusion_ve5757_P_B_ge_101 {np.mean(tin[:, 1] >= 101):.4f} fraction")
    print(f"RESULT diffusion_ve5757_P_out_le_73 {np.mean(outside <= 73):.4f} fraction")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
    if "--no-science" not in sys.argv:
        science()
