"""The explorer's page: a Bokeh document per browser tab.

Left, the atlas map of a store (a rectangle per protocol of the grid, its
numbers on hover, a click picks it; colour bar; the quantity, the axis angle
G and the store chosen among the store's values; the paper's protocols
marked).  Right, the picked or typed protocol: its exact cells in the bottom
view coloured by orbit with the exceptional set as exact arcs, the table of
cells, the certified bound, and on request the flowing-layer islands.  Every
computation goes to the server's :class:`tumbler.explore.jobs.Runner`; the
page polls it (a periodic callback), so it never waits on a computation, and
shows the server's state (the computation running, from whichever tab, and
how many wait) as well as its own computation's (queued behind others,
running, done, cancelled, refused).  For scripts and tests, the status's
``tags`` name the state and the computation (``submitted:ID``,
``queued:ID:AHEAD``, ``running:ID:PID``, ``done:ID``, ``cancelled:ID:PID``,
``error:ID``, ``refused:ID``, the finished ones followed by
``interval:START:END``, when it ran by the server's monotonic clock;
``invalid`` for a bad input), and those of the server's line
``running:ID:PID`` or ``idle:PID``, then ``waiting:N``.
Exports: the PNG and the JSON of the command line for the same protocol, and
the command line itself.

The page computes nothing itself: the map shows the store's values, the
cells view the task's results (:mod:`tumbler.explore.tasks`).
"""

from __future__ import annotations

import base64
import html
import math

import numpy as np

__all__ = ["make_document", "PAPER_PROTOCOLS", "POLL_MS"]

#: how often a page asks the runner about its computation (milliseconds)
POLL_MS = 150

from tumbler.atlas.plotting import PAPER_PROTOCOLS  # noqa: E402 - the atlas figure's marks

_DOWNLOAD_JS = """
const data = src.data;
if (!data.text || data.text.length == 0 || !data.text[0]) { return; }
let blob;
if (kind == 'png') {
  const bin = atob(data.text[0]);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) { bytes[i] = bin.charCodeAt(i); }
  blob = new Blob([bytes], {type: 'image/png'});
} else {
  blob = new Blob([data.text[0]], {type: 'application/json'});
}
const a = document.createElement('a');
a.href = URL.createObjectURL(blob);
a.download = data.name[0];
document.body.appendChild(a);
a.click();
setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
"""


def _fmt(v, digits=6):
    if v is None:
        return ""
    if isinstance(v, float) and not math.isfinite(v):
        return ""
    return f"{v:.{digits}g}" if isinstance(v, float) else str(v)


def _verdict(v: dict) -> str:
    """One line of the periodicity verdict of ``tumbler cells --json`` (its ``periodicity``)."""
    if v["verdict"] == "periodic":
        L = v["periodic_period"]
        return f"certified periodic at level {L}: every atom of f^{L} maps onto itself, coverage 0 exactly"
    if v["verdict"] == "non-periodic":
        w = v.get("witness") or {}
        return (f"certified non-periodic: a period-{w.get('period', '?')} {w.get('shape', 'cell')} whose "
                "rotation has infinite order")
    return f"periodicity undecided up to period {v['searched_period']}"


def _grid_data(ds, choice, G):
    """The map's rectangles at axis angle ``G``: one row per protocol, every
    store value shown on hover (taken from the store as they are)."""
    sub = ds.sel(axis_angle=G)
    tz = np.asarray(ds["theta_z"].values, float)
    tx = np.asarray(ds["theta_x"].values, float)
    TZ, TX = np.meshgrid(tz, tx, indexing="ij")

    def var(name, eps=None):
        da = sub[name]
        if eps is not None:
            da = da.sel(eps=eps)
        return np.asarray(da.values, float).ravel()

    value = var(choice.variable, choice.eps)
    if choice.variable == "largest_period" or choice.log:
        value = np.where(value > 0, value, np.nan)  # no cell / no island: blank, as in the atlas figure
    data = {"theta_z": TZ.ravel(), "theta_x": TX.ravel(), "value": value,
            "coverage_upper": var("coverage_upper"), "largest_period": var("largest_period"),
            "largest_area_sr": var("largest_area_sr"), "n_cells": var("n_cells")}
    if "phi" in sub:
        data["phi"] = var("phi")
    if "fl_island_area_sr" in sub and choice.eps is not None:
        data["fl_island_area_sr"] = var("fl_island_area_sr", choice.eps)
    w = float(np.min(np.diff(tz))) if len(tz) > 1 else 1.0
    h = float(np.min(np.diff(tx))) if len(tx) > 1 else 1.0
    data["w"], data["h"] = np.full(TZ.size, w), np.full(TZ.size, h)
    return data, w, h


