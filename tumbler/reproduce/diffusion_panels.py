"""Diffusion panels: simulated itineraries replacing the experiments (Figs. 1a-b, 2a, 3a,
4a-b, ED 1a-b) and the residence times in the islands, with the paper's experiments repeated.

Model: the stochastic model of :mod:`diffusion` (the deterministic map plus
one Gaussian kick of rms ``d`` per layer pass, on the ``r = 0.9`` shell), at
the paper's ``eps = 0.15`` with the two largest FL island orbits
(:func:`flowing_layer.find_islands`) as the islands A and B.
"""

from __future__ import annotations

import numpy as np

from .claims import claim
from .common import Panel
from .drawing import bottom_view, draw_islands, frame, new_figure, save_figure
from .orbits import island_orbits
from .paper import PAPER_ESTIMATE_5757, PAPER_EXPERIMENT_STATEMENTS, PAPER_EXPERIMENTS

__all__ = ["sim_panel", "residence_panel", "largest_islands"]


def largest_islands(islands):
    """The members of the two largest elliptic island orbits, orbit by orbit."""
    io, _ = island_orbits(islands)
    rank = {o["orbit"]: k for k, o in enumerate(io[:2])}
    chosen = sorted([i for i in islands if i.orbit in rank and i.kind == "elliptic" and i.area_sr > 0],
                    key=lambda i: (rank[i.orbit], i.member))
    return chosen, rank


def sim_panel(name, tz, tx, run, caption):
    """A simulated 500-iteration tracer itinerary replacing an experiment.

    Run 1 starts at the centre of A1, run 2 at that of B1 (a fixed point of
    the bed when no island was found)."""

    def make(ctx, out_dir):
        import diffusion as D

        s = ctx.settings
        p = ctx.protocol(tz, tx)
        eps = s.eps
        islands = ctx.islands(tz, tx, eps)
        big, rank = largest_islands(islands)
        centres = [[i.center / np.linalg.norm(i.center) for i in big if rank[i.orbit] == k]
                   for k in range(len(rank))]
        model = D.StochasticModel(p, eps, D.DEFAULT_DIAMETER, radial="fixed")
        rs = D.RegionSet(big, mapper=model.map_deterministic) if big else None
        if centres:
            start = centres[(run - 1) % len(centres)][0] * s.radius
        else:
            v = np.array([0.3, -0.8, 0.2])
            start = v / np.linalg.norm(v) * s.radius
        st = D.TracerState.at(start[None, :], seed=s.seed + 17 * run + 1000 * tz + tx)
        traj = [st.positions[0].copy()]
        for _ in range(s.experiment_iterations):
            model.advance(st, 1)
            traj.append(st.positions[0].copy())
        traj = np.array(traj)
        unit = traj / np.linalg.norm(traj, axis=1)[:, None]
        if rs is not None:
            lab = rs.classify(unit)
            sets = np.where(lab >= 0, rs.set_of[np.maximum(lab, 0)], -1)
            names = list(rs.names)
        else:
            sets, names = np.full(len(traj), -1), []
        xy = bottom_view(unit)
        fig, (ax,) = new_figure()
        ax.plot(xy[:, 0], xy[:, 1], color="0.75", lw=0.4)
        colors = ["tab:blue", "tab:red"]
        per = {names[k]: int((sets[1:] == k).sum()) for k in range(len(names))}
        for k in range(len(names)):
            m = sets == k
            ax.scatter(xy[m, 0], xy[m, 1], s=9, facecolors="none", edgecolors=colors[k % 2], lw=0.6,
                       label=f"in {names[k]}: {per[names[k]]} it.")
        m = sets == -1
        outside = int(m[1:].sum())
        ax.scatter(xy[m, 0], xy[m, 1], s=9, facecolors="none", edgecolors="k", lw=0.6,
                   label=f"outside: {outside} it.")
        draw_islands(ax, big, color="0.5")
        ax.legend(fontsize=6, loc="lower left")
        frame(ax, f"{name}: SIMULATED tracer, ({tz}°, {tx}°), {s.experiment_iterations} it.\n"
                  f"FL model, eps = {eps:g} + collisional kicks (rms {D.DEFAULT_DIAMETER:.4f} R per pass)")
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        visits = {}
        for k in range(len(names)):
            m = np.concatenate([[0], (sets[1:] == k).astype(int)])
            visits[names[k]] = int(np.count_nonzero(np.diff(m) == 1))
        nums = {"protocol": [tz, tx], "simulated": True, "eps": eps, "diameter": D.DEFAULT_DIAMETER,
                "islands": "flowing_layer.find_islands",
                "iterations": s.experiment_iterations, "iterations_in": per,
                "iterations_outside": outside, "visits": visits,
                "mean_per_visit": {k: (per[k] / visits[k] if visits[k] else None) for k in per}}
        claims = []
        ref = PAPER_EXPERIMENT_STATEMENTS.get((tz, tx, run))
        if ref:
            claims.append(claim(name, ref, f"one simulated run: in {per}, outside {outside}, "
                                           f"visits {visits} (one stochastic run; the statistics "
                                           "are in the residence-time section)", None))
        return {"files": [path.name], "numbers": nums, "claims": claims}

    return Panel(name, f"simulated tracer itinerary, ({tz}, {tx})", (tz, tx), "sim", make, caption)


