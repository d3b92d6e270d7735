"""``summary.md``: the run, the panels, the claims one by one and the tables of numbers."""

from __future__ import annotations

import math
import os
import platform
import sys

__all__ = ["summary_md", "machine", "number", "coverage_words"]


def machine() -> dict:
    """The machine the run was made on."""
    return {"python": sys.version.split()[0], "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count()}


def number(x, fmt=".1f", missing="n/a"):
    """``x`` formatted, in words when it is not a finite number.

    >>> number(2.25, ".1f"), number(None), number(float("inf")), number(float("nan"))
    ('2.2', 'n/a', 'unbounded', 'n/a')
    """
    if x is None:
        return missing
    x = float(x)
    if math.isnan(x):
        return missing
    if math.isinf(x):
        return "unbounded" if x > 0 else "-unbounded"
    return format(x, fmt)


def coverage_words(bound):
    """The exact upper bound of the coverage (the share of the hemisphere outside
    every cell), in words when the cells fill it.

    >>> coverage_words(0.0), coverage_words(0.25)
    ('coverage: no mixing region (all cells)', 'coverage <= 0.250000')
    """
    if bound is None or bound <= 1e-12:
        return "coverage: no mixing region (all cells)"
    return f"coverage <= {bound:.6f}"


def _eps(x):
    return "n/a" if x is None else f"{x:g}"


def summary_md(result) -> str:
    """The Markdown summary of a run (the dict :func:`tumbler.reproduce.reproduce` returns)."""
    L = ["# tumbler reproduce: summary", "",
         f"Mode: {'quick (reduced tracer counts)' if result['settings']['quick'] else 'full (paper parameters)'}; "
         f"total {result['seconds']:.1f} s; tumbler {result['version']}; "
         f"python {result['machine']['python']} on {result['machine']['platform']}.", "",
         "Simulated panels replace the experimental ones (a, b of Figs. 1-4) and are labelled so.",
         "Cells are exact (certified area intervals); pictures are float renderings.", "",
         "## Panels", "", "| panel | status | files | seconds |", "|---|---|---|---|"]
    for name, r in result["panels"].items():
        L.append(f"| {name} | {r['status']} | {', '.join(r.get('files', []))} | "
                 f"{r.get('seconds', 0):.1f} |")
    L += ["", "## Claims, one by one", "",
          "| figure | paper says | models computed | verdict |", "|---|---|---|---|"]
    for c in result["claims"]:
        L.append(f"| {c['figure']} | {c['paper']} | {c['computed']} | {c['verdict']} |")
    L += ["", "## PWI cells per protocol (exact)", ""]
    for key, nums in result["cells"].items():
        lo, hi = nums["cells_area_fraction_interval"]
        L += [f"### ({key})", "",
              f"Search complete for {nums['search']['complete']}; {nums['n_cells']} cells in "
              f"{nums['n_orbits']} orbits; cells cover [{lo:.6f}, {hi:.6f}] of the hemisphere "
              f"({coverage_words(nums['coverage_upper_bound'])}).", "",
              "| orbit | period | cells | shape | area each (sr) | radius (deg) | rotation of f^p (deg) |",
              "|---|---|---|---|---|---|---|"]
        for o in nums["orbits"]:
            rad = "" if o["radius_deg"] is None else f"{o['radius_deg']:.4f}"
            # results written by tumbler 0.1 name the interval area_sr_interval_each
            a_lo, a_hi = o.get("area_interval_sr_each", o.get("area_sr_interval_each"))
            L.append(f"| {o['label']} | {o['period']} | {o['n_cells']} | {o['shape']} | "
                     f"[{a_lo:.10f}, {a_hi:.10f}] | {rad} | {o['rotation_deg']:.6f} |")
        if "sampled_coverage" in nums:
            L += ["", f"Sampled coverage (paper's metric): {nums['sampled_coverage']['value']:.4f} "
                      f"({nums['sampled_coverage']['note']})."]
        L.append("")
    L += ["## Islands per protocol and eps (FL model)", ""]
    isl = result.get("islands")
    if isinstance(isl, dict):
        L += ["| protocol, eps | elliptic island orbits: period x members, area each (sr) | "
              "hyperbolic orbits |", "|---|---|---|"]
        for k in sorted(isl):
            v = isl[k]
            desc = "; ".join(f"{o['period']} x {o['n_members']}, {o['area_sr_each']:.4f}"
                             for o in v["elliptic_orbits"]) or "none"
            L.append(f"| {k} | {desc} | {v['hyperbolic_orbits']} |")
        L += ["", f"Periods searched: <= {next(iter(isl.values()))['max_period']}; "
                  "areas are cross-sections on the r = 0.9 sphere.", ""]
    else:
        L += [str(isl), ""]
    L += ["## eps at which each PWI cell vanishes", ""]
    van = result.get("vanishing_eps")
    if isinstance(van, dict):
        L += ["| protocol | orbit (period) | alive up to eps | vanishes between | area by eps (sr) |",
              "|---|---|---|---|---|"]
        for k in sorted(van):
            eps_top = max((e for b in van[k]["branches"] for e, _ in b["area_by_eps"]), default=None)
            for b in van[k]["branches"]:
                br = b["vanish_bracket"] or ([b["last_alive"], b["vanishes_at"]]
                                             if b["vanishes_at"] is not None else None)
                persists = "persists" + ("" if eps_top is None else f" up to eps = {eps_top:g}")
                L.append(f"| {k} | {b['orbit']} ({b['period']}) | {_eps(b['last_alive'])} | "
                         f"{persists if br is None else f'{br[0]:.4f} and {br[1]:.4f}'} | "
                         + ", ".join(f"{e:g}: {number(a, '.4f')}" for e, a in b["area_by_eps"]) + " |")
            if not van[k]["branches"]:
                L.append(f"| {k} | no elliptic orbit at eps = 0 of the periods searched (indicator in "
                         "summary.json) | | | |")
        L.append("")
    else:
        L += [str(van), ""]
    L += ["## Residence times (diffusion model)", ""]
    res = result.get("residence")
    if isinstance(res, dict):
        L += [f"Simulated: eps = {', '.join(f'{e:g}' for e in res['eps'])}, rms kick "
              f"{res['diameter']:.4f} R per pass, "
              f"{res['tracers']} tracers x {res['iterations']} iterations per protocol, started in "
              "the islands.", "",
              "| protocol | island set (period) | mean residence (it.) | 95% CI | sojourns (censored) | "
              "mean per visit | (size/d)^2 | hops |", "|---|---|---|---|---|---|---|---|"]
        for k, rows in res["studies"].items():
            if isinstance(rows, str):
                L.append(f"| {k} | {rows} | | | | | | |")
                continue
            for d in rows:
                ci = d["ci95"]
                L.append(f"| {k} | {d['name']} ({d['period']}) | {number(d['mean_residence'])} | "
                         f"{number(ci[0])} - {number(ci[1])} | {d['n_sojourns']} ({d['n_censored']}) | "
                         f"{number(d['mean_per_visit'])} | {number(d['diffusive_estimate'], '.0f')} | "
                         f"{d['hops']} |")
        L += ["", "The paper's experiments, repeated (5 / 50 / 95 % quantiles of the iterations "
                  "spent in each set):", "",
              "| experiment | measured | simulated quantiles | share of repeats <= measured |",
              "|---|---|---|---|"]
        for k, v in res["virtual_experiments"].items():
            L.append(f"| {k} | {v['experiment']['in']} | {v['quantiles_5_50_95']} | "
                     f"{ {n: round(x, 2) for n, x in v['share_of_repeats_at_or_below_experiment'].items()} } |")
        L.append("")
    else:
        L += [str(res), ""]
    return "\n".join(L) + "\n"
