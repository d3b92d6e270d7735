"""tumbler reproduce: FL, eps-series, views, animations and simulated panels (tiny runs)."""

import json
import math

import numpy as np
import pytest

from pwi_geom import Protocol
from tumbler import reproduce as R
from tumbler.reproduce.drawing import hit_image
from tumbler.reproduce.paper import PAPER_EXPERIMENTS
from tumbler.reproduce.sampling import empty_fraction

TINY = R.Settings(quick=True, pwi_seeds=30, pwi_iterations=40, raster=100, max_period=4,
                  min_area=1e-3, exact_arc_iterations=4, fl_seeds=60, fl_iterations=40,
                  eps_series=(0.0, 0.1), experiment_iterations=30, video_frames_per_action=1,
                  video_iterations=1, island_grid=800, island_max_period=2,
                  residence_tracers=20, residence_iterations=60, virtual_repeats=4)



def test_sections_seeded_on_layer_boundary():
    """The sections come from flowing_layer.poincare_section, seeded on the layer
    boundary of the r = 0.9 shell; the drawn points drop the seeds, in float64."""
    import flowing_layer as fl
    s = R.Settings(fl_seeds=50, fl_iterations=3)
    for eps in (0.05, 0.15, 0.2):
        ctx = R.Context(s)
        sec = ctx.poincare(57, 57, eps)
        p = np.asarray(sec.blue[0], float)
        assert p.shape == (50, 3)
        assert np.allclose(np.linalg.norm(p, axis=1), 0.9, atol=1e-6)
        assert np.allclose(-p[:, 1], fl.layer_thickness(p, eps), atol=1e-6)
        blue, red = ctx.section(57, 57, eps)
        assert blue.dtype == np.float64 and blue.shape == (3, 50, 3)
        assert np.array_equal(blue, np.asarray(sec.blue[1:], float))
        assert np.array_equal(red, np.asarray(sec.red[1:], float))
        assert ctx.section(57, 57, eps) is ctx.section(57, 57, eps)  # cached
    with pytest.raises(ValueError, match="eps"):
        R.Context(s).poincare(57, 57, 0.95)


def test_indicator_raster_bounds():
    assert R.indicator_raster(0) == 24
    assert R.indicator_raster(10 ** 9) == 300
    n = 100_000
    r = R.indicator_raster(n)
    assert 5 < n / (r * r * math.pi / 4) < 12


def test_fl_panels(tmp_path):
    names = ["fig2b", "fig2d", "fig5b", "fig6a", "fig6b", "video2"]
    res = R.reproduce(names, out_dir=tmp_path, settings=TINY, progress=False)
    for n in names:
        assert res["panels"][n]["status"] == "done", res["panels"][n]["status"]
        for f in res["panels"][n]["files"]:
            assert (tmp_path / f).stat().st_size > 1000
    assert (tmp_path / "video2.gif").read_bytes()[:3] == b"GIF"
    claims = {c["figure"]: c for c in res["claims"]}
    # the half-iteration swap of (90, 90) is computed from the PWI map
    assert claims["fig2d"]["verdict"] == "consistent"
    van = res["vanishing_eps"]["(90, 90)"]
    assert set(van["indicator"]) == {"A", "B"}
    for v in van["indicator"].values():
        series = dict(v["empty_fraction_by_eps"])
        assert series[0.0] > 0.9  # the sampled PWI picture leaves the quarters tracer-free
    # flowing_layer.continue_islands: the quarters' islands persist
    assert van["branches"] and all(b["vanishes_at"] is None for b in van["branches"])
    assert claims["fig5b"]["verdict"] == "consistent"
    js = json.loads((tmp_path / "summary.json").read_text())
    assert "(90, 90), eps = 0.15" in js["islands"]
    orbits = res["panels"]["fig2b"]["numbers"]["fl_islands"]["elliptic_orbits"]
    assert [o["period"] for o in orbits[:2]] == [2, 2]
    assert claims["fig2b"]["verdict"] == "consistent"
    views = res["panels"]["fig6b"]["numbers"]["points_shown"]
    assert sum(views.values()) > 0


def test_empty_fraction_detects_an_avoided_cell():
    p = Protocol(57, 57)
    from pwi_geom import find_cells
    cells = find_cells(p, max_period=3, min_area=1e-3)
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(20000, 3))
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    pts[:, 1] = -np.abs(pts[:, 1])
    img_all = hit_image(pts, 60)
    keep = ~cells[0].contains(pts)
    img_avoid = hit_image(pts[keep], 60)
    assert empty_fraction(img_all, cells[0]) < 0.2
    assert empty_fraction(img_avoid, cells[0]) > 0.6  # boundary pixels are shared


def test_simulated_panel_labelled(tmp_path):
    res = R.reproduce(["fig1b"], out_dir=tmp_path, settings=TINY, progress=False)
    r = res["panels"]["fig1b"]
    assert r["status"] == "done"
    nums = r["numbers"]
    assert nums["simulated"] is True
    assert sum(nums["iterations_in"].values()) + nums["iterations_outside"] == TINY.experiment_iterations



def test_residence_panel(tmp_path):
    res = R.reproduce(["residence"], out_dir=tmp_path, settings=TINY, progress=False)
    assert res["panels"]["residence"]["status"] == "done"
    st = res["residence"]["studies"]["(57, 57), eps = 0"]
    assert [d["name"] for d in st] == ["A", "B"]
    for d in st:
        lo, hi = d["ci95"]
        assert lo <= d["mean_residence"] <= hi
    keys = {k.split(", eps = ")[0] for k in res["residence"]["virtual_experiments"]}
    assert keys == set(PAPER_EXPERIMENTS)
    assert any("350" in c["paper"] for c in res["claims"])


def test_panel_kinds():
    kinds = {p.kind for p in R.PANELS.values()}
    assert kinds == {"pwi", "fl", "fl_half", "series", "views", "video", "sim", "residence"}
    with pytest.raises(ValueError, match="kind must be one of"):
        R.Panel("x", "x", (57, 57), "nope", lambda ctx, out: {})
