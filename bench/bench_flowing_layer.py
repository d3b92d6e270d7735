"""Benchmark of the flowing-layer package (printed figures, not a timed test).

Run:  /work/venv/bin/python bench/bench_flowing_layer.py [--quick]

1. Throughput (particle-actions per second) of the closed-form action (numba,
   2 threads and 1 thread) and of the paper's fixed-step reference integrator
   (RK4 in the layer, semi-implicit Euler in the bulk, dt/T = 5e-5), at the
   same points, with the max error of each against a converged reference: an
   independent adaptive integration (scipy DOP853, rtol = atol = 1e-13) that
   locates every layer-bulk interface crossing as an event.
2. Wall time of the paper's section (2 x 1000 tracers, 500 iterations) and of
   an island search for (57, 57) at eps = 0.15.
3. ``Island.contains(points, validate=False)`` (the membership test diffusion
   runs on every tracer every iteration; ``shapely.contains_xy`` on gnomonic
   coordinates) against the even-odd numba loop over every edge it replaced,
   on the same 1e5 points of the half ball, in alternating rounds.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time

import numpy as np


def converged_reference(x, protocol, eps, T, iface="paper"):
    """Adaptive piecewise integration of one U action with exact interface events."""
    from scipy.integrate import solve_ivp

    c = eps if iface == "paper" else eps / math.sqrt(1 + eps * eps)
    U = protocol.actions[0]
    D, a = U.downstream, U.axis
    out = np.empty_like(x)
    for i, p in enumerate(x):
        X, Y, Z = p @ D, p[1], p @ a
        R0sq = 1 - Z * Z

        def delta(X):
            return c * math.sqrt(max(R0sq - X * X, 0.0))

        def layer(t, s):
            # u = (delta + y)/eps^2, v = -y (d delta/dx)/eps^2 (= x y / delta for c = eps)
            d = delta(s[0])
            return [(d + s[1]) / eps ** 2, c * c * s[0] * s[1] / (eps ** 2 * d)]

        def bulk(t, s):
            return [s[1], -s[0]]

        def gap(t, s):
            return s[1] + delta(s[0])

        t, s = 0.0, np.array([X, Y])
        in_layer = gap(0, s) >= 0
        while t < T - 1e-15:
            gap.terminal = True
            gap.direction = -1 if in_layer else 1
            sol = solve_ivp(layer if in_layer else bulk, (t, T), s, method="DOP853", rtol=1e-13,
                            atol=1e-13, events=gap)
            s = sol.y[:, -1]
            if sol.status == 1 and sol.t_events[0].size:
                t = float(sol.t_events[0][0])
                s = sol.y_events[0][0]
                if t <= 1e-15 and in_layer == (gap(0, s) >= 0):
                    # leaving the starting point: step off the interface
                    pass
                in_layer = not in_layer
            else:
                t = T
        out[i] = s[0] * D + np.array([0.0, s[1], 0.0]) + Z * a
    return out


def ball(n, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v[:, 1] = -np.abs(v[:, 1])
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * rng.uniform(0, 0.995, size=(n, 1)) ** (1 / 3)


def rate(fn, work, repeat=7):
    """(wall-clock rate, wall time, CPU-time rate): best of ``repeat`` runs after one untimed run.

    The CPU-time rate (work per CPU-second summed over threads) is the figure
    that survives a busy machine; wall-clock rates are what a user sees.
    """
    fn()
    best, best_cpu = float("inf"), float("inf")
    for _ in range(repeat):
        c = time.process_time()
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
        best_cpu = min(best_cpu, time.process_time() - c)
    return work / best, best, work / best_cpu


def interleaved_rates(fns, works, rounds=5, repeat=3):
    """Best rates of several functions measured in alternating rounds.

    A ratio of two rates is only meaningful if both saw the same machine: on
    a shared machine the load changes between consecutive measurements, so
    each round measures every function once (best of ``repeat``) and the best
    over the rounds is kept.
    """
    out = [(0.0, float("inf"), 0.0)] * len(fns)
    for _ in range(rounds):
        for k, (fn, w) in enumerate(zip(fns, works)):
            r = rate(fn, w, repeat)
            out[k] = (max(out[k][0], r[0]), min(out[k][1], r[1]), max(out[k][2], r[2]))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller sizes")
    ap.add_argument("--figures", metavar="DIR", help="also write the paper-like figures into DIR")
    args = ap.parse_args(argv)

    import numba

    from pwi_geom import Protocol
    import flowing_layer as fl

    P = Protocol(57, 57)
    eps = 0.15
    th = P.actions[0].theta
    print(f"python {platform.python_version()}, numba {numba.__version__}, cpus {os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"protocol {P!r}, eps {eps}, one U action of {math.degrees(th):g} deg")

    n_fast = 200_000 if args.quick else 1_000_000
    n_ref = 500 if args.quick else 2000
    n_conv = 100 if args.quick else 300
    x = ball(n_fast, 0)
    xs = x[:n_ref]
    xc = x[:n_conv]

    # warm up (compile) every kernel used
    fl.flow(x[:10], P, "U", eps, th, parallel=True)
    fl.flow(x[:10], P, "U", eps, th, parallel=False)
    fl.reference_flow(x[:10], P, "U", eps, th, parallel=True)

    print("\n1. throughput (particle-actions / s)")
    print("   (wall-clock rate | rate per CPU-second; best over 5 alternating rounds of the closed form,")
    print("    the map and the reference, best of 3 runs each; on an idle machine with 2 threads the")
    print("    wall rate approaches 2 x the per-CPU-second rate)")
    res = {}
    for threads in (2, 1):
        numba.set_num_threads(threads)
        (r, t, rc), (rm, tm, rcm), (r_ref, t_ref, rc_ref) = interleaved_rates(
            [lambda: fl.flow(x, P, "U", eps, th, parallel=True),
             lambda: fl.fl_map(x[: n_fast // 10], P, eps, 5, parallel=True),
             lambda: fl.reference_flow(xs, P, "U", eps, th, parallel=True)],
            [n_fast, n_fast, n_ref])
        res[("map", threads)] = (rm, rcm)
        res[threads] = (r, rc)
        res[("ref", threads)] = (r_ref, rc_ref)
        print(f"   fl_map (paper), 5 iterations, {threads} thread(s): {rm:10.4g} | {rcm:10.4g}")
        print(f"   closed form (paper)  {threads} thread(s): {r:10.4g} | {rc:10.4g}   ({n_fast} particles, "
              f"{t:.3f} s)")
        print(f"   reference RK4/Euler dt/T=5e-5, {threads} thread(s): {r_ref:10.4g} | {rc_ref:10.4g}   "
              f"({n_ref} particles, {t_ref:.3f} s, {math.ceil(th / fl.PAPER_DT)} steps)")
    numba.set_num_threads(2)
    r_ref, rc_ref = res[("ref", 2)]
    for iface in ("balanced", "conservative"):
        r, t, rc = rate(lambda: fl.flow(x, P, "U", eps, th, interface=iface, parallel=True), n_fast)
        print(f"   closed form ({iface}), 2 threads: {r:10.4g} | {rc:10.4g}")
    print(f"   speed-up closed form / reference, 2 threads each: one flow() call: wall {res[2][0] / r_ref:.4g}, "
          f"CPU time {res[2][1] / rc_ref:.4g}; fl_map: wall {res[('map', 2)][0] / r_ref:.4g}, "
          f"CPU time {res[('map', 2)][1] / rc_ref:.4g}  (target >= 1000)")
    print(f"   closed form, 2 threads: {res[2][0]:.4g} / s wall (target >= 2e7); "
          f"{res[2][1]:.4g} per CPU-second")
    print(f"RESULT fl_closed_form_2threads_throughput {res[2][0]:.4g} particle-actions/s")
    print(f"RESULT fl_closed_form_1thread_throughput {res[1][0]:.4g} particle-actions/s")
    print(f"RESULT fl_map_2threads_throughput {res[('map', 2)][0]:.4g} particle-actions/s")
    print(f"RESULT fl_reference_2threads_throughput {r_ref:.4g} particle-actions/s")
    print(f"RESULT fl_closed_form_vs_reference_speedup {res[2][0] / r_ref:.4g} ratio")
    print(f"RESULT fl_map_vs_reference_speedup {res[('map', 2)][0] / r_ref:.4g} ratio")
    print(f"RESULT fl_closed_form_vs_reference_speedup_1thread {res[1][0] / res[('ref', 1)][0]:.4g} ratio")

    print("\n   accuracy against a converged adaptive reference (DOP853 + interface events, "
          f"{n_conv} points)")
    t0 = time.perf_counter()
    conv = converged_reference(xc, P, eps, th)
    tc = time.perf_counter() - t0
    e_cf = np.abs(fl.flow(xc, P, "U", eps, th) - conv).max()
    e_ref = np.abs(fl.reference_flow(xc, P, "U", eps, th) - conv).max()
    cross = fl.in_layer(xc, P, "U", eps) != fl.in_layer(conv, P, "U", eps)
    print(f"RESULT fl_closed_form_max_error {e_cf:.3g} R")
    print(f"RESULT fl_reference_max_error {e_ref:.3g} R")
    print(f"   max error closed form: {e_cf:.3g}   reference integrator (paper's dt): {e_ref:.3g}   "
          f"({cross.sum()} of {n_conv} points cross the interface; scipy took {tc:.1f} s)")

    print("\n2. wall times")
    numba.set_num_threads(2)
    fl.poincare_section(P, eps, tracers=10, iterations=2)
    t = time.perf_counter()
    sec = fl.poincare_section(P, eps, tracers=1000, iterations=500, progress=False)
    ts = time.perf_counter() - t
    print(f"RESULT fl_paper_section_seconds {ts:.3g} s")
    print(f"   paper's section (2 x 1000 tracers, 500 iterations): {ts:.2f} s  "
          f"({sec.blue.nbytes + sec.red.nbytes} bytes of float32)")
    t = time.perf_counter()
    isl = fl.find_islands(P, eps, max_period=4)
    ti = time.perf_counter() - t
    ell = [i for i in isl if i.kind == "elliptic"]
    print(f"RESULT fl_island_search_5757_eps015_seconds {ti:.3g} s")
    print(f"   island search (57, 57) eps 0.15, max_period 4, default resolution: {ti:.2f} s; "
          f"{len(isl)} periodic points, {len(ell)} elliptic, areas "
          f"{sorted(round(i.area_sr, 4) for i in ell)} sr")
    t = time.perf_counter()
    br = fl.continue_islands(P, [0.0, 0.05, 0.1, 0.15, 0.2], max_period=3)
    tb = time.perf_counter() - t
    print(f"   eps continuation (57, 57), 5 eps values: {tb:.2f} s; vanishing brackets "
          f"{[b['vanish_bracket'] for b in br]}")

    print("\n3. island membership (Island.contains, validate=False)")
    contains_bench(ell[0], 20_000 if args.quick else 100_000)
    if args.figures:
        figures(args.figures)
    return 0


def _even_odd_reference():
    """The point-in-polygon kernel Island.contains used before shapely (even-odd rule, every
    edge for every point), as the reference of the contains figure."""
    import numba as nb

    @nb.njit(cache=True)
    def pip(px, py, vx, vy, out):
        m = vx.shape[0]
        for i in range(px.shape[0]):
            x = px[i]
            y = py[i]
            inside = False
            j = m - 1
            for k in range(m):
                yk = vy[k]
                yj = vy[j]
                if (yk > y) != (yj > y):
                    xi = vx[k] + (y - yk) * (vx[j] - vx[k]) / (yj - yk)
                    if x < xi:
                        inside = not inside
                j = k
            out[i] = out[i] and inside

    return pip


def contains_bench(island, n):
    from flowing_layer._geometry import gnomonic, tangent_basis

    pip = _even_odd_reference()
    pts = ball(n, 5)
    c = island.center / np.linalg.norm(island.center)
    e1, e2 = tangent_basis(c)
    u = island.boundary / np.linalg.norm(island.boundary, axis=1)[:, None]
    gx, gy, _ = gnomonic(c, e1, e2, u)
    cmin = float(np.min(u @ c))

    def reference():
        nrm = np.linalg.norm(pts, axis=1)
        v = pts / np.where(nrm > 0, nrm, 1.0)[:, None]
        px, py, w = gnomonic(c, e1, e2, v)
        mask = (nrm > 0) & (w >= cmin - 1e-12) & (w > 0)
        out = mask.copy()
        pip(np.where(mask, px, 0.0), np.where(mask, py, 0.0), gx, gy, out)
        return out

    ref = reference()
    got = island.contains(pts, validate=False)
    (r_new, t_new, _), (r_ref, t_ref, _) = interleaved_rates(
        [lambda: island.contains(pts, validate=False), reference], [n, n])
    print(f"   {n} points x a {len(gx)}-vertex island ({int(got.sum())} inside, {int((got != ref).sum())} "
          f"differ from the reference): shapely.contains_xy {t_new * 1e3:.2f} ms, even-odd numba loop "
          f"{t_ref * 1e3:.2f} ms")
    print(f"RESULT fl_island_contains_throughput {r_new:.4g} points/s")
    print(f"RESULT fl_island_contains_vs_even_odd_loop {r_new / r_ref:.4g} ratio")


def figures(outdir):
    """Sections with island boundaries and PWI cells (Figs. 2c, 3b, 4c) and Fig. 5."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pwi_geom import Protocol
    import flowing_layer as fl
    from flowing_layer.plotting import plot_eps_continuation, plot_section_figure
    from pwi_geom import save_figure

    os.makedirs(outdir, exist_ok=True)
    for tz, tx in ((57, 57), (90, 90), (45, 45)):
        p = Protocol(tz, tx)
        sec = fl.poincare_section(p, 0.15, progress=False)
        isl = [i for i in fl.find_islands(p, 0.15, max_period=4) if i.kind == "elliptic"]
        path = os.path.join(outdir, f"section_{tz}_{tx}_eps0.15.png")
        plot_section_figure(sec, path, cells=True, islands=isl)
        print(f"   wrote {path} ({len(isl)} elliptic islands)")
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    eps = [0.0, 0.025, 0.05, 0.075, 0.1, 0.125, 0.15, 0.175, 0.2]
    for ax, (tz, tx) in zip(axs, ((57, 57), (90, 90), (45, 45))):
        br = fl.continue_islands(Protocol(tz, tx), eps, max_period=3)
        plot_eps_continuation(br, ax)
        ax.set_title(f"({tz}, {tx}): island radius (rad) on |p| = 0.9", fontsize=9)
    fig.tight_layout()
    path = os.path.join(outdir, "eps_continuation.png")
    save_figure(fig, path)
    print(f"   wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
