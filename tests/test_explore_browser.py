"""tumbler explore in a real browser: headless Debian Chromium driven by Playwright.

One server (``python -m tumbler explore --port 0``, the shipped atlas) and one
page for the whole module; the tests run in file order on it, and a second
tab (its own browser context, so its own session) where a test needs one.
Every test leaves the server idle (:func:`leaves_the_server_idle`: it cancels
what a tab still computes and waits until the killed worker process is gone),
so a failed test does not leave work behind for the next.  Each wait is for a
computation by its id (the status's ``tags``), never a fixed delay nor an
earlier computation's state.  Screenshots of the main views are saved under
``$TUMBLER_TEST_ARTEFACTS`` (default: the pytest temporary folder,
``explore_artefacts``).  Skipped only when Chromium or Playwright is missing
on a developer's machine; under CI (``CI`` set) a missing browser fails.
"""

from __future__ import annotations

import contextlib
import html
import json
import math
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--no-proxy-server"]
#: generous limits (milliseconds): a loaded 2-core machine is slow, a wrong page still fails
LOAD_MS, JOB_MS, FL_MS = 120000, 180000, 600000
TERMINAL = ("done", "error", "cancelled", "refused")


def _need_browser():
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        why = "the browser tests need the python package playwright (pip install '.[test]')"
    else:
        why = None if CHROMIUM else "the browser tests need Chromium (apt-get install -y chromium)"
    if why and os.environ.get("CI"):
        pytest.fail(f"{why}; .ci/run installs it")
    if why:
        pytest.skip(why)


def _cli(*argv):
    """The JSON a ``tumbler`` command prints (this checkout's code)."""
    out = subprocess.run([sys.executable, "-m", "tumbler", *argv], capture_output=True, text=True, check=True,
                         cwd=str(ROOT), env=dict(os.environ, PYTHONPATH=str(ROOT))).stdout
    return json.loads(out)


@pytest.fixture(scope="module")
def artefacts(tmp_path_factory):
    d = Path(os.environ.get("TUMBLER_TEST_ARTEFACTS") or tmp_path_factory.getbasetemp() / "explore_artefacts")
    d.mkdir(parents=True, exist_ok=True)
    return d


@pytest.fixture(scope="module")
def server():
    _need_browser()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "tumbler", "explore", "--port", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT))
    line = proc.stdout.readline()
    m = re.search(r"http://127\.0\.0\.1:\d+/", line)
    if not m:
        proc.kill()
        pytest.fail(f"no address printed: {line!r} {proc.stderr.read()[-2000:]}")
    info = {"proc": proc, "url": m.group(0), "line": line, "pids": set(), "tabs": []}
    yield info
    if proc.poll() is None:
        proc.kill()
        proc.wait(10)


@pytest.fixture(scope="module")
def browser(server):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _open_tab(browser, url):
    """A new tab in its own browser context (its own Bokeh session), loaded."""
    ctx = browser.new_context(viewport={"width": 1300, "height": 1250})
    pg = ctx.new_page()
    pg.console_errors, pg.requests, pg.last_id = [], [], 0
    pg.on("console", lambda m: pg.console_errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.console_errors.append(str(e)))
    pg.on("request", lambda r: pg.requests.append(r.url))
    pg.goto(url)
    pg.wait_for_function("() => window.Bokeh && Bokeh.documents.length && "
                         "Bokeh.documents[0].get_model_by_name('grid_source').data.value.length > 0",
                         timeout=LOAD_MS)
    return pg


@pytest.fixture(scope="module")
def page(browser, server):
    pg = _open_tab(browser, server["url"])
    server["tabs"].append(pg)
    yield pg
    pg.context.close()


@pytest.fixture
def tab2(browser, server, page):
    """A second tab on the same server."""
    pg = _open_tab(browser, server["url"])
    yield pg
    _leave_idle([pg, page])
    pg.context.close()


@pytest.fixture(autouse=True)
def leaves_the_server_idle(server):
    """After each test: cancel what a tab still computes, wait until the server
    runs nothing and nothing waits, and until the killed worker is gone."""
    yield
    if server["proc"].poll() is None and server["tabs"]:
        _leave_idle(server["tabs"])


