"""Report of a converged-coverage domain run (an atlas store made with ``--tolerance``).

Reads the store of

    tumbler atlas --theta-z 0:90:1 --theta-x 0:90:1 --tolerance 0.02 --coverage-pixels 200 \\
        --workers 2 --out g90_1deg.zarr

(or any atlas store with the converged quantities) and prints, per axis angle:

* the share of protocols pinned within 0.01 and 0.02 (``coverage_gap``) and
  the converged share (gap at most the run's tolerance);
* the distribution of gaps (quantiles and a histogram, the most negative gap:
  the pixel discretisation of the cells' area);
* where the gap stays open and why, from what stopped each unconverged run:
  the single-axis lines (``theta_z`` or ``theta_x`` a multiple of 180: an
  integrable map, a continuum of invariant circles that no finite period
  limit resolves), the sampled side standing still with the period cap
  reached (pixels outside the certified cells that no orbit reaches: cells
  of higher period or smaller area than the caps), or the iteration cap with
  the sampled side still rising (orbits that fill slowly);
* a ranking that holds within the gaps: each protocol's coverage lies in
  ``[sampled_coverage, converged_coverage_upper]`` (the lower side up to the
  pixel discretisation), so its rank lies between 1 + the number of protocols
  whose lower side is above its upper side and the number whose upper side
  is at least its lower side; the best and worst protocols with their
  intervals and rank ranges, and the paper's protocols placed in it;
* the converged map beside the ``P <= 20`` map, and the gap, as a figure.

Output lines ``RESULT <name> <value> <unit>`` and markdown tables.  Run:
``python bench/coverage_domain.py STORE.zarr [--figure FILE.png] [--top K]``.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

#: the paper's protocols and those of the docs' table of section 3.5 (G = 90)
PLACED = ((57, 57), (90, 90), (15, 15), (45, 90), (30, 80), (89, 57), (17, 72), (67, 28), (60, 60), (75, 75))
BINS = (-math.inf, 0.0, 0.005, 0.01, 0.02, 0.05, 0.1, math.inf)


def _caps(mask: int) -> list[str]:
    from pwi_geom.converged import STOP_REASONS

    return [c for b, c in enumerate(STOP_REASONS) if mask >= 0 and mask >> b & 1]


def rank_ranges(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Best and worst possible rank (1 = mixes most) of every interval ``[lo, hi]``.

    >>> rank_ranges(np.array([0.9, 0.5, 0.45]), np.array([0.95, 0.6, 0.55]))
    (array([1, 2, 2]), array([1, 3, 3]))
    """
    slo, shi = np.sort(lo), np.sort(hi)
    n = len(lo)
    best = 1 + (n - np.searchsorted(slo, hi, side="right"))   # lower sides strictly above my upper side
    worst = n - np.searchsorted(shi, lo, side="left")         # upper sides at least my lower side (me included)
    return best, worst


