"""tumbler reproduce hardening: output folder and memory checked before computing, strict
JSON, colour keys on the figures, words instead of None, --progress/--no-progress."""

import json
import math
import os
import re

import pytest

from tumbler import reproduce as R
from tumbler.cli import build_parser, main
from tumbler.reproduce import memory

TINY = R.Settings(quick=True, pwi_seeds=30, pwi_iterations=40, raster=100, max_period=4,
                  min_area=1e-3, exact_arc_iterations=4, fl_seeds=60, fl_iterations=40,
                  eps_series=(0.0, 0.1), experiment_iterations=30, video_frames_per_action=1,
                  video_iterations=1, island_grid=800, island_max_period=2,
                  residence_tracers=20, residence_iterations=60, virtual_repeats=4)


@pytest.fixture
def spy(monkeypatch):
    """Record every panel computation (and do none)."""
    calls = []
    for name, panel in R.PANELS.items():
        def make(ctx, out, _n=name):
            calls.append(_n)
            return {"files": [], "numbers": {}, "claims": []}
        monkeypatch.setattr(panel, "make", make)
    return calls


def _not_writable(monkeypatch, folder):
    real = os.access
    target = os.path.abspath(folder)

    def access(path, mode, *a, **kw):
        if os.path.abspath(os.fspath(path)) == target and mode & os.W_OK:
            return False
        return real(path, mode, *a, **kw)

    monkeypatch.setattr(os, "access", access)