def make_document(doc, *, stores, runner, defaults=None):
    """Build one tab's page into the Bokeh document ``doc``.

    ``stores``: list of ``(label, dataset)``; ``runner``: the server's
    :class:`~tumbler.explore.jobs.Runner`.
    """
    from bokeh.layouts import column, row
    from bokeh.models import (Button, ColorBar, ColumnDataSource, CustomJS, DataTable, Div, HoverTool,
                              LinearColorMapper, LogColorMapper, Select, TableColumn, TapTool, TextInput)
    from bokeh.palettes import Category20, Cividis256, Magma256, Viridis256
    from bokeh.plotting import figure

    from .commands import cells_command, islands_command
    from .inputs import PAGE_LIMITS, cells_request, islands_request
    from .store import map_choices

    d = {"max_period": "12", "min_area": "1e-4", "iterations": "40", "eps": "0.15"}
    d.update(defaults or {})
    owner = object()
    state = {"job": None, "seen": None, "view": None, "cells_of": None, "islands_of": None}

    # ---------------------------------------------------------------- left: the map
    store_sel = Select(title="store", options=[(str(i), lab) for i, (lab, _) in enumerate(stores)], value="0",
                       width=420, name="store")
    quantity = Select(title="map", width=300, name="quantity")
    gsel = Select(title="axis angle G (degrees)", width=150, name="axis_angle")
    grid_src = ColumnDataSource(data={"theta_z": [], "theta_x": [], "value": [], "w": [], "h": []},
                                name="grid_source")
    marks = ColumnDataSource(data={"theta_z": [], "theta_x": []}, name="paper_marks")
    mapper = LinearColorMapper(palette=Viridis256, nan_color="white")
    fmap = figure(width=520, height=470, title="atlas", x_axis_label="theta_z (degrees)",
                  y_axis_label="theta_x (degrees)", tools="pan,wheel_zoom,box_zoom,reset,save",
                  name="atlas_map", toolbar_location="above")
    rects = fmap.rect("theta_z", "theta_x", width="w", height="h", source=grid_src,
                      fill_color={"field": "value", "transform": mapper}, line_color=None,
                      selection_line_color="red", selection_line_width=2, nonselection_fill_alpha=1.0)
    fmap.scatter("theta_z", "theta_x", source=marks, marker="circle", size=12, fill_color=None,
                 line_color="red", line_width=2, legend_label="the paper's protocols")
    fmap.add_layout(fmap.legend[0], "below")
    hover = HoverTool(renderers=[rects], tooltips=[("theta_z, theta_x", "@theta_z, @theta_x"),
                                                   ("coverage upper", "@coverage_upper{0.000000}"),
                                                   ("cells", "@n_cells"),
                                                   ("largest cell period", "@largest_period"),
                                                   ("largest cell area (sr)", "@largest_area_sr{0.000000}"),
                                                   ("shown", "@value")])
    fmap.add_tools(hover, TapTool(renderers=[rects]))
    cbar = ColorBar(color_mapper=mapper, width=12, title="")
    fmap.add_layout(cbar, "right")
    store_info = Div(text="", width=520, name="store_info")

    def current_ds():
        return stores[int(store_sel.value)][1]

    def refresh_choices():
        ds = current_ds()
        ch = map_choices(ds)
        quantity.options = [(c.key, c.label) for c in ch]
        if quantity.value not in [c.key for c in ch]:
            quantity.value = ch[0].key
        gs = [f"{float(g):g}" for g in ds["axis_angle"].values]
        gsel.options = gs
        if gsel.value not in gs:
            gsel.value = "90" if "90" in gs else gs[0]
        a = ds.attrs
        store_info.text = (f"{ds.sizes['theta_z']} x {ds.sizes['theta_x']} x {ds.sizes['axis_angle']} protocols, "
                           f"sense {html.escape(str(a.get('sense', '?')))}; "
                           f"{html.escape(str(a.get('completeness', '')))}")

    def refresh_map():
        ds = current_ds()
        ch = {c.key: c for c in map_choices(ds)}[quantity.value]
        G = float(gsel.value)
        Gval = ds["axis_angle"].values[np.argmin(np.abs(ds["axis_angle"].values - G))]
        data, w, h = _grid_data(ds, ch, Gval)
        grid_src.selected.indices = []
        grid_src.data = data
        v = data["value"][np.isfinite(data["value"])]
        if ch.log:
            new = LogColorMapper(palette=Magma256 if ch.variable == "largest_area_sr" else Cividis256,
                                 nan_color="white", low=1e-4, high=2 * math.pi)
        elif ch.variable == "largest_period":
            lo, hi = (float(v.min()), float(v.max())) if len(v) else (1.0, 2.0)
            new = LinearColorMapper(palette=Viridis256, nan_color="white", low=lo - 0.5, high=hi + 0.5)
        else:
            new = LinearColorMapper(palette=Viridis256, nan_color="white", low=0.0, high=1.0)
        rects.glyph.fill_color = {"field": "value", "transform": new}
        cbar.color_mapper = new
        cbar.title = ch.label
        fmap.title.text = f"{ch.label}, G = {G:g} deg"
        tz, tx = ds["theta_z"].values, ds["theta_x"].values
        on = [p for p in PAPER_PROTOCOLS if Gval == 90 and np.isclose(tz, p[0]).any() and np.isclose(tx, p[1]).any()]
        marks.data = {"theta_z": [float(p[0]) for p in on], "theta_x": [float(p[1]) for p in on]}

    # ---------------------------------------------------------------- right: the protocol
    tz_in = TextInput(title="theta_z (degrees)", value="57", width=130, name="theta_z")
    tx_in = TextInput(title="theta_x (degrees)", value="57", width=130, name="theta_x")
    g_in = TextInput(title="axis angle G", value="90", width=100, name="protocol_axis_angle")
    sense = Select(title="sense", options=["paper", "right"], value="paper", width=90, name="sense")
    mp_in = TextInput(title=f"max period (<= {PAGE_LIMITS['max period']})", value=d["max_period"], width=130,
                      name="max_period")
    ma_in = TextInput(title="min area (sr)", value=d["min_area"], width=100, name="min_area")
    it_in = TextInput(title="arcs: iterations", value=d["iterations"], width=110, name="iterations")
    go = Button(label="Exact cells", button_type="primary", width=110, name="compute")
    cancel = Button(label="Cancel", button_type="warning", width=80, name="cancel", disabled=True)
    eps_in = TextInput(title="flowing layer: eps", value=d["eps"], width=120, name="eps")
    flp_in = TextInput(title=f"islands: max period (<= {PAGE_LIMITS['fl max period']})", value="3", width=150,
                       name="fl_max_period")
    flg_in = TextInput(title=f"islands: grid (<= {PAGE_LIMITS['fl grid']})", value="6000", width=140,
                       name="fl_grid")
    fl_go = Button(label="Flowing-layer islands", width=160, name="compute_fl")
    status = Div(text="Click the map or type a protocol.", width=620, name="status")
    progress = Div(text="", width=620, name="progress")
    summary = Div(text="", width=620, name="summary")

    cells_src = ColumnDataSource(data={"x": [], "z": [], "colour": [], "period": [], "orbit": [], "radius": [],
                                       "area": []}, name="cells_source")
    arcs_src = {c: ColumnDataSource(data={"x": [], "z": []}, name=f"arcs_{c}") for c in ("blue", "red")}
    fcells = figure(width=470, height=470, title="exact cells (bottom view)", x_range=(-1.05, 1.05),
                    y_range=(-1.05, 1.05), match_aspect=True, x_axis_label="x", y_axis_label="z",
                    tools="pan,wheel_zoom,box_zoom,reset", name="cells_view", toolbar_location="above")
    t = np.linspace(0, 2 * np.pi, 361)
    fcells.line(np.cos(t), np.sin(t), color="black", line_width=1)
    for c, col in (("blue", "#1f77b4"), ("red", "#d62728")):
        fcells.multi_line("x", "z", source=arcs_src[c], line_color=col, line_width=0.6, line_alpha=0.8)
    patches = fcells.patches("x", "z", source=cells_src, fill_color="colour", fill_alpha=0.75, line_color="black",
                             line_width=0.4)
    fcells.add_tools(HoverTool(renderers=[patches], tooltips=[("period", "@period"), ("orbit", "@orbit"),
                                                              ("radius (deg)", "@radius"),
                                                              ("area (sr)", "@area")]))
    table_src = ColumnDataSource(data={k: [] for k in ("period", "orbit", "shape", "center", "radius_deg",
                                                       "area_interval", "rotation_deg", "closed_form")},
                                 name="cells_table_source")
    table = DataTable(source=table_src, width=620, height=230, index_position=None, name="cells_table", reorderable=False,
                      columns=[TableColumn(field="period", title="period", width=45),
                               TableColumn(field="orbit", title="orbit", width=40),
                               TableColumn(field="shape", title="shape", width=55),
                               TableColumn(field="center", title="centre (x, y, z)", width=170),
                               TableColumn(field="radius_deg", title="radius (deg)", width=90),
                               TableColumn(field="area_interval", title="area (sr), certified", width=200),
                               TableColumn(field="rotation_deg", title="rotation (deg)", width=90),
                               TableColumn(field="closed_form", title="closed form", width=400)])
    fl_view = Div(text="", width=620, name="fl_view")
    fl_table_src = ColumnDataSource(data={k: [] for k in ("period", "orbit", "kind", "area", "radius_deg",
                                                          "center")}, name="fl_table_source")
    fl_table = DataTable(source=fl_table_src, width=620, height=160, index_position=None, name="fl_table", reorderable=False,
                         columns=[TableColumn(field="period", title="period", width=45),
                                  TableColumn(field="orbit", title="orbit", width=40),
                                  TableColumn(field="kind", title="kind", width=70),
                                  TableColumn(field="area", title="area (sr) +- error", width=150),
                                  TableColumn(field="radius_deg", title="radius (deg)", width=90),
                                  TableColumn(field="center", title="centre (x, y, z)", width=200)],
                         visible=False)
    png_src = ColumnDataSource(data={"text": [""], "name": ["cells.png"]}, name="png_export")
    json_src = ColumnDataSource(data={"text": [""], "name": ["cells.json"]}, name="json_export")
    png_btn = Button(label="PNG", width=70, disabled=True, name="export_png")
    json_btn = Button(label="JSON", width=70, disabled=True, name="export_json")
    png_btn.js_on_click(CustomJS(args={"src": png_src, "kind": "png"}, code=_DOWNLOAD_JS))
    json_btn.js_on_click(CustomJS(args={"src": json_src, "kind": "json"}, code=_DOWNLOAD_JS))
    command = TextInput(title="the command line that reproduces this view", value="", width=620,
                        name="command")
    worker = Div(text="", width=620, name="worker", styles={"color": "#777", "font-size": "11px"})

    def show_message(text, kind="error"):
        colour = {"error": "#b00020", "info": "#333", "busy": "#7a4f00"}[kind]
        status.text = f'<span class="{kind}" style="color:{colour}">{html.escape(text)}</span>'

    def clear_exports():
        png_src.data = {"text": [""], "name": [png_src.data["name"][0]]}
        json_src.data = {"text": [""], "name": [json_src.data["name"][0]]}
        png_btn.disabled = json_btn.disabled = True

    def clear_cells():
        cells_src.data = {k: [] for k in cells_src.data}
        for s in arcs_src.values():
            s.data = {"x": [], "z": []}
        table_src.data = {k: [] for k in table_src.data}
        summary.text = ""
        fcells.title.text = "exact cells (bottom view)"
        state["cells_of"] = None

    def clear_islands():
        fl_view.text = ""
        fl_table_src.data = {k: [] for k in fl_table_src.data}
        fl_table.visible = False
        state["islands_of"] = None

    def submit(kind):
        try:
            if kind == "cells":
                params = cells_request(tz_in.value, tx_in.value, g_in.value, sense.value, mp_in.value,
                                       ma_in.value, it_in.value)
            else:
                params = islands_request(tz_in.value, tx_in.value, g_in.value, sense.value, eps_in.value,
                                         flp_in.value, flg_in.value)
        except ValueError as exc:
            show_message(str(exc))
            status.tags = ["invalid"]
            return
        job = runner.submit(owner, kind, params)
        state["job"], state["seen"], state["view"] = job, None, kind
        status.tags = [f"submitted:{job.id}"]
        clear_exports()
        if kind == "cells" or state["cells_of"] != params["label"]:  # the right side shows one protocol
            clear_cells()
        if kind == "islands" or state["islands_of"] != params["label"]:
            clear_islands()
        state["cells_of" if kind == "cells" else "islands_of"] = params["label"]
        command.value = cells_command(params) if kind == "cells" else islands_command(params)
        notes = "; ".join(params["notes"])
        show_message(f"{params['label']}: {'exact cells' if kind == 'cells' else 'flowing-layer islands'} "
                     f"requested" + (f" (note: {notes})" if notes else ""), "info")
        poll()

    def on_cancel():
        job = state["job"]
        if job is not None:
            runner.cancel(job)
        poll()

    def on_tap(attr, old, new):
        if not new:
            return
        i = new[0]
        data = grid_src.data
        tz_in.value = f"{float(data['theta_z'][i]):g}"
        tx_in.value = f"{float(data['theta_x'][i]):g}"
        g_in.value = gsel.value
        sense.value = str(current_ds().attrs.get("sense", "paper"))
        submit("cells")

    def show_cells(res):
        colours = Category20[20]
        rows = res["cells"]
        cells_src.data = {"x": [r["x"] for r in rows], "z": [r["z"] for r in rows],
                          "colour": [colours[r["orbit"] % 20] for r in rows],
                          "period": [r["period"] for r in rows], "orbit": [r["orbit"] for r in rows],
                          "radius": [_fmt(r["radius_deg"], 9) for r in rows],
                          "area": [_fmt(r["area_sr"], 9) for r in rows]}
        table_src.data = {"period": [r["period"] for r in rows], "orbit": [r["orbit"] for r in rows],
                          "shape": [r["shape"] for r in rows],
                          "center": ["(" + ", ".join(f"{v:+.5f}" for v in r["center"]) + ")" for r in rows],
                          "radius_deg": [_fmt(r["radius_deg"], 9) for r in rows],
                          "area_interval": [f"[{r['area_interval_sr'][0]:.9g}, {r['area_interval_sr'][1]:.9g}]"
                                            for r in rows],
                          "rotation_deg": [_fmt(r["rotation_deg"], 9) for r in rows],
                          "closed_form": [r["closed_form"] or "" for r in rows]}
        p = res["params"]
        periods = sorted({r["period"] for r in rows})
        summary.text = (f"<b>{html.escape(res['label'])}</b>: <span class='ncells'>{len(rows)}</span> cells "
                        f"(periods {', '.join(map(str, periods)) or 'none'}), complete for period &le; "
                        f"{p['max_period']} and area &ge; {p['min_area']:g} sr; certified mixing bound "
                        f"<b>coverage &le; <span class='coverage'>{res['coverage_upper']:.6f}</span></b><br>"
                        f"<span class='verdict'>{html.escape(_verdict(res['periodicity']))}</span>")
        fcells.title.text = (f"exact cells of {res['label']} (bottom view, colour: orbit)" if len(res["label"]) <= 24
                             else "exact cells (bottom view, colour: orbit)")  # a long label: in the summary
        json_src.data = {"text": [res["json"]], "name": ["cells.json"]}
        json_btn.disabled = False

    def show_fl(res):
        rows = res["islands"]
        fl_table_src.data = {"period": [r["period"] for r in rows], "orbit": [r["orbit"] for r in rows],
                             "kind": [r["kind"] for r in rows],
                             "area": [_fmt(r["area_sr"], 5) + ("" if r["area_error_sr"] is None else
                                                              f" +- {r['area_error_sr']:.2g}") for r in rows],
                             "radius_deg": [_fmt(r["radius_deg"], 5) for r in rows],
                             "center": ["(" + ", ".join(f"{v:+.4f}" for v in r["center"]) + ")" for r in rows]}
        fl_table.visible = True
        b64 = base64.b64encode(res["png"]).decode()
        ell = sum(r["kind"] == "elliptic" for r in rows)
        fl_view.text = (f"<b>{html.escape(res['label'])}, eps = {res['params']['eps']:g}</b>: {len(rows)} periodic "
                        f"points (period &le; {res['params']['fl_max_period']}), {ell} elliptic<br>"
                        f'<img src="data:image/png;base64,{b64}" style="width:600px" alt="Poincare section">')
        json_src.data = {"text": [res["json"]], "name": ["islands.json"]}
        png_src.data = {"text": [b64], "name": ["islands.png"]}
        json_btn.disabled = png_btn.disabled = False

    def show_server():
        """The server-wide line: what runs (from any tab) and how many wait."""
        st = runner.state()
        if st["running"] is None:
            worker.text = (f"one computation at a time on this server (all tabs): idle; worker process "
                           f"{st['pid']}")
            worker.tags = [f"idle:{st['pid']}", f"waiting:{st['waiting']}"]
        else:
            job = state["job"]
            mine = job is not None and job.id == st["running"]
            worker.text = (f"one computation at a time on this server (all tabs): computation {st['running']} "
                           f"({'this tab' if mine else 'another tab'}) runs in worker process {st['pid']}, "
                           f"{st['waiting']} waiting")
            worker.tags = [f"running:{st['running']}:{st['pid']}", f"waiting:{st['waiting']}"]

    def poll():
        show_server()
        job = state["job"]
        if job is None:
            cancel.disabled = True
            return
        snap = runner.snapshot(job)
        key = (snap["state"], round(snap["progress"], 3), snap["text"], tuple(sorted(snap["partial"])),
               snap["ahead"])
        if key == state["seen"]:
            return
        state["seen"] = key
        st = snap["state"]
        cancel.disabled = st not in ("queued", "running")
        interval = f"interval:{snap['t_start']!r}:{snap['t_end']!r}"  # server clock (time.monotonic)
        bar = (f'<progress max="1" value="{snap["progress"]:.3f}" style="width:300px"></progress> '
               f'<span class="progress_text">{html.escape(snap["text"])}</span>')
        if st == "queued":
            progress.text = (f"waiting: {snap['ahead']} computation(s) of this server (any tab) run or wait "
                             "before it; one runs at a time")
            show_message(f"{job.params['label']}: queued (computation {job.id}): the server is computing "
                         "another request", "busy")
            status.tags = [f"queued:{job.id}:{snap['ahead']}"]
        elif st == "running":
            progress.text = bar
            part = snap["partial"]
            if job.kind == "cells" and "cells" in part and not table_src.data["period"]:
                show_cells(part["cells"])
            if job.kind == "cells" and "arcs" in part and not arcs_src["blue"].data["x"]:
                for c in ("blue", "red"):
                    arcs_src[c].data = part["arcs"][c]
            show_message(f"{job.params['label']}: computing (computation {job.id}, worker process {snap['pid']})",
                         "busy")
            status.tags = [f"running:{job.id}:{snap['pid']}"]
        elif st == "done":
            res = snap["result"]
            progress.text = ""
            if job.kind == "cells":
                show_cells(res)
                for c in ("blue", "red"):
                    arcs_src[c].data = res["arcs"][c]
                png_src.data = {"text": [base64.b64encode(res["png"]).decode()], "name": ["cells.png"]}
                png_btn.disabled = False
                show_message(f"{res['label']}: done in {snap['seconds']:.2f} s (cells in "
                             f"{res['seconds_cells']:.2f} s)", "info")
            else:
                show_fl(res)
                show_message(f"{res['label']}: flowing-layer islands done in {snap['seconds']:.2f} s", "info")
            status.tags = [f"done:{job.id}", interval]
        elif st == "cancelled":
            progress.text = ""
            show_message(f"{job.params['label']}: {snap['text']}", "info")
            status.tags = [f"cancelled:{job.id}:{snap['pid']}", interval]
        else:  # error, refused
            progress.text = ""
            show_message(f"{job.params['label']}: {snap['text']}")
            status.tags = [f"{st}:{job.id}", interval]

    def on_session_destroyed(session_context):
        job = state["job"]
        if job is not None:
            runner.cancel(job)

    refresh_choices()
    refresh_map()
    store_sel.on_change("value", lambda a, o, n: (refresh_choices(), refresh_map()))
    quantity.on_change("value", lambda a, o, n: refresh_map())
    gsel.on_change("value", lambda a, o, n: refresh_map())
    grid_src.selected.on_change("indices", on_tap)
    go.on_click(lambda: submit("cells"))
    fl_go.on_click(lambda: submit("islands"))
    cancel.on_click(on_cancel)
    for w in (tz_in, tx_in, g_in, mp_in, ma_in, it_in):
        w.on_change("value", lambda a, o, n: None)
    left = column(Div(text="<h2 style='margin:4px 0'>tumbler explore</h2>"), row(store_sel),
                  row(quantity, gsel), fmap, store_info)
    right = column(row(tz_in, tx_in, g_in, sense), row(mp_in, ma_in, it_in), row(go, cancel), row(eps_in, flp_in, flg_in, fl_go),
                   status, progress, worker, summary, row(fcells), table, fl_view, fl_table,
                   row(Div(text="export:", width=50), png_btn, json_btn), command)
    doc.add_root(row(left, right, name="explore_root"))
    doc.title = "tumbler explore"
    doc.add_periodic_callback(poll, POLL_MS)
    doc.on_session_destroyed(on_session_destroyed)
    return doc