def report(ds, G_index: int, top: int, tolerance: float) -> dict:
    d = ds.isel(axis_angle=G_index)
    G = float(ds["axis_angle"].values[G_index])
    tz = ds["theta_z"].values.astype(float)
    tx = ds["theta_x"].values.astype(float)
    up = np.asarray(d["converged_coverage_upper"].values, float)
    samp = np.asarray(d["sampled_coverage"].values, float)
    gap = np.asarray(d["coverage_gap"].values, float)
    done = np.isfinite(gap)
    TZ, TX = np.meshgrid(tz, tx, indexing="ij")
    n = int(done.sum())
    tag = f"G{G:g}"
    out = {"G": G, "points": int(gap.size), "done": n}
    print(f"\n## G = {G:g}: {n} of {gap.size} protocols with the converged quantities")
    print(f"RESULT coverage_domain_{tag}_points {n} protocols")
    if not n:
        return out
    g = gap[done]
    for t in (0.01, 0.02):
        share = float(np.mean(g <= t))
        out[f"pinned_{t}"] = share
        print(f"RESULT coverage_domain_{tag}_pinned_within_{t} {share:.4f} fraction")
    conv = np.asarray(d["converged"].values, bool)[done]
    print(f"RESULT coverage_domain_{tag}_converged {conv.mean():.4f} fraction (tolerance {tolerance:g})")
    q = np.quantile(g, [0.5, 0.9, 0.95, 0.99])
    print(f"RESULT coverage_domain_{tag}_gap_median {q[0]:.4f} 1")
    print(f"RESULT coverage_domain_{tag}_gap_q90 {q[1]:.4f} 1")
    print(f"RESULT coverage_domain_{tag}_gap_q99 {q[3]:.4f} 1")
    print(f"RESULT coverage_domain_{tag}_gap_min {g.min():+.5f} 1")
    print(f"RESULT coverage_domain_{tag}_gap_max {g.max():.4f} 1")
    out.update(gap_quantiles=q.tolist(), gap_min=float(g.min()), gap_max=float(g.max()))
    rows_done = np.flatnonzero(done.any(axis=1))
    out["theta_z_rows_done"] = [float(tz[r]) for r in rows_done]
    # the record, one entry per protocol: theta_z, theta_x, bound, sampled, gap, P, N, outside share, stopped by
    Pv, Nv = np.asarray(d["converged_max_period"].values), np.asarray(d["sampled_iterations"].values)
    Ov, Sv = np.asarray(d["outside_share"].values), np.asarray(d["converged_stopped_by"].values)
    out["protocols"] = [[float(TZ[a, b]), float(TX[a, b]), round(float(up[a, b]), 6), round(float(samp[a, b]), 6),
                         round(float(gap[a, b]), 6), int(Pv[a, b]), int(Nv[a, b]), round(float(Ov[a, b]), 6),
                         _caps(int(Sv[a, b]))] for a, b in np.argwhere(done)]
    out["protocol_fields"] = ["theta_z", "theta_x", "coverage_upper", "sampled_coverage", "gap", "max_period",
                              "iterations", "outside_share", "stopped_by"]
    counts = np.histogram(g, bins=np.array(BINS))[0]
    print("\n| gap | protocols | share |\n|---|---|---|")
    for (a, b), c in zip(zip(BINS[:-1], BINS[1:]), counts):
        lab = "< 0" if a == -math.inf else f">= {a:g}" if b == math.inf else f"[{a:g}, {b:g})"
        print(f"| {lab} | {c} | {c / n:.3f} |")
    out["histogram"] = [int(c) for c in counts]

    # why the gap stays open
    mask = np.asarray(d["converged_stopped_by"].values, int)
    Pr = np.asarray(d["converged_max_period"].values, int)
    N = np.asarray(d["sampled_iterations"].values, int)
    outside = np.asarray(d["outside_share"].values, float)
    single = (np.mod(TZ, 180) == 0) | (np.mod(TX, 180) == 0)
    open_ = done & (gap > tolerance)
    kinds = {"single-axis line (one action the identity: an integrable map, no chaos to sample)": open_ & single}
    rest = open_ & ~single
    stalled = np.array([("sampled_stalled" in _caps(m)) for m in mask.ravel()]).reshape(mask.shape)
    kinds["many small cells of high period: the sampled side stalled, the period cap reached"] = rest & stalled
    kinds["slow filling (a fat exceptional set): the iteration cap reached, the sampled side still rising"] = \
        rest & ~stalled
    print("\n| where the gap stays open (> tolerance) | protocols | median gap | median unhit outside cells |"
          "\n|---|---|---|---|")
    out["open"] = {}
    for k, m in kinds.items():
        c = int(m.sum())
        out["open"][k] = c
        if c:
            print(f"| {k} | {c} | {np.median(gap[m]):.3f} | {np.median(outside[m] - samp[m]):.3f} |")
        else:
            print(f"| {k} | 0 | - | - |")
    hard = rest & (gap > tolerance)
    if hard.any():
        order = np.argsort(-gap[hard])[:top]
        print("\nThe largest open gaps off the single-axis lines (P reached, N, pixels outside the cells):")
        for i in order:
            a, b = np.argwhere(hard)[i]
            print(f"  ({tz[a]:g}, {tx[b]:g}): bound {up[a, b]:.4f}, sampled {samp[a, b]:.4f}, gap {gap[a, b]:.4f}, "
                  f"P {Pr[a, b]}, N {N[a, b]}, outside {outside[a, b]:.4f}, stopped by {_caps(mask[a, b])}")

    # ranking within the gaps (the lower side is the sampled coverage, floored at 0 by definition)
    lo = np.minimum(samp, up)[done]
    hi = up[done]
    best, worst = rank_ranges(lo, hi)
    pts = np.stack([TZ[done], TX[done]], axis=1)
    order = np.lexsort((-hi, -lo))
    print("\n| best mixing (by lower side) | coverage in | rank between |\n|---|---|---|")
    for i in order[:top]:
        print(f"| ({pts[i, 0]:g}, {pts[i, 1]:g}) | [{lo[i]:.4f}, {hi[i]:.4f}] | {best[i]} and {worst[i]} |")
    sa = single[done]
    print(f"RESULT coverage_domain_{tag}_single_axis_certified_zero {int(np.sum(sa & (hi == 0)))} of "
          f"{int(sa.sum())} protocols (single-axis lines: coverage 0 certified)")
    order = [i for i in np.lexsort((lo, hi)) if not sa[i]]
    print("\n| worst mixing off the single-axis lines (by upper side) | coverage in | rank between |\n|---|---|---|")
    for i in order[:top]:
        print(f"| ({pts[i, 0]:g}, {pts[i, 1]:g}) | [{lo[i]:.4f}, {hi[i]:.4f}] | {best[i]} and {worst[i]} |")
    for t in (0.99, 0.95):
        k = int(np.sum(lo >= t))
        print(f"RESULT coverage_domain_{tag}_lower_side_at_least_{t} {k / n:.4f} fraction ({k} protocols)")
    ties = worst - best
    print(f"RESULT coverage_domain_{tag}_rank_range_median {np.median(ties):.0f} ranks")
    if G == 90:
        print(f"\n| protocol | coverage in | P <= 20 bound | rank between (of {n}) |\n|---|---|---|---|")
        cu20 = np.asarray(d["coverage_upper"].values, float)
        for p in PLACED:
            hit = np.flatnonzero((pts[:, 0] == p[0]) & (pts[:, 1] == p[1]))
            if hit.size:
                i = hit[0]
                a, b = int(np.flatnonzero(tz == p[0])[0]), int(np.flatnonzero(tx == p[1])[0])
                print(f"| {p} | [{lo[i]:.4f}, {hi[i]:.4f}] | {cu20[a, b]:.4f} | {best[i]} and {worst[i]} |")
    # the P <= 20 map against the converged one
    cu20 = np.asarray(d["coverage_upper"].values, float)[done]
    drop = (cu20 - hi)[np.isfinite(cu20)]  # (a P <= 20 value filled by the exchange may still be pending)
    if drop.size:
        print(f"RESULT coverage_domain_{tag}_bound_drop_median {np.median(drop):.4f} 1 (P <= 20 bound - converged bound)")
        print(f"RESULT coverage_domain_{tag}_bound_drop_q90 {np.quantile(drop, 0.9):.4f} 1")
        print(f"RESULT coverage_domain_{tag}_bound_drop_max {np.max(drop):.4f} 1")
        out.update(bound_drop_median=float(np.median(drop)), bound_drop_max=float(np.max(drop)))
    return out