def test_unwritable_out_refused_before_computing(tmp_path, monkeypatch, spy, capsys):
    d = tmp_path / "ro"
    d.mkdir()
    _not_writable(monkeypatch, d)
    with pytest.raises(ValueError, match="not writable"):
        R.reproduce(["fig2"], out_dir=d, settings=TINY, progress=False)
    assert main(["reproduce", "--figure", "fig2", "--quick", "--out", str(d), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "not writable" in err[0], err
    assert spy == []  # nothing was computed
    assert not list(d.iterdir())


def test_out_under_missing_folder_or_empty(tmp_path, monkeypatch, spy, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--figure", "fig2c", "--out", "", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["tumbler reproduce: error: --out: empty path"]
    assert main(["reproduce", "--figure", "fig2c", "--out", str(tmp_path / "a" / "b")]) == 2
    assert "--out" in capsys.readouterr().err
    with pytest.raises(ValueError, match="empty path"):
        R.reproduce(["fig2c"], out_dir="", settings=TINY, progress=False)
    assert spy == [] and not list(tmp_path.iterdir())


def test_memory_refused_before_computing(tmp_path, monkeypatch, spy, capsys):
    monkeypatch.setattr(memory, "available_memory", lambda: 10 ** 8)
    with pytest.raises(ValueError, match=r"needs about .* GB .* but 0\.1 GB is available"):
        R.reproduce(["fig2b"], out_dir=tmp_path / "o", settings=TINY, progress=False)
    assert main(["reproduce", "--figure", "fig2b", "--quick", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "GB is available" in err[0], err
    assert spy == [] and not (tmp_path / "o").exists()


def test_memory_estimate_follows_the_settings():
    small = R.estimate_memory(TINY, ["fig2b"])
    big = R.estimate_memory(R.Settings(fl_seeds=10 ** 6), ["fig2b"])
    # one (90, 90) section of 2 x 500 x 1e6 points, kept in float32 and float64
    assert big["kept"] >= 2 * 501 * 10 ** 6 * 12 + 2 * 500 * 10 ** 6 * 24
    assert big["total"] > 100 * small["total"]
    both = R.estimate_memory(TINY, ["fig2b", "fig2d", "fig6a"])
    assert both["kept"] > small["kept"]  # (57, 57) adds a section, fig2d reuses (90, 90)
    assert R.estimate_memory(TINY, ["fig2b", "fig2d"])["kept"] == small["kept"]
    full = R.estimate_memory(R.Settings.for_mode(False), None)
    assert memory.BASE < full["total"] < 8e9  # the full run fits a 16 GB machine
    with pytest.raises(ValueError, match="available"):
        R.check_memory(R.Settings(fl_seeds=10 ** 8), ["fig2b"])
    assert memory.available_memory() > 0


def _strict(text):
    def bad(tok):
        raise ValueError(f"non-strict JSON token {tok}")
    return json.loads(text, parse_constant=bad)


def test_summary_json_is_strict(tmp_path, monkeypatch):
    def make(ctx, out):
        return {"files": [], "numbers": {"nan": math.nan, "inf": math.inf, "ok": 1.5},
                "claims": []}
    monkeypatch.setattr(R.PANELS["fig2c"], "make", make)
    R.reproduce(["fig2c"], out_dir=tmp_path, settings=TINY, progress=False)
    js = _strict((tmp_path / "summary.json").read_text())
    assert js["panels"]["fig2c"]["numbers"] == {"nan": None, "inf": None, "ok": 1.5}


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """fig1c, fig2b, fig2c, fig5b, fig6a of a tiny run, with the texts of each figure."""
    from matplotlib.figure import Figure

    texts = {}
    real = Figure.savefig

    def savefig(self, fname, *a, **kw):
        t = [self.get_suptitle()] + [x.get_text() for x in self.texts]
        for ax in self.axes:
            t += [ax.get_title()] + [x.get_text() for x in ax.texts]
            if ax.get_legend() is not None:
                t += [x.get_text() for x in ax.get_legend().get_texts()]
        texts[len(texts)] = " | ".join(t)
        return real(self, fname, *a, **kw)

    mp = pytest.MonkeyPatch()
    mp.setattr(Figure, "savefig", savefig)
    out = tmp_path_factory.mktemp("drawn")
    try:
        res = R.reproduce(["fig1c", "fig2b", "fig2c", "fig5b", "fig6a"], out_dir=out, settings=TINY,
                          progress=False)
    finally:
        mp.undo()
    names = [n for n, r in res["panels"].items() for _ in r["files"]]
    return out, res, dict(zip(names, texts.values()))


@pytest.mark.parametrize("name", ["fig1c", "fig2b", "fig6a", "fig2c", "fig5b"])
def test_figures_say_what_blue_and_red_are(drawn, name):
    _, res, texts = drawn
    assert res["panels"][name]["status"] == "done"
    t = texts[name]
    assert "blue: " in t and "red: " in t, t
    assert "seeded" in t or "cut" in t


def test_summary_in_words(drawn):
    out, res, _ = drawn
    md = (out / "summary.md").read_text()
    assert "None" not in md and not re.search(r"\bnan\b", md, re.I)
    assert "<= 0.000000" not in md
    # (90, 90): the cells fill the hemisphere
    assert res["cells"]["90, 90"]["coverage_upper_bound"] <= 1e-12
    assert "coverage: no mixing region (all cells)" in md
    series = [c for c in res["claims"] if c["figure"] == "fig5b"][0]["computed"]
    assert "= None" not in series
    van = res["vanishing_eps"]["(90, 90)"]["indicator"]
    for v in van.values():
        words = "did not vanish up to eps = 0.1" if v["vanished_at_eps"] is None else \
            f"vanished at eps = {v['vanished_at_eps']:g}"
        assert words in series
    _strict((out / "summary.json").read_text())


def test_progress_flags():
    p = build_parser()
    assert p.parse_args(["reproduce"]).progress is None  # as every subcommand: on when stderr is a terminal
    assert p.parse_args(["reproduce", "--progress"]).progress is True
    assert p.parse_args(["reproduce", "--no-progress"]).progress is False


@pytest.mark.parametrize("kw, exc, msg", [
    ({"fl_seeds": 0}, ValueError, r"Settings.fl_seeds must be an integer >= 1, got 0"),
    ({"fl_seeds": 2.5}, TypeError, r"Settings.fl_seeds must be an integer"),
    ({"raster": 2}, ValueError, r"Settings.raster must be an integer >= 8"),
    ({"eps": 0.7}, ValueError, r"Settings.eps must be a number in \(0, 0.5\)"),
    ({"eps": float("nan")}, ValueError, r"Settings.eps"),
    ({"radius": 1.5}, ValueError, r"Settings.radius"),
    ({"eps_series": (0.0, 0.6)}, ValueError, r"Settings.eps_series must be a number in \[0, 0.5\)"),
    ({"eps_series": ()}, TypeError, r"Settings.eps_series"),
    ({"min_area": 0}, ValueError, r"Settings.min_area"),
])
def test_settings_checked(kw, exc, msg):
    with pytest.raises(exc, match=msg):
        R.Settings(**kw)


def test_settings_eps_series_as_floats():
    s = R.Settings(eps_series=[0, 0.1])
    assert s.eps_series == (0.0, 0.1) and s.to_dict()["eps_series"] == [0.0, 0.1]


def test_an_output_folder_that_cannot_be_created_is_named_before_computing(capsys):
    from tumbler.cli import main

    # /proc refuses new folders even to root (whose os.access says yes)
    assert main(["reproduce", "--figure", "fig2", "--quick", "--out", "/proc/tumbler-nope", "--no-progress"]) == 2
    err = capsys.readouterr().err
    # the output-path check's probe file (or, past it, the folder's creation) refuses it, naming --out
    assert "--out /proc/tumbler-nope: cannot create" in err and len(err.strip().splitlines()) == 1
