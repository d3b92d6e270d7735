"""The paper's statements, one by one, next to what the models computed.

A claim is ``{"figure", "paper", "computed", "verdict"}``; the verdict is
``consistent``, ``CONTRADICTED`` or ``qualitative`` (the statement is not
sharp enough for a computed verdict: the numbers are given so that the
reader can judge).

>>> claim("fig1d", "two period-3 orbits", "2 orbits of period 3", True)["verdict"]
'consistent'
"""

from __future__ import annotations

from .orbits import island_orbits
from .paper import PAPER_VANISHING_EPS

__all__ = ["claim", "pwi_claims", "fl_island_claims", "series_claims", "FL_STATEMENTS",
           "SERIES_STATEMENTS", "VERDICTS"]

VERDICTS = {True: "consistent", False: "CONTRADICTED", None: "qualitative"}


def claim(figure, statement, computed, verdict):
    """A paper statement next to what the models computed.

    ``verdict``: True (consistent), False (contradicted) or None (qualitative;
    the reader judges from ``computed``)."""
    return {"figure": figure, "paper": statement, "computed": computed, "verdict": VERDICTS[verdict]}


def pwi_claims(name, tz, tx, nums, ref_area=None):
    """Claims of a PWI panel from its numbers (:func:`..pwi_panels.cells_numbers`);
    ``ref_area``: area of the largest (57, 57) cell, the yardstick of Figs. 3c and 4d."""
    orbits = nums["orbits"]
    out = []
    if not orbits:
        return [claim(name, "PWI cells", f"no cell of period <= {nums['search']['max_period']} "
                      f"and area >= {nums['search']['min_area_sr']:g} sr", None)]
    big = orbits[0]
    if (tz, tx) == (57, 57):
        top = [o for o in orbits if abs(o["area_sr_each"] - big["area_sr_each"]) <= 1e-9]
        ok = len(top) == 2 and all(o["period"] == 3 and o["n_cells"] == 3 for o in top)
        out.append(claim(name, "Fig. 1d: the largest PWI cells are two sets of period-3 cells "
                               "(A1-A3, B1-B3)",
                         f"largest cells: {sum(o['n_cells'] for o in top)} cells in {len(top)} orbit(s) "
                         f"of period(s) {sorted({o['period'] for o in top})}, "
                         f"{big['area_sr_each']:.6f} sr each; next largest: "
                         + (f"period {orbits[len(top)]['period']}, {orbits[len(top)]['area_sr_each']:.6f} sr"
                            if len(orbits) > len(top) else "none"), ok))
    elif (tz, tx) == (90, 90):
        lo, hi = nums["cells_area_fraction_interval"]
        ok = lo <= 1 + 1e-12 and hi >= 1 - 1e-12 and all(o["period"] == 2 for o in orbits)
        out.append(claim(name, "Fig. 2c: trivial period-2 rearrangement of the entire domain",
                         f"{nums['n_cells']} cells of period(s) {sorted({o['period'] for o in orbits})} "
                         f"cover a fraction [{lo:.15f}, {hi:.15f}] of the hemisphere; "
                         f"f^p on each cell has order {big['rotation_order']} "
                         "(the period is that of the cells as sets)", ok))
    elif (tz, tx) in ((75, 60), (45, 45)):
        frac = nums["cells_area_fraction_interval"][1]
        stmt = ("Fig. 3c: a mostly mixed domain with a few small cells" if (tz, tx) == (75, 60) else
                "Fig. 4d: no large cells; an arrowhead pattern of multiple small cells")
        rel = (f"{big['area_sr_each'] / ref_area:.3f} x the (57, 57) period-3 cell" if ref_area else
               "no (57, 57) cell found to compare with")
        out.append(claim(name, stmt,
                         f"{nums['n_cells']} cells in {nums['n_orbits']} orbits, covering at most "
                         f"{100 * frac:.2f}% of the hemisphere; largest cell {big['area_sr_each']:.6f} sr "
                         f"(period {big['period']}) = {rel}", None))
    return out