def compare_pixels(ds, pixels: int, k: int, seed: int = 18) -> None:
    """Rerun ``k`` protocols of the store (drawn at random among those with
    the converged quantities, single-axis lines left out) at ``pixels`` x
    ``pixels`` with the store's other settings; prints the differences of the
    bound, the sampled coverage and the gap (the pixel discretisation)."""
    from pwi_geom import Protocol, converged_coverage

    conv = json.loads(ds.attrs["converged"])  # (floats as their repr texts)
    kw = {k_: float(conv[k_]) if isinstance(conv[k_], str) else conv[k_]
          for k_ in ("max_period_limit", "min_area", "min_area_limit", "surface_distance", "max_iterations",
                     "start_period")}
    d = ds.isel(axis_angle=0)
    G = float(ds["axis_angle"].values[0])
    gap = np.asarray(d["coverage_gap"].values, float)
    tz, tx = ds["theta_z"].values.astype(float), ds["theta_x"].values.astype(float)
    cand = [(a, b) for a, b in np.argwhere(np.isfinite(gap)) if tz[a] % 180 and tx[b] % 180]
    rng = np.random.default_rng(seed)
    pick = [cand[i] for i in rng.choice(len(cand), size=min(k, len(cand)), replace=False)]
    rows = []
    sense = ds.attrs["sense"]
    for a, b in pick:
        r = converged_coverage(Protocol(float(tz[a]), float(tx[b]), G, sense), float(conv["tolerance"]),
                               pixels=pixels, **kw)
        old = (float(d["converged_coverage_upper"].values[a, b]), float(d["sampled_coverage"].values[a, b]),
               float(gap[a, b]))
        rows.append((r["coverage_upper"] - old[0], r["sampled_coverage"] - old[1], r["gap"] - old[2]))
        print(f"  ({tz[a]:g}, {tx[b]:g}): bound {old[0]:.4f} -> {r['coverage_upper']:.4f}, sampled {old[1]:.4f} -> "
              f"{r['sampled_coverage']:.4f}, gap {old[2]:+.4f} -> {r['gap']:+.4f}", flush=True)
    dif = np.abs(np.array(rows))
    for j, name in enumerate(("bound", "sampled", "gap")):
        print(f"RESULT coverage_domain_pixels{pixels}_{name}_abs_difference_median {np.median(dif[:, j]):.4f} 1")
        print(f"RESULT coverage_domain_pixels{pixels}_{name}_abs_difference_max {np.max(dif[:, j]):.4f} 1")


