"""tumbler reproduce: names, output files, summary numbers from the models."""

import json
import math

import pytest

from pwi_geom import Protocol
from tumbler import reproduce as R
from tumbler.cli import build_parser, main
from pwi_geom.cells import find_cells

TINY = R.Settings(quick=True, pwi_seeds=40, pwi_iterations=60, raster=120, max_period=6, exact_arc_iterations=8,
                  min_area=1e-3, fl_seeds=20, fl_iterations=10, video_frames_per_action=2)


def test_resolve_names_groups_and_order():
    assert R.resolve_names(None) == list(R.PANELS)
    assert R.resolve_names(["fig1d", "fig1"]) == ["fig1a", "fig1b", "fig1c", "fig1d"]
    assert R.resolve_names(["FIG5"]) == ["fig5a", "fig5b", "fig5c"]
    assert R.resolve_names(["videos"]) == ["video1", "video2"]
    assert R.resolve_names(["ed1"]) == ["ed1a", "ed1b", "ed1c"]


def test_every_listed_figure_has_a_panel():
    wanted = {"fig1c", "fig1d", "fig2b", "fig2c", "fig2d", "fig3b", "fig3c", "fig4c", "fig4d",
              "fig5a", "fig5b", "fig5c", "fig6a", "fig6b", "fig6c", "fig6d", "ed1c",
              "video1", "video2", "fig1a", "fig1b", "fig2a", "fig3a", "fig4a", "fig4b"}
    assert wanted <= set(R.PANELS)


@pytest.mark.parametrize("bad", ["fig9", "", "fig1e"])
def test_unknown_name_lists_accepted(bad):
    with pytest.raises(ValueError, match="accepted names: .*fig1d"):
        R.resolve_names([bad])


def test_cli_unknown_name_exit_2(tmp_path, capsys):
    assert main(["reproduce", "--figure", "nope", "--out", str(tmp_path / "o")]) == 2
    assert "accepted names" in capsys.readouterr().err


def test_cli_registered():
    args = build_parser().parse_args(["reproduce", "--quick", "-f", "fig1d", "fig2c", "-f", "fig3"])
    assert args.quick and args.figures == ["fig1d", "fig2c", "fig3"]
    assert args.func.__module__ == "tumbler.cli.reproduce"


def test_out_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="out_dir .*not a folder"):
        R.reproduce(["fig2c"], out_dir=f, settings=TINY, progress=False)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    res = R.reproduce(["fig1d", "fig2c", "fig4d", "fig1c", "fig1a"], out_dir=out, settings=TINY,
                      progress=False)
    return out, res


def test_files_and_summary(run):
    out, res = run
    for n in ("fig1d", "fig2c", "fig4d"):
        assert res["panels"][n]["status"] == "done"
        assert (out / f"{n}.png").stat().st_size > 1000
    assert (out / "summary.md").read_text().startswith("# tumbler reproduce")
    js = json.loads((out / "summary.json").read_text())
    assert set(js["panels"]) == {"fig1d", "fig2c", "fig4d", "fig1c", "fig1a"}
    assert not list(out.glob(".*"))  # no temporary files left


def test_every_panel_is_drawn(run):
    out, res = run
    for n in ("fig1c", "fig1a"):
        assert res["panels"][n]["status"] == "done", res["panels"][n]["status"]
        assert (out / f"{n}.png").stat().st_size > 1000


def test_summary_numbers_are_the_models(run):
    out, res = run
    cs = find_cells(Protocol(57, 57), max_period=TINY.max_period, min_area=TINY.min_area)
    nums = res["cells"]["57, 57"]
    assert nums["n_cells"] == len(cs)
    assert sum(o["n_cells"] for o in nums["orbits"]) == len(cs)
    total = sum(c.area_sr for c in cs) / (2 * math.pi)
    lo, hi = nums["cells_area_fraction_interval"]
    assert lo - 1e-12 <= total <= hi + 1e-12
    # orbits in map order: f(A1) lies in A2
    from pwi_geom import forward
    A = nums["orbits"][0]
    assert A["period"] == 3 and A["n_cells"] == 3
    p = Protocol(57, 57)
    seq = [c for c in R.order_orbits(p, cs)][0][1]
    assert seq[1].contains(forward(seq[0].center_float, p))[0]
    claims = {c["figure"]: c for c in res["claims"]}
    assert claims["fig1d"]["verdict"] == "consistent"
    assert claims["fig2c"]["verdict"] == "consistent"
    assert "45" in json.dumps(res["cells"]["45, 45"]["protocol"])


def test_claim_can_fail(tmp_path):
    """The (57, 57) check is computed: a search too shallow to see period 3 fails it."""
    s = R.Settings(quick=True, pwi_seeds=10, pwi_iterations=5, raster=50, max_period=2, exact_arc_iterations=2,
                   min_area=1e-3)
    res = R.reproduce(["fig1d"], out_dir=tmp_path, settings=s, progress=False)
    verdicts = [c["verdict"] for c in res["claims"] if c["figure"] == "fig1d"]
    assert verdicts and all(v != "consistent" for v in verdicts)


def test_sampled_exceptional_set_hits_cuts_not_cells():
    p = Protocol(57, 57)
    blue, red = R.sampled_exceptional_set(p, 50, 30, 100)
    assert blue.any() and red.any()
    cs = find_cells(p, max_period=3, min_area=1e-3)
    import numpy as np
    n = 100
    c = (np.arange(n) + 0.5) / n * 2 - 1
    X, Z = np.meshgrid(c, c)
    Y = -np.sqrt(np.clip(1 - X ** 2 - Z ** 2, 0, None))
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    inside = np.zeros(n * n, bool)
    for cell in cs:
        # pixels well inside the cell (a pixel is 0.02 wide; projection compresses near the rim)
        inside |= pts @ cell.center_float > math.cos(cell.radius_rad * 0.5)
    hits = (blue | red).ravel()
    assert not np.any(hits & inside)  # cut images never enter a periodic cell
