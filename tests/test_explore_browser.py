"""tumbler explore in a real browser: headless Debian Chromium driven by Playwright.

One server (``python -m tumbler explore --port 0``, the shipped atlas) and one
page for the whole module; the tests run in file order on it.  Screenshots of
the main views are saved under ``$TUMBLER_TEST_ARTEFACTS`` (default: the
pytest temporary folder, ``explore_artefacts``).  Skipped only when Chromium
or Playwright is missing on a developer's machine; under CI (``CI`` set) a
missing browser fails.
"""

from __future__ import annotations

import json
import os
import re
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
    info = {"proc": proc, "url": m.group(0), "line": line, "pids": set()}
    yield info
    if proc.poll() is None:
        proc.kill()
        proc.wait(10)


@pytest.fixture(scope="module")
def page(server):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        pg = browser.new_page(viewport={"width": 1300, "height": 1250})
        pg.console_errors, pg.requests = [], []
        pg.on("console", lambda m: pg.console_errors.append(m.text) if m.type == "error" else None)
        pg.on("pageerror", lambda e: pg.console_errors.append(str(e)))
        pg.on("request", lambda r: pg.requests.append(r.url))
        pg.goto(server["url"])
        pg.wait_for_function("() => window.Bokeh && Bokeh.documents.length && "
                             "Bokeh.documents[0].get_model_by_name('grid_source').data.value.length > 0",
                             timeout=90000)
        yield pg
        browser.close()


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


def _wait_status(page, prefix, timeout=90000):
    page.wait_for_function(f"() => {{ const t = Bokeh.documents[0].get_model_by_name('status').tags; "
                           f"return t.length && t[0].startsWith({prefix!r}); }}", timeout=timeout)
    return _model(page, "status", "tags")[0]


def _worker_pid(page) -> int:
    return int(re.search(r"worker process (\d+)", _model(page, "worker", "text")).group(1))


def _not_blank(path):
    from PIL import Image

    a = np.asarray(Image.open(path).convert("RGB"), np.int64)
    assert a.shape[0] > 200 and a.shape[1] > 200
    colours = np.unique((a[..., 0] << 16) | (a[..., 1] << 8) | a[..., 2])
    assert a.std() > 20 and len(colours) > 50, f"{path} looks blank"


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
    assert "error" in _model(page, "status", "text")
    _set(page, "theta_x", "90")
    _set(page, "theta_z", "90")
    _set(page, "max_period", "4")
    page.get_by_role("button", name="Exact cells").click()
    _wait_status(page, "done")
    assert _data(page, "cells_table_source")["period"] == [2, 2, 2, 2]
    assert page.console_errors == []


def test_click_57_57_shows_the_cells_of_tumbler_cells(page, artefacts):
    _set(page, "max_period", "12")
    xy = page.evaluate("([x, y]) => { const v = Bokeh.index.all_views().find(v => v.model.name === 'atlas_map');"
                       " const r = v.canvas_view.el.getBoundingClientRect();"
                       " return [r.left + v.frame.x_scale.compute(x), r.top + v.frame.y_scale.compute(y)]; }",
                       [57, 57])
    page.mouse.click(*xy)
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('theta_z').value === '57' && "
                           "Bokeh.documents[0].get_model_by_name('theta_x').value === '57'")
    _wait_status(page, "done")
    cli = json.loads(subprocess.run([sys.executable, "-m", "tumbler", "cells", "57", "57", "--json"],
                                    capture_output=True, text=True, check=True, cwd=str(ROOT),
                                    env=dict(os.environ, PYTHONPATH=str(ROOT))).stdout)
    table = _data(page, "cells_table_source")
    p3 = [r for p, r in zip(table["period"], table["radius_deg"]) if p == 3]
    assert len(p3) == 6
    cli3 = [c["radius_deg"] for c in cli["cells"] if c["period"] == 3]
    assert p3 == [f"{r:.9g}" for r in cli3]                         # to the printed digits
    assert len(table["period"]) == len(cli["cells"])
    summary = _model(page, "summary", "text")
    assert f"{cli['coverage_upper']:.6f}" in summary and "Protocol(57, 57)" in summary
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


@pytest.mark.slow  # 10-40 s of flowing-layer computation
def test_flowing_layer_islands_on_request(page, artefacts):
    _set(page, "eps", "0.15")
    _set(page, "fl_grid", "2000")
    page.get_by_role("button", name="Flowing-layer islands").click()
    _wait_status(page, "done", timeout=120000)
    rows = _data(page, "fl_table_source")
    assert "elliptic" in rows["kind"] and 3 in rows["period"]
    assert "data:image/png;base64," in _model(page, "fl_view", "text")
    assert _model(page, "command", "value") == ("tumbler islands 57 57 --eps 0.15 --max-period 3 --grid 2000 "
                                                 "--interface paper --json --plot islands.png")
    page.screenshot(path=str(artefacts / "islands_57_57.png"), full_page=True)


def test_a_cancelled_computation_leaves_no_work_running(page, server):
    _set(page, "max_period", "30")
    _set(page, "min_area", "0")
    page.get_by_role("button", name="Exact cells").click()
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('status').text.includes('computing')",
                           timeout=60000)
    pid = int(re.search(r"worker process (\d+)", _model(page, "status", "text")).group(1))
    assert os.path.exists(f"/proc/{pid}")
    page.get_by_role("button", name="Cancel").click()
    tag = _wait_status(page, "cancelled")
    assert tag.endswith(f":{pid}")
    deadline = time.monotonic() + 10
    while os.path.exists(f"/proc/{pid}") and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not os.path.exists(f"/proc/{pid}")
    page.wait_for_function(f"() => !Bokeh.documents[0].get_model_by_name('worker').text.includes('{pid}')")
    server["pids"].add(_worker_pid(page))
    # and the page still works after it
    _set(page, "max_period", "2")
    _set(page, "min_area", "1e-4")
    page.get_by_role("button", name="Exact cells").click()
    _wait_status(page, "done")
    assert page.console_errors == []


def test_screenshots_are_not_blank(page, artefacts):
    shots = sorted(artefacts.glob("*.png"))
    assert {p.name for p in shots} >= {"page_start.png", "map_largest_period.png", "cells_57_57.png"}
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