def figure(ds, path):
    """P <= 20 bound, converged bound and gap, one row per axis angle."""
    import matplotlib.pyplot as plt

    from pwi_geom import save_figure
    from tumbler.atlas.plotting import PAPER_PROTOCOLS

    Gs = ds["axis_angle"].values
    tz, tx = ds["theta_z"].values.astype(float), ds["theta_x"].values.astype(float)
    h = 0.5 * (tz[1] - tz[0])
    ext = (tz[0] - h, tz[-1] + h, tx[0] - h, tx[-1] + h)
    panels = [("coverage_upper", "certified bound, P <= 20 (exchange-filled)", 0, 1, "viridis"),
              ("converged_coverage_upper", "certified bound, converged run", 0, 1, "viridis"),
              ("coverage_gap", "gap: bound - sampled coverage\n(saturated at 0.05)", 0, 0.05, "magma_r")]
    fig, axes = plt.subplots(len(Gs), 3, figsize=(12, 3.6 * len(Gs)), squeeze=False, constrained_layout=True)
    for r, G in enumerate(Gs):
        for c, (name, title, lo, hi, cmap) in enumerate(panels):
            ax = axes[r, c]
            v = np.asarray(ds[name].isel(axis_angle=r).values, float).T
            if name == "coverage_upper" and v.shape[0] == v.shape[1] and np.array_equal(tz, tx):
                # the P <= 20 bound is exchange-symmetric (section 1): a partner not stored yet is its transpose
                v = np.where(np.isnan(v), v.T, v)
            im = ax.imshow(v, origin="lower", extent=ext, vmin=lo, vmax=hi, cmap=cmap, interpolation="nearest",
                           aspect="auto")
            fig.colorbar(im, ax=ax, shrink=0.85)
            if float(G) == 90:
                for p in PAPER_PROTOCOLS:
                    ax.plot(*p, marker="o", mfc="none", mec="red", ms=7, mew=1.5, ls="none")
            ax.set_title(f"{title}, G = {float(G):g} deg", fontsize=9)
            ax.set_xlabel("theta_z (degrees)")
            ax.set_ylabel("theta_x (degrees)")
    save_figure(fig, path, dpi=110)


def main():
    import xarray as xr

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("store")
    ap.add_argument("--figure", default=None)
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--compare-pixels", type=int, default=None, metavar="PX",
                    help="rerun a sample of the protocols at PX x PX pixels and print the differences")
    ap.add_argument("--sample", type=int, default=12, help="protocols of --compare-pixels (default 12)")
    ap.add_argument("--json", default=None, help="also write the figures above and every protocol's values "
                    "as strict JSON (the run's record)")
    a = ap.parse_args()
    ds = xr.open_zarr(a.store, consolidated=False).load()
    tol = float(json.loads(ds.attrs["converged"])["tolerance"]) if "converged" in ds.attrs else 0.02
    res = [report(ds, k, a.top, tol) for k in range(ds.sizes["axis_angle"])]
    if a.figure:
        figure(ds, a.figure)
    if a.compare_pixels:
        compare_pixels(ds, a.compare_pixels, a.sample)
    if a.json:
        from pwi_geom import write_json

        write_json(a.json, {"store": a.store, "tolerance": tol, "axis_angles": res})


if __name__ == "__main__":
    main()