def sim_regions(ctx, tz, tx, eps):
    """Islands A and B for the stochastic model: the island tubes of the two
    largest elliptic FL island orbits (eps > 0), or None (eps = 0: the
    diffusion package's default, the PWI cells)."""
    if eps == 0:
        return None
    key = ("sim_regions", tz, tx, eps)
    if key in ctx.cache:
        return ctx.cache[key]
    chosen, _ = largest_islands(ctx.islands(tz, tx, eps))
    # membership by the cross-section at the tracer's radius (the island tube), as
    # diffusion.default_regions does, not by the cone through the section sphere
    from flowing_layer import island_tube

    ctx.progress(f"island tubes ({tz}, {tx}), eps = {eps:g}: {len(chosen)} islands")
    ctx.cache[key] = [island_tube(ctx.protocol(tz, tx), eps, i) for i in chosen]
    return ctx.cache[key]


#: The residence studies: protocols.
RESIDENCE_PROTOCOLS = ((57, 57), (90, 90))


def residence_panel(name, caption):
    """Residence times in the islands: an ensemble study per protocol and the
    paper's experiments repeated, at eps = 0 (PWI cells) and at the paper's
    eps = 0.15 (FL islands)."""

    def make(ctx, out_dir):
        import diffusion as D

        s = ctx.settings
        n_tr = s.residence_tracers
        n_it = s.residence_iterations
        eps_list = [0.0, s.eps]
        fig, axes = new_figure(2, size=3.8)
        numbers = {"eps": eps_list, "diameter": D.DEFAULT_DIAMETER, "tracers": n_tr,
                   "iterations": n_it, "studies": {}, "virtual_experiments": {}}
        claims = []
        est = PAPER_ESTIMATE_5757
        for ax, (tz, tx) in zip(axes, RESIDENCE_PROTOCOLS):
            p = ctx.protocol(tz, tx)
            xt, xl = [], []
            for k, eps in enumerate(eps_list):
                key = f"({tz}, {tx}), eps = {eps:g}"
                regions = sim_regions(ctx, tz, tx, eps)
                if eps > 0 and not regions:
                    numbers["studies"][key] = (f"no elliptic FL island of period <= "
                                               f"{s.island_max_period} found")
                    continue
                ctx.progress(f"residence study ({tz}, {tx}), eps = {eps:g}: {n_tr} tracers x {n_it} it.")
                res = D.run_study(p, eps=eps, regions=regions, tracers=n_tr,
                                  iterations=n_it, seed=s.seed, executor=D.SequentialExecutor(),
                                  progress=False)
                summ = res.summary()
                numbers["studies"][key] = [
                    {kk: d.get(kk) for kk in ("name", "period", "size_R", "mean_residence", "ci95",
                                              "n_sojourns", "n_censored", "mean_per_visit",
                                              "diffusive_estimate", "hops")} for d in summ]
                for j, d in enumerate(summ):
                    x = 3 * k + j
                    ax.bar(x, d["mean_residence"], color="tab:blue" if j == 0 else "tab:red")
                    lo, hi = d["ci95"]
                    ax.plot([x, x], [lo, hi], color="k")
                    ax.plot(x, d["diffusive_estimate"], "k*", ms=7)
                    xt.append(x)
                    xl.append(f"{d['name']}\neps={eps:g}")
                if (tz, tx) == (57, 57) and summ:
                    txt = "; ".join(f"{d['name']}: mean {d['mean_residence']:.0f} it. (95% CI "
                                    f"{d['ci95'][0]:.0f}-{d['ci95'][1]:.0f}), (size/d)^2 = "
                                    f"{d['diffusive_estimate']:.0f}" for d in summ)
                    mid = float(np.mean([d["mean_residence"] for d in summ]))
                    ok = bool(est / 3 <= mid <= 3 * est) if np.isfinite(mid) else None
                    claims.append(claim(name, f"p. 4: a mean residence time of about {est:.0f} "
                                              "iterations is expected in the (57, 57) islands",
                                        f"eps = {eps:g}: {txt} (criterion: the model's mean within a "
                                        f"factor 3 of {est:.0f})", ok))
            ax.set_xticks(xt, xl, fontsize=6)
            ax.set_title(f"({tz}°, {tx}°): mean residence (95% CI)\n* (size/d)^2; "
                         f"{n_tr} simulated tracers; blue: island set A, red: B", fontsize=8)
            ax.set_ylabel("iterations")
        fig.suptitle(f"{name}: SIMULATED residence times, deterministic model + collisional kicks",
                     fontsize=9)
        fig.tight_layout()
        path = save_figure(fig, out_dir / f"{name}.png")
        for key, exp in PAPER_EXPERIMENTS.items():
            p = ctx.protocol(*exp["protocol"])
            for eps in eps_list:
                regions = sim_regions(ctx, *exp["protocol"], eps)
                if eps > 0 and not regions:
                    continue
                ctx.progress(f"virtual experiment '{key}', eps = {eps:g}: {s.virtual_repeats} repeats")
                sim = D.virtual_experiment(p, eps, regions,
                                           n_repeats=s.virtual_repeats, iterations=exp["iterations"],
                                           seed=s.seed + 1, executor=D.SequentialExecutor(),
                                           progress=False)
                names = list(sim["names"])
                q = {n: [round(v, 1) for v in sim["quantiles"][n]] for n in names}
                q["outside"] = [round(v, 1) for v in sim["quantiles"]["outside"]]
                pct = {}
                for j, n in enumerate(names):
                    e = exp["in"].get(n)
                    if e is not None:
                        pct[n] = float(np.mean(sim["time_in"][:, j] <= e))
                numbers["virtual_experiments"][f"{key}, eps = {eps:g}"] = {
                    "experiment": exp, "quantiles_5_50_95": q,
                    "share_of_repeats_at_or_below_experiment": pct}
                claims.append(claim(name, f"experiment {key}: {exp['in']} iterations in the island "
                                          "sets" + (f", {exp['outside']} outside" if "outside" in exp
                                                    else "")
                                    + (f", per visit {exp['mean_per_visit']}" if "mean_per_visit" in exp
                                       else ""),
                                    f"eps = {eps:g}, {s.virtual_repeats} simulated repeats, 5/50/95% "
                                    f"quantiles of the iterations: {q}; share of repeats at or below "
                                    "the experiment: " + ", ".join(f"{n} {v:.2f}" for n, v in pct.items()),
                                    None))
        ctx.summary["residence"] = numbers
        return {"files": [path.name], "numbers": numbers, "claims": claims}

    return Panel(name, "residence times in the islands (simulated)", (57, 57), "residence", make, caption)
