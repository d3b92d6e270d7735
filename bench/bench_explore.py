"""tumbler explore: the time from a click to the cells (printed figures, not timed tests).

1. Server side: a warm worker of :class:`tumbler.explore.Runner` gets the
   cells computation of a protocol the way a click sends it (the page's
   defaults: period 12, area 1e-4 sr, 40 iterations of the arcs); the time
   until the cells are there (the page draws them then) and until the whole
   view is done (exceptional set, closed forms, PNG), per protocol of a
   seeded sample of the 3-degree G = 90 grid and for (57, 57).
2. With ``--browser`` (needs Chromium and Playwright): a real click on the
   map of ``tumbler explore`` in headless Chromium, until the table shows the
   cells.

Output lines ``RESULT <name> <value> <unit>``.  Run:
``python bench/bench_explore.py [--quick] [--browser]``.  Target: about a second.
"""

import argparse
import random
import statistics
import time


def _wait(cond, timeout=600.0):
    t = time.monotonic()
    while time.monotonic() - t < timeout and not cond():
        time.sleep(0.005)


def server_side(points):
    from tumbler.explore import Runner, cells_request

    runner = Runner(warm=True)
    try:
        warm = runner.submit("bench", "cells", cells_request("90", "90", "90", "paper", "2", "1e-4", "1"))
        _wait(lambda: warm.finished)
        cells, done = [], []
        for tz, tx in points:
            t = time.monotonic()
            job = runner.submit("bench", "cells", cells_request(str(tz), str(tx), "90", "paper", "12", "1e-4", "40"))
            _wait(lambda: "cells" in job.partial or job.finished)
            cells.append(time.monotonic() - t)
            _wait(lambda: job.finished)
            done.append(time.monotonic() - t)
        return cells, done
    finally:
        runner.shutdown()


#: the id of the page's latest computation, from the status tags (``state:ID...``; 0 before any)
_LAST_ID = ("() => { const t = Bokeh.documents[0].get_model_by_name('status').tags; "
            "const p = t.length ? t[0].split(':') : []; return p.length > 1 ? Number(p[1]) : 0; }")


def browser_click():
    import os
    import re
    import subprocess
    import sys

    from playwright.sync_api import sync_playwright

    proc = subprocess.Popen([sys.executable, "-m", "tumbler", "explore", "--port", "0"], stdout=subprocess.PIPE,
                            text=True)
    try:
        url = re.search(r"http://\S+/", proc.stdout.readline()).group(0)
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=os.environ.get("CHROMIUM", "/usr/bin/chromium"),
                                  args=["--no-sandbox", "--headless", "--disable-gpu", "--no-proxy-server"])
            page = b.new_page(viewport={"width": 1300, "height": 1100})
            page.goto(url)
            page.wait_for_function("() => window.Bokeh && Bokeh.documents.length && "
                                   "Bokeh.documents[0].get_model_by_name('grid_source').data.value.length > 0",
                                   timeout=120000)
            time.sleep(15)  # let the worker warm up, as a user reading the map would
            out = []
            for tz, tx in ((57, 57), (45, 60), (57, 57)):
                xy = page.evaluate("([x, y]) => { const v = Bokeh.index.all_views().find(v => v.model.name === "
                                   "'atlas_map'); const r = v.canvas_view.el.getBoundingClientRect(); return "
                                   "[r.left + v.frame.x_scale.compute(x), r.top + v.frame.y_scale.compute(y)]; }",
                                   [tz, tx])
                old = page.evaluate(_LAST_ID)
                t = time.monotonic()
                page.mouse.click(*xy)
                # this click's computation (a newer id in the status tags): an earlier summary never counts
                page.wait_for_function(f"(old) => ({_LAST_ID})() > old", arg=old, timeout=120000)
                page.wait_for_function(f"() => Bokeh.documents[0].get_model_by_name('summary').text.includes("
                                       f"'Protocol({tz}, {tx})')", timeout=120000)
                out.append(time.monotonic() - t)
                page.wait_for_function(f"(old) => ({_LAST_ID})() > old && Bokeh.documents[0]"
                                       ".get_model_by_name('status').tags[0].startsWith('done:')", arg=old,
                                       timeout=120000)
            b.close()
        return out
    finally:
        proc.terminate()
        proc.wait(30)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--browser", action="store_true", help="also a real click in headless Chromium")
    a = ap.parse_args()
    rng = random.Random(0)
    n = 4 if a.quick else 12
    pts = [(57, 57)] + [(3 * rng.randint(1, 29), 3 * rng.randint(1, 29)) for _ in range(n)]
    cells, done = server_side(pts)
    print(f"RESULT explore_click_to_cells_57_57 {cells[0]:.3f} s")
    print(f"RESULT explore_click_to_cells_median {statistics.median(cells):.3f} s")
    print(f"RESULT explore_click_to_cells_max {max(cells):.3f} s")
    print(f"RESULT explore_click_to_view_done_median {statistics.median(done):.3f} s")
    if a.browser:
        t = browser_click()
        print(f"RESULT explore_browser_click_to_cells_median {statistics.median(t):.3f} s")


if __name__ == "__main__":
    main()