FL_STATEMENTS = {
    (57, 57): ("Fig. 1c: at eps = 0.15 the FL model mixes everywhere except in two sets of period-3 "
               "regions (A1-A3, B1-B3)", lambda o: len(o) >= 2 and o[0]["period"] == o[1]["period"] == 3
               and all(x["period"] != 3 or x in o[:2] for x in o) and all(x["n_members"] == 3 for x in o[:2])),
    (90, 90): ("Fig. 2b: two sets of period-2 non-mixing regions (A1-A2, B1-B2)",
               lambda o: len(o) >= 2 and o[0]["period"] == o[1]["period"] == 2),
    (75, 60): ("Fig. 3b: tracers are mixed throughout the domain (no non-mixing region)",
               lambda o: all(x["area_sr_each"] < 1e-3 for x in o)),
    (45, 45): ("Fig. 4c: two thin sets of period-3 islands (red and blue fingers)",
               lambda o: len(o) >= 2 and o[0]["period"] == o[1]["period"] == 3),
}
"""Statements of the FL sections and the criterion on the island orbits (largest first)."""


def fl_island_claims(name, tz, tx, eps, orbits, n_hyp):
    """The claim of an FL section panel on its islands (:func:`flowing_layer.find_islands`)."""
    st = FL_STATEMENTS.get((tz, tx))
    if st is None:
        return []
    desc = "; ".join(f"period {o['period']} x {o['n_members']}, {o['area_sr_each']:.4f} sr each"
                     for o in orbits) or "none"
    return [claim(name, st[0], f"flowing_layer.find_islands at eps = {eps:g}: elliptic islands "
                               f"(largest first): {desc}; {n_hyp} hyperbolic orbits", bool(st[1](orbits)))]


SERIES_STATEMENTS = {
    (57, 57): "Fig. 5a: all PWI cells are gone by eps = 0.20",
    (90, 90): "Fig. 5b: the cells shrink but persist up to eps = 0.20",
    (45, 45): "Fig. 5c: all PWI cells are gone by eps = 0.05; new islands appear for eps >= 0.15",
    (45, 15): "ED Fig. 1c: non-mixing regions become prominent with increasing eps",
}


def vanishing_verdict(tz, tx, firsts):
    """Fig. 5: True/False if the vanishing ``eps`` of every cell (None: persists)
    matches :data:`..paper.PAPER_VANISHING_EPS`, None for a protocol it does not state."""
    if (tz, tx) not in PAPER_VANISHING_EPS or not firsts:
        return None
    by = PAPER_VANISHING_EPS[(tz, tx)]
    if by is None:
        return all(f is None for f in firsts)
    return all(f is not None and f <= by + 1e-12 for f in firsts)


def series_claims(ctx, name, tz, tx, comp, method, verdict, eps_list, cont):
    """The claims of an eps-series panel: the vanishing of the PWI cells, and for
    (45, 45) and (45, 15) the FL islands that appear at larger eps."""
    out = [claim(name, SERIES_STATEMENTS[(tz, tx)], (comp or "no PWI cells") + f" ({method})", verdict)]
    if (tz, tx) == (45, 45):
        late = [e for e in eps_list if e >= 0.15 - 1e-12]
        found = {}
        for e in late:
            orbits, _ = island_orbits(ctx.islands(tz, tx, e))
            found[e] = [(o["period"], round(o["area_sr_each"], 4)) for o in orbits]
        gone = bool(cont) and all(b["vanishes_at"] is not None and b["vanishes_at"] <= 0.05 + 1e-12
                                  for b in cont)
        ok = gone and all(found[e] for e in late)
        out.append(claim(name, "Fig. 5c: new non-mixing regions appear for eps >= 0.15 (after the "
                               "PWI cells vanished)",
                         f"elliptic FL islands (period, sr each) at eps {late}: {found}; all eps = 0 "
                         f"branches gone by 0.05: {gone}", ok))
    if (tz, tx) == (45, 15):
        tot = {}
        per = {}
        for e in [e for e in eps_list if e > 0]:
            orbits, _ = island_orbits(ctx.islands(tz, tx, e))
            tot[e] = sum(o["area_sr_each"] * o["n_members"] for o in orbits)
            per[e] = sorted({o["period"] for o in orbits})
        es = sorted(tot)
        ok = bool(es) and tot[es[-1]] > tot[es[0]] and any(4 in v for v in per.values())
        if ok and any(tot[b] < tot[a] for a, b in zip(es, es[1:])):
            ok = None  # grows overall but not monotonically: the reader judges
        out.append(claim(name, "ED Fig. 1: period-4 non-mixing regions, more prominent with "
                               "increasing eps",
                         "total area of the elliptic FL islands (sr) by eps: "
                         + ", ".join(f"{e:g}: {tot[e]:.4f} (periods {per[e]})" for e in es), ok))
    return out