def _leave_idle(pages):
    killed = []
    for pg in pages:
        if pg.is_closed():
            continue
        tag = _tag(pg)
        if tag.split(":")[0] in ("submitted", "queued", "running"):
            jid = int(tag.split(":")[1])
            from playwright.sync_api import TimeoutError as PlaywrightTimeout

            with contextlib.suppress(PlaywrightTimeout):  # it finished meanwhile: the button is disabled
                pg.get_by_role("button", name="Cancel").click(timeout=10000)
            state, tag = _wait_job(pg, jid, TERMINAL)
            if state == "cancelled" and tag.split(":")[2] != "None":
                killed.append(int(tag.split(":")[2]))
    pg = next(p for p in pages if not p.is_closed())
    pg.wait_for_function("() => { const t = Bokeh.documents[0].get_model_by_name('worker').tags; "
                         "return t.length == 2 && t[0].startsWith('idle:') && t[1] == 'waiting:0'; }",
                         timeout=JOB_MS)
    deadline = time.monotonic() + 30
    while any(os.path.exists(f"/proc/{p}") for p in killed) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(os.path.exists(f"/proc/{p}") for p in killed), f"killed workers {killed} still there"


def _model(page, name, attr):
    return page.evaluate(f"() => {{ const v = Bokeh.documents[0].get_model_by_name({name!r}).{attr}; "
                         "return (v && v.constructor && v.constructor.name.endsWith('Array')) ? Array.from(v) : v; }")


def _data(page, name):
    return page.evaluate(f"() => {{ const d = Bokeh.documents[0].get_model_by_name({name!r}).data; const o = {{}}; "
                         "for (const k of Object.keys(d)) { o[k] = Array.from(d[k], x => "
                         "(x && x.constructor && x.constructor.name.endsWith('Array')) ? Array.from(x) : x); } "
                         "return o; }")


def _set(page, name, value):
    page.evaluate(f"() => {{ Bokeh.documents[0].get_model_by_name({name!r}).value = {json.dumps(value)}; }}")


def _protocol(page, theta_z, theta_x, axis_angle="90", sense="paper", max_period="12", min_area="1e-4",
              iterations="40"):
    for name, v in (("theta_z", theta_z), ("theta_x", theta_x), ("protocol_axis_angle", axis_angle),
                    ("sense", sense), ("max_period", max_period), ("min_area", min_area),
                    ("iterations", iterations)):
        _set(page, name, v)


def _tag(page) -> str:
    t = _model(page, "status", "tags")
    return t[0] if t else ""


def _submit(page, action) -> int:
    """Do ``action`` (a click that asks for a computation) and return the id
    of the computation it started: the first status tag naming a newer id
    than any this page had (so an earlier computation's state never counts)."""
    old = _tag(page).split(":")
    page.last_id = max(page.last_id, int(old[1]) if len(old) > 1 and old[1].isdigit() else 0)
    action()
    page.wait_for_function("(old) => { const t = Bokeh.documents[0].get_model_by_name('status').tags; "
                           "if (!t.length) return false; const p = t[0].split(':'); "
                           "return p.length > 1 && Number(p[1]) > old; }", arg=page.last_id, timeout=LOAD_MS)
    page.last_id = int(_tag(page).split(":")[1])
    return page.last_id


def _click(page, button):
    return lambda: page.get_by_role("button", name=button).click()


def _wait_job(page, jid, states, timeout=JOB_MS):
    """Wait until computation ``jid`` of this page is in one of ``states``;
    ``(state, tag)``.  A finished computation in another state fails at once."""
    states = (states,) if isinstance(states, str) else tuple(states)
    page.wait_for_function("([id, want, term]) => { const t = Bokeh.documents[0].get_model_by_name('status').tags; "
                           "if (!t.length) return false; const p = t[0].split(':'); "
                           "return Number(p[1]) === id && (want.includes(p[0]) || term.includes(p[0])); }",
                           arg=[jid, list(states), list(TERMINAL)], timeout=timeout)
    tag = _tag(page)
    state = tag.split(":")[0]
    assert state in states, f"computation {jid}: {tag} ({_model(page, 'status', 'text')})"
    return state, tag


