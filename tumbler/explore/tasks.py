"""The computations the explorer's worker runs (see :mod:`tumbler.explore.jobs`).

Each task takes the checked parameters of :mod:`tumbler.explore.inputs` and a
``report(fraction, text, partial=None)`` callback, and calls the project's
own functions for every number: the cells are ``pwi_geom.CellSearch`` as in
``tumbler cells``, the JSON is the one ``tumbler cells --json`` prints
(:func:`tumbler.cli.pwi.cells_json`), the figure the one of ``tumbler cells
--plot`` (:func:`pwi_geom.figure_cells`), the flowing-layer islands
``flowing_layer.find_islands`` as in ``tumbler islands`` and its figure that of
``tumbler islands --plot``.  What goes back to the page is plain data: the
cells' outlines and the exceptional arcs sampled in the bottom view
(:func:`pwi_geom.plotting.project`), tables, the JSON text and PNG bytes.

Examples
--------
>>> from tumbler.explore.inputs import cells_request
>>> r = cells_task(cells_request("90", "90", "90", "paper", "2", "1e-4", "2"), lambda *a, **k: None)
>>> [c["period"] for c in r["cells"]], round(r["coverage_upper"], 12)
([2, 2, 2, 2], 0.0)
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time

__all__ = ["cells_task", "islands_task", "warm_up", "TASKS", "CLOSED_FORM_SECONDS"]

#: time allowed for the closed forms (sympy) of one protocol's cells; the rest are marked not computed
CLOSED_FORM_SECONDS = 2.0


def _protocol(params):
    from .inputs import protocol_from_text

    return protocol_from_text(params["theta_z"], params["theta_x"], params["axis_angle"], params["sense"])[0]


def _png(draw) -> bytes:
    """Bytes of the figure ``draw(path)`` writes (a temporary file in the user's
    cache folder, removed)."""
    from .store import cache_dir

    fd, path = tempfile.mkstemp(suffix=".png", prefix="figure-", dir=cache_dir())
    os.close(fd)
    try:
        draw(path)
        with open(path, "rb") as f:
            return f.read()
    finally:
        with contextlib.suppress(OSError):
            os.remove(path)


def _cell_rows(cells, project):
    rows = []
    for c in cells:
        d = c.to_dict()
        xy = project(c.boundary_float(128), "bottom")
        rows.append({"period": d["period"], "orbit": d["orbit"], "shape": d["shape"], "center": d["center"],
                     "radius_deg": d["radius_deg"], "area_sr": d["area_sr"],
                     "area_interval_sr": d["area_interval_sr"], "rotation_deg": d["rotation_deg"],
                     "rotation_order": d["rotation_order"], "closed_form": None,
                     "x": xy[:, 0].tolist(), "z": xy[:, 1].tolist()})
    return rows


def _closed_forms(cells, rows, budget: float):
    """The closed form of the radius (discs) or area (polygons), one cell per
    orbit (its orbit's cells are congruent), within ``budget`` seconds."""
    t0 = time.monotonic()
    done = {}
    for c, row in zip(cells, rows):
        key = c.orbit
        if key not in done:
            if time.monotonic() - t0 > budget:
                done[key] = "(not computed: time budget)"
            else:
                try:
                    if c.shape == "disc":
                        done[key] = f"radius = {c.sympy_radius()}"
                    else:
                        done[key] = f"area = {c.sympy_area()}"
                except Exception as exc:  # noqa: BLE001 - a missing closed form is shown as such
                    done[key] = f"(none: {type(exc).__name__})"
        row["closed_form"] = done[key]


def cells_task(params: dict, report) -> dict:
    """Exact cells, exceptional set, closed forms, the CLI's JSON and figure.

    The bound and the periodicity verdict are those of the CLI's JSON
    (:func:`tumbler.cli.pwi.cells_json`): a certified periodic protocol has
    ``coverage_upper`` exactly 0, as ``tumbler cells`` prints it."""
    from pwi_geom import CellSearch, dumps_json, exceptional_set, figure_cells
    from pwi_geom import reset_predicate_stats
    from pwi_geom.plotting import project

    from tumbler.cli.pwi import cells_json

    t0 = time.monotonic()
    proto = _protocol(params)
    P, A, N = params["max_period"], params["min_area"], params["iterations"]
    reset_predicate_stats()  # the JSON's predicate counts are this computation's, as in one CLI run
    search = CellSearch(proto, max_period=P, min_area=A)
    for p in range(1, P + 1):  # one period at a time, for the progress bar (the same search as run())
        report(0.6 * (p - 1) / P, f"exact cells: period {p} of {P}")
        search.max_period = p
        search.run()
    shown = search.sorted_cells(above_min_area=True)
    cli = cells_json(proto, search, shown, P, A)  # the object tumbler cells --json prints
    out = {"label": params["label"], "notes": params["notes"], "params": _public(params),
           "cells": _cell_rows(shown, project), "coverage_upper": cli["coverage_upper"],
           "periodicity": cli["periodicity"], "seconds_cells": time.monotonic() - t0}
    out["json"] = dumps_json(cli, indent=1) + "\n"
    report(0.6, f"exceptional set: {N} iterations", {"cells": out})
    ex = exceptional_set(proto, N)
    arcs = {}
    for colour in ("blue", "red"):
        segs = [project(a.sample(12), "bottom") for a in ex[colour]]
        arcs[colour] = {"x": [s[:, 0].tolist() for s in segs], "z": [s[:, 1].tolist() for s in segs]}
    out["arcs"] = arcs
    report(0.8, "closed forms", {"arcs": arcs})
    _closed_forms(shown, out["cells"], CLOSED_FORM_SECONDS)
    report(0.9, "figure (PNG)", {"closed_forms": [r["closed_form"] for r in out["cells"]]})
    out["png"] = _png(lambda path: figure_cells(proto, shown, path, exceptional=ex))
    out["seconds"] = time.monotonic() - t0
    return out


def islands_task(params: dict, report) -> dict:
    """Flowing-layer islands at one eps (as ``tumbler islands``) and the
    Poincare section figure with their boundaries (``tumbler islands --plot``)."""
    from flowing_layer import find_islands, poincare_section
    from flowing_layer.plotting import plot_section_figure
    from pwi_geom import dumps_json

    from tumbler.cli.flowing_layer import islands_json

    t0 = time.monotonic()
    proto = _protocol(params)
    eps, P, g, interface = params["eps"], params["fl_max_period"], params["grid"], params["interface"]
    r = 0.9
    report(0.05, f"flowing-layer islands at eps = {eps:g}")
    isl = find_islands(proto, eps, max_period=P, radius=r, interface=interface, grid=g)
    report(0.7, "Poincare section")
    sec = poincare_section(proto, eps, radius=r if r > eps else 0.9, tracers=500, iterations=300,
                           interface=interface)
    png = _png(lambda path: plot_section_figure(sec, path, islands=[i for i in isl if i.kind == "elliptic"]))
    rows = [{"period": i.period, "orbit": i.orbit, "kind": i.kind, "area_sr": i.area_sr,
             "area_error_sr": i.area_error_sr if i.kind == "elliptic" else None, "radius_deg": i.radius_deg,
             "center": [float(v) for v in i.center], "surface": i.surface} for i in isl]
    return {"label": params["label"], "notes": params["notes"], "params": _public(params), "islands": rows,
            "json": dumps_json(islands_json(proto, eps, interface, r, P, isl), indent=1) + "\n", "png": png,
            "seconds": time.monotonic() - t0}


def _public(params):
    return {k: v for k, v in params.items() if k not in ("notes",)}


def warm_up() -> None:
    """Imports and compiled kernels, on a tiny protocol (a new worker runs it first)."""
    from .inputs import cells_request

    cells_task(cells_request("90", "90", "90", "paper", "2", "1e-4", "1"), lambda *a, **k: None)


TASKS = {"cells": cells_task, "islands": islands_task}