def _interval(page):
    """When this page's finished computation ran, by the server's clock."""
    t = _model(page, "status", "tags")
    _, start, end = t[1].split(":")
    return (None if start == "None" else float(start)), float(end)


def _worker_pid(page) -> int:
    return int(_model(page, "worker", "tags")[0].split(":")[-1])


def _not_blank(path):
    from PIL import Image

    a = np.asarray(Image.open(path).convert("RGB"), np.int64)
    assert a.shape[0] > 200 and a.shape[1] > 200
    colours = np.unique((a[..., 0] << 16) | (a[..., 1] << 8) | a[..., 2])
    assert a.std() > 20 and len(colours) > 50, f"{path} looks blank"


# ---------------------------------------------------------------- the server's processes in /proc
def _proc_table():
    """pid -> (ppid, cpu seconds) for every process."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    rest = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            out[int(d)] = (int(rest[1]), (int(rest[11]) + int(rest[12])) / tick)
    return out


def _descendants(table, pid):
    kids = {}
    for p, (pp, _) in table.items():
        kids.setdefault(pp, []).append(p)
    out, todo = [], [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


class _Computing:
    """Which of the server's descendant processes (its forkserver, worker,
    spare worker) compute: at each :meth:`sample`, those that used at least
    a third of the time since the previous sample on a CPU."""

    def __init__(self, server_pid):
        self.pid, self.prev, self.samples = server_pid, None, []

    def sample(self):
        now, table = time.monotonic(), _proc_table()
        cpu = {p: table[p][1] for p in _descendants(table, self.pid)}
        if self.prev is not None and now - self.prev[0] >= 0.1:
            dt, before = now - self.prev[0], self.prev[1]
            self.samples.append(sorted(p for p, c in cpu.items() if p in before and c - before[p] >= dt / 3))
        if self.prev is None or now - self.prev[0] >= 0.1:
            self.prev = (now, cpu)

    def wait_quiet(self, quiet=1.0, timeout=120.0):
        """Wait until none of them computes for ``quiet`` seconds (a new spare
        worker has warmed up), then forget the samples."""
        deadline, since = time.monotonic() + timeout, None
        while time.monotonic() < deadline:
            self.sample()
            if self.samples and not self.samples[-1]:
                since = since or time.monotonic()
                if time.monotonic() - since >= quiet:
                    self.samples.clear()
                    return
            elif self.samples:
                since = None
            time.sleep(0.15)
        raise AssertionError(f"the server's processes never went quiet: {self.samples[-10:]}")

    def most_at_once(self):
        return max((len(s) for s in self.samples), default=0)

    def seen(self):
        return set().union(*self.samples) if self.samples else set()


def test_page_loads_without_errors_and_every_asset_is_local(page, server):
    assert page.title() == "tumbler explore"
    assert page.console_errors == []
    assert page.requests and all(u.startswith(server["url"]) for u in page.requests), \
        [u for u in page.requests if not u.startswith(server["url"])]
    assert any("/static/js/bokeh" in u for u in page.requests)  # BokehJS served by this server


def test_map_shows_the_store_values(page, artefacts):
    from tumbler.explore import open_store

    ds = open_store().sel(axis_angle=90)
    d = _data(page, "grid_source")
    tz, tx = np.asarray(d["theta_z"]), np.asarray(d["theta_x"])
    for name in ("coverage_upper", "largest_period", "largest_area_sr"):
        want = np.array([float(ds[name].sel(theta_z=a, theta_x=b)) for a, b in zip(tz, tx)])
        got = np.array([np.nan if v is None else v for v in d[name]], float)
        np.testing.assert_array_equal(got, want, err_msg=name)
    np.testing.assert_array_equal(np.array([np.nan if v is None else v for v in d["value"]], float),
                                  np.asarray(d["coverage_upper"], float))
    assert _data(page, "paper_marks") == {"theta_z": [57, 90], "theta_x": [57, 90]}
    _set(page, "quantity", "largest_period")
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('atlas_map').title.text"
                           ".startsWith('largest cell: period')")
    lp = np.array([np.nan if v is None else v for v in _data(page, "grid_source")["value"]], float)
    i = int(np.flatnonzero((tz == 57) & (tx == 57))[0])
    assert lp[i] == 3 and np.isnan(lp[(np.asarray(d["largest_period"]) <= 0)]).all()
    page.locator(".bk-Figure").first.screenshot(path=str(artefacts / "map_largest_period.png"))
    _set(page, "quantity", "coverage_upper")
    page.screenshot(path=str(artefacts / "page_start.png"))


def test_a_bad_angle_shows_a_message_and_the_page_keeps_working(page):
    _set(page, "theta_x", "fifty")
    page.get_by_role("button", name="Exact cells").click()
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('status').text.includes('theta_x must be')")
    assert "error" in _model(page, "status", "text") and _tag(page) == "invalid"
    _protocol(page, "90", "90", max_period="4")
    jid = _submit(page, _click(page, "Exact cells"))
    _wait_job(page, jid, "done")
    assert _data(page, "cells_table_source")["period"] == [2, 2, 2, 2]
    assert page.console_errors == []


def test_click_57_57_shows_the_cells_of_tumbler_cells(page, artefacts):
    _set(page, "max_period", "12")
    _set(page, "iterations", "40")
    xy = page.evaluate("([x, y]) => { const v = Bokeh.index.all_views().find(v => v.model.name === 'atlas_map');"
                       " const r = v.canvas_view.el.getBoundingClientRect();"
                       " return [r.left + v.frame.x_scale.compute(x), r.top + v.frame.y_scale.compute(y)]; }",
                       [57, 57])
    jid = _submit(page, lambda: page.mouse.click(*xy))
    assert _model(page, "theta_z", "value") == "57" and _model(page, "theta_x", "value") == "57"
    _wait_job(page, jid, "done")
    cli = _cli("cells", "57", "57", "--json")
    table = _data(page, "cells_table_source")
    p3 = [r for p, r in zip(table["period"], table["radius_deg"]) if p == 3]
    assert len(p3) == 6
    cli3 = [c["radius_deg"] for c in cli["cells"] if c["period"] == 3]
    assert p3 == [f"{r:.9g}" for r in cli3]                         # to the printed digits
    assert len(table["period"]) == len(cli["cells"])
    summary = _model(page, "summary", "text")
    assert f"{cli['coverage_upper']:.6f}" in summary and "Protocol(57, 57)" in summary
    assert cli["periodicity"]["verdict"] == "non-periodic" and "certified non-periodic: a period-3 disc" in summary
    exported = json.loads(_data(page, "json_export")["text"][0])     # the JSON export is the CLI's
    exported.pop("predicates"), cli.pop("predicates")
    assert exported == cli
    assert _model(page, "command", "value") == ("tumbler cells 57 57 --max-period 12 --min-area 0.0001 "
                                                 "--iterations 40 --json --plot cells.png")
    assert len(_data(page, "arcs_blue")["x"]) > 100                 # the exceptional set is drawn
    png = _data(page, "png_export")["text"][0]
    assert png.startswith("iVBORw0KGgo")                            # base64 of a PNG
    page.screenshot(path=str(artefacts / "cells_57_57.png"))
    assert page.console_errors == []


@pytest.mark.slow  # 5-60 s of flowing-layer computation
def test_flowing_layer_islands_on_request(page, artefacts):
    # (57, 57) at eps = 0.15 has six elliptic islands of period 3 at this grid (flowing_layer.find_islands)
    _protocol(page, "57", "57")
    _set(page, "eps", "0.15")
    _set(page, "fl_max_period", "3")
    _set(page, "fl_grid", "2000")
    jid = _submit(page, _click(page, "Flowing-layer islands"))
    _wait_job(page, jid, "done", timeout=FL_MS)
    rows = _data(page, "fl_table_source")
    cmd = _model(page, "command", "value")
    assert cmd == ("tumbler islands 57 57 --eps 0.15 --max-period 3 --grid 2000 --interface paper --json "
                   "--plot islands.png")
    cli = _cli(*[a for a in shlex.split(cmd)[1:] if a not in ("--plot", "islands.png")])["islands"]
    assert rows["kind"] == [i["kind"] for i in cli] and rows["period"] == [i["period"] for i in cli]
    assert sum(k == "elliptic" and p == 3 for k, p in zip(rows["kind"], rows["period"])) == 6
    assert rows["area"] == [f"{i['area_sr']:.5g}" + (f" +- {i['area_error_sr']:.2g}" if i["kind"] == "elliptic"
                                                     else "") for i in cli]     # to the printed digits
    assert "data:image/png;base64," in _model(page, "fl_view", "text")
    assert json.loads(_data(page, "json_export")["text"][0])["islands"] == cli
    summary = _model(page, "summary", "text")                       # no cells of another protocol beside them
    assert summary == "" or summary.startswith("<b>Protocol(57, 57)</b>")
    page.screenshot(path=str(artefacts / "islands_57_57.png"), full_page=True)
    assert page.console_errors == []


ACOS = "acos(1/3)"  # theta_z = theta_x = acos(1/3), G = 60, sense right: certified periodic, tiles of area 2 pi


def test_an_algebraic_angle_shows_the_cells_of_tumbler_cells(page, artefacts):
    _protocol(page, ACOS, ACOS, axis_angle="60", sense="right")
    jid = _submit(page, _click(page, "Exact cells"))
    _wait_job(page, jid, "done")
    cli = _cli("cells", ACOS, ACOS, "--axis-angle", "60", "--sense", "right", "--json")
    assert cli["periodic"] and cli["periodic_period"] == 6 and cli["coverage_upper"] == 0.0
    lo = sum(c["area_interval_sr"][0] for c in cli["cells"])
    hi = sum(c["area_interval_sr"][1] for c in cli["cells"])
    assert lo <= 2 * math.pi <= hi                                  # the tiles cover the sphere
    table = _data(page, "cells_table_source")
    assert len(table["period"]) == len(cli["cells"]) == 7
    assert table["period"] == [c["period"] for c in cli["cells"]] == [2, 2, 2, 2, 3, 3, 3]
    assert table["shape"] == [c["shape"] for c in cli["cells"]]
    assert table["area_interval"] == [f"[{c['area_interval_sr'][0]:.9g}, {c['area_interval_sr'][1]:.9g}]"
                                      for c in cli["cells"]]       # to the printed digits
    assert table["rotation_deg"] == [f"{c['rotation_deg']:.9g}" for c in cli["cells"]]
    shown = [[float(x) for x in a.strip("[]").split(",")] for a in table["area_interval"]]
    assert abs(sum((a + b) / 2 for a, b in shown) - 2 * math.pi) < 1e-7
    summary = _model(page, "summary", "text")
    label = "Protocol(acos(1/3), acos(1/3), axis_angle=60, sense='right')"
    assert html.escape(label) in summary and "<span class='ncells'>7</span>" in summary
    fl = _model(page, "fl_view", "text")                            # no islands of another protocol beside them
    assert fl == "" or fl.startswith(f"<b>{html.escape(label)}, eps")
    assert f"<span class='coverage'>{cli['coverage_upper']:.6f}</span>" in summary
    assert (f"certified periodic at level {cli['periodic_period']}: every atom of f^{cli['periodic_period']} "
            "maps onto itself, coverage 0 exactly") in summary
    exported = json.loads(_data(page, "json_export")["text"][0])
    exported.pop("predicates"), cli.pop("predicates")
    assert exported == cli
    cmd = _model(page, "command", "value")
    assert cmd == ("tumbler cells 'acos(1/3)' 'acos(1/3)' --axis-angle 60 --sense right --max-period 12 "
                   "--min-area 0.0001 --iterations 40 --json --plot cells.png")
    argv = [a for a in shlex.split(cmd)[1:] if a not in ("--plot", "cells.png")]
    again = _cli(*argv)                                             # the command line shown reproduces it
    again.pop("predicates")
    assert again == exported
    assert len(_data(page, "arcs_blue")["x"]) > 10
    assert _data(page, "png_export")["text"][0].startswith("iVBORw0KGgo")
    page.screenshot(path=str(artefacts / "cells_acos_1_3_G60.png"))
    assert page.console_errors == []


@pytest.mark.parametrize("bad, words, shot", [("acos(2)", "theta_z: acos(X) needs -1 <= X <= 1", "bad_angle_2"),
                                              ("acos(pi/4)", "'pi' is not in the grammar", "bad_angle_pi")],
                         ids=["acos(2)", "acos(pi|4)"])
def test_a_bad_algebraic_angle_shows_a_message_and_the_page_keeps_working(page, artefacts, bad, words, shot):
    _protocol(page, ACOS, ACOS, axis_angle="60", sense="right", max_period="6")
    jid = _submit(page, _click(page, "Exact cells"))                # a result on the page before
    _wait_job(page, jid, "done")
    _set(page, "theta_z", bad)
    page.get_by_role("button", name="Exact cells").click()
    page.wait_for_function("(w) => Bokeh.documents[0].get_model_by_name('status').text.includes(w)",
                           arg=html.escape(words))
    text = _model(page, "status", "text")
    assert _tag(page) == "invalid" and 'class="error"' in text and "Traceback" not in text and "\n" not in text
    assert len(_data(page, "cells_table_source")["period"]) == 7     # what was shown stays
    page.screenshot(path=str(artefacts / f"{shot}.png"))
    _set(page, "theta_z", ACOS)                                     # and the page still computes
    jid = _submit(page, _click(page, "Exact cells"))
    _wait_job(page, jid, "done")
    assert len(_data(page, "cells_table_source")["period"]) == 7
    assert "certified periodic at level 6" in _model(page, "summary", "text")
    assert page.console_errors == []


def _watch(tabs, computing, until, timeout):
    """Poll the tabs' status tags and the server's processes until
    ``until(tags)``; every observation is kept."""
    seen, deadline = [], time.monotonic() + timeout
    while True:
        computing.sample()
        tags = [_tag(t) for t in tabs]
        seen.append(tags)
        if until(tags):
            return seen
        assert time.monotonic() < deadline, f"timed out; last tags {tags}"
        time.sleep(0.15)


def test_two_tabs_one_computation_at_a_time(page, tab2, server, artefacts):
    computing = _Computing(server["proc"].pid)
    computing.wait_quiet()                                          # the spare worker is warm: nothing runs
    # 1. tab 1 computes, tab 2 asks: queued, shown in tab 2; it runs when tab 1's computation is done
    _protocol(page, "57", "57", max_period="20")                   # seconds, more on a loaded machine
    _protocol(tab2, "90", "90", max_period="4")
    a = _submit(page, _click(page, "Exact cells"))
    _, tag_a = _wait_job(page, a, "running")
    pid_a = int(tag_a.split(":")[2])
    b = _submit(tab2, _click(tab2, "Exact cells"))
    assert b > a
    _wait_job(tab2, b, "queued")
    assert _tag(tab2) == f"queued:{b}:1"
    assert "queued" in _model(tab2, "status", "text")
    assert "waiting: 1 computation(s) of this server" in _model(tab2, "progress", "text")
    tab2.wait_for_function(f"() => Bokeh.documents[0].get_model_by_name('worker').tags[0] == 'running:{a}:{pid_a}'")
    assert f"computation {a} (another tab) runs in worker process {pid_a}, 1 waiting" in _model(tab2, "worker", "text")
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('worker').tags[1] == 'waiting:1'")
    assert f"computation {a} (this tab)" in _model(page, "worker", "text")
    tab2.screenshot(path=str(artefacts / "two_tabs_queued.png"))
    _watch([page, tab2], computing, lambda t: t[1].startswith(f"done:{b}"), JOB_MS / 1000)
    _wait_job(page, a, "done")
    start_a, end_a = _interval(page)
    start_b, end_b = _interval(tab2)
    assert start_a < end_a <= start_b < end_b                       # by the server's clock
    assert _data(tab2, "cells_table_source")["period"] == [2, 2, 2, 2]
    assert len(_data(page, "cells_table_source")["period"]) > 24
    tab2.screenshot(path=str(artefacts / "two_tabs_done.png"))

    # 2. tab 1 computes for minutes, tab 2 asks, tab 1 cancels: tab 2's runs then, in a fresh worker
    _protocol(page, "57", "57", max_period="30", min_area="0")
    c = _submit(page, _click(page, "Exact cells"))
    _, tag_c = _wait_job(page, c, "running")
    pid_c = int(tag_c.split(":")[2])
    d = _submit(tab2, _click(tab2, "Exact cells"))
    _wait_job(tab2, d, "queued")
    t = time.monotonic()
    _watch([page, tab2], computing, lambda tags: time.monotonic() - t > 2, 10)
    assert _tag(page) == f"running:{c}:{pid_c}" and _tag(tab2) == f"queued:{d}:1"
    page.get_by_role("button", name="Cancel").click()
    _wait_job(page, c, "cancelled")
    assert _tag(page) == f"cancelled:{c}:{pid_c}"
    _watch([page, tab2], computing, lambda tags: tags[1].startswith(f"done:{d}"), JOB_MS / 1000)
    assert not os.path.exists(f"/proc/{pid_c}")
    _, end_c = _interval(page)
    start_d, _ = _interval(tab2)
    assert end_c <= start_d
    assert _data(tab2, "cells_table_source")["period"] == [2, 2, 2, 2]
    # never more than one of the server's processes computing, and the monitor did see them compute
    assert computing.most_at_once() <= 1, [s for s in computing.samples if len(s) > 1]
    assert {pid_a, pid_c} & computing.seen(), (pid_a, pid_c, computing.samples)
    assert page.console_errors == [] and tab2.console_errors == []


def test_a_cancelled_computation_leaves_no_work_running(page, server):
    _protocol(page, "57", "57", max_period="30", min_area="0")
    jid = _submit(page, _click(page, "Exact cells"))
    _, tag = _wait_job(page, jid, "running")
    pid = int(tag.split(":")[2])
    assert f"computing (computation {jid}, worker process {pid})" in _model(page, "status", "text")
    assert os.path.exists(f"/proc/{pid}")
    page.get_by_role("button", name="Cancel").click()
    _, tag = _wait_job(page, jid, "cancelled")
    assert tag == f"cancelled:{jid}:{pid}"
    deadline = time.monotonic() + 10
    while os.path.exists(f"/proc/{pid}") and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not os.path.exists(f"/proc/{pid}")
    page.wait_for_function(f"() => !Bokeh.documents[0].get_model_by_name('worker').tags[0].endsWith(':{pid}')")
    server["pids"].add(_worker_pid(page))
    # and the page still works after it
    _protocol(page, "57", "57", max_period="2")
    jid = _submit(page, _click(page, "Exact cells"))
    _wait_job(page, jid, "done")
    assert page.console_errors == []


def test_screenshots_are_not_blank(page, artefacts):
    shots = sorted(artefacts.glob("*.png"))
    assert {p.name for p in shots} >= {"page_start.png", "map_largest_period.png", "cells_57_57.png",
                                       "cells_acos_1_3_G60.png", "bad_angle_2.png", "bad_angle_pi.png",
                                       "two_tabs_queued.png", "two_tabs_done.png"}
    for p in shots:
        _not_blank(p)


def test_ctrl_c_stops_the_server_and_its_worker(server, page):
    server["pids"].add(_worker_pid(page))
    proc = server["proc"]
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err[-2000:]
    assert "tumbler explore: stopped" in out and "Traceback" not in err
    deadline = time.monotonic() + 10
    while any(os.path.exists(f"/proc/{p}") for p in server["pids"]) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(os.path.exists(f"/proc/{p}") for p in server["pids"])
