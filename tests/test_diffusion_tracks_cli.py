"""diffusion: experimental tracks (CSV validation, classification), CLI, plots, doctests."""

import doctest
import importlib
import io
import json
import warnings

import numpy as np
import pytest

from pwi_geom import Protocol
from tumbler.cli import main

from diffusion import SequentialExecutor, virtual_experiment
from diffusion.tracks import comparison_table, read_track, track_statistics

P = Protocol(57, 57)


def _write(tmp_path, text, name="t.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


def _cell_track(n=30, radius=0.9):
    """A deterministic track through the A cells (mm, bottom view) then outside."""
    import pwi_geom
    from pwi_geom.cells import find_cells

    c = [x for x in find_cells(P, max_period=3) if x.orbit == 0][0].center_float
    pts = pwi_geom.forward(c, P, 0)
    out = [pts[0]]
    for _ in range(n - 1):
        out.append(pwi_geom.forward(out[-1], P, 1)[0])
    out = np.array(out)
    out[-5:] = np.array([0.0, -0.3, 1.0]) / np.hypot(0.3, 1.0)  # outside A and B
    return radius * out


def test_read_track_bottom_view_and_3d(tmp_path):
    pos = _cell_track()
    rows = "\n".join(f"{i},{70 * p[0]:.6f},{70 * p[2]:.6f}" for i, p in enumerate(pos))
    tr = read_track(_write(tmp_path, "iteration,x,z\n" + rows + "\n"))
    assert tr.view == "bottom" and tr.n_iter == len(pos) - 1
    assert np.allclose(tr.positions, pos, atol=1e-6)
    rows3 = "\n".join(f"{i},{p[0]},{p[1]},{p[2]},extra" for i, p in enumerate(pos))
    tr3 = read_track(_write(tmp_path, "Iteration, X, Y, Z, note\n" + rows3, "b.csv"), units="R")
    assert tr3.view == "3d" and np.allclose(tr3.positions, pos)
    stats, labels, rs = track_statistics(tr3, P, 0.0)
    assert np.all(rs.set_labels(labels[:-5]) == 0) and np.all(labels[-5:] == -1)
    assert stats.time_in[0].tolist() == [len(pos) - 6, 0]
    assert stats.visits[0].tolist() == [1, 0]
    assert stats.outside_time()[0] == 5


@pytest.mark.parametrize("text, msg", [
    ("", "empty"),
    ("iteration,x,z\n", "no data rows"),
    ("x,z\n1,2\n", "missing column 'iteration'"),
    ("iteration,x,y\n0,1,2\n", "missing position columns"),
    ("iteration,x,z\n0,1,nan\n", "NaN"),
    ("iteration,x,z\n0,1,abc\n", "not a number"),
    ("iteration,x,z\n0,1,1\n2,1,1\n", "consecutive"),
    ("iteration,x,z\n1,1,1\n1,1,1\n", "increase"),
    ("iteration,x,z\n0.5,1,1\n", "integer"),
    ("iteration,x,z\n0,80,0\n", "outside the tumbler"),
    ("iteration,x,z\n0,66,0\n", "exceeds the tracer shell"),
    ("iteration,x,y,z\n0,0,10,0\n", "outside the bed"),
    ("iteration,x,y,z\n0,0,-60,60\n", "outside the bed"),
    ("iteration,x,z\n0,1\n", "expected 3 fields"),
])
def test_malformed_tracks(tmp_path, text, msg):
    with pytest.raises(ValueError, match=msg):
        read_track(_write(tmp_path, text))


def test_beyond_shell_rim_is_explicit_and_counted():
    text = "iteration,x,z\n0,66,0\n1,0,10\n"
    with pytest.raises(ValueError, match="beyond_shell"):
        read_track(io.StringIO(text))
    tr = read_track(io.StringIO(text), beyond_shell="rim")
    assert tr.n_on_rim == 1 and tr.positions[0].tolist() == [66 / 70, 0.0, 0.0]
    assert tr.positions[1, 1] < 0
    with pytest.raises(ValueError, match="beyond_shell"):
        read_track(io.StringIO(text), beyond_shell="clip")


def test_read_track_parameters():
    with pytest.raises(ValueError, match="units"):
        read_track(io.StringIO("iteration,x,z\n0,0,0\n"), units="cm")
    with pytest.raises(ValueError, match="radius_mm"):
        read_track(io.StringIO("iteration,x,z\n0,0,0\n"), radius_mm=-1)
    with pytest.raises(FileNotFoundError):
        read_track("/nonexistent/track.csv")


def test_comparison_table():
    pos = _cell_track(41)
    tr = read_track(io.StringIO("iteration,x,y,z\n" + "\n".join(
        f"{i},{p[0]},{p[1]},{p[2]}" for i, p in enumerate(pos))), units="R")
    stats, labels, rs = track_statistics(tr, P, 0.0)
    ve = virtual_experiment(P, 0.0, rs, n_repeats=30, iterations=tr.n_iter, start=pos[0], seed=0,
                            executor=SequentialExecutor(), progress=False)
    rows = comparison_table(stats, ve)
    q = {r["quantity"]: r for r in rows}
    assert q["iterations in A"]["experiment"] == 35
    assert q["iterations outside"]["experiment"] == 5
    assert 0 <= q["iterations in A"]["model_median"] <= 40


def test_cli_residence_json(capsys, tmp_path):
    rc = main(["residence", "57", "57", "--eps", "0", "--tracers", "40", "--iterations", "60",
               "--seed", "3", "--workers", "1", "--json", "--plot", str(tmp_path / "r.png"),
               "--checkpoint", str(tmp_path / "ck")])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["protocol"] == P.to_dict() and out["eps"] == 0.0 and out["seed"] == 3
    assert out["diameter"] == pytest.approx(1.89 / 70)
    assert len(out["islands"]) == 2
    for isl in out["islands"]:
        for k in ("period", "orbit", "size_R", "mean_residence", "ci95", "n_sojourns"):
            assert k in isl
        assert isl["period"] == 3 and len(isl["ci95"]) == 2
    assert (tmp_path / "r.png").stat().st_size > 1000
    # the same command resumes from the checkpoint and prints the same numbers
    main(["residence", "57", "57", "--eps", "0", "--tracers", "40", "--iterations", "60",
          "--seed", "3", "--workers", "1", "--json", "--checkpoint", str(tmp_path / "ck")])
    assert json.loads(capsys.readouterr().out) == out


@pytest.mark.parametrize("argv, msg", [
    (["residence", "57", "57", "--eps", "-1"], "eps"),
    (["residence", "57", "57", "--eps", "0", "--tracers", "0"], "--tracers"),
    (["residence", "57", "57", "--eps", "0", "--diameter", "1"], "diameter"),
    (["residence", "nan", "57", "--eps", "0"], "theta_z"),
    (["track", "/nonexistent.csv", "57", "57", "--eps", "0"], "nonexistent"),
])
def test_cli_errors(capsys, argv, msg):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and len(err.strip().splitlines()) == 1


def test_cli_track(capsys, tmp_path):
    pos = _cell_track()
    f = _write(tmp_path, "iteration,x,z\n" + "\n".join(
        f"{i},{70 * p[0]:.6f},{70 * p[2]:.6f}" for i, p in enumerate(pos)))
    with warnings.catch_warnings():  # the command uses the names of 0.2, not the deprecated Track.iterations
        warnings.filterwarnings("error", message=r"Track[.(]", category=DeprecationWarning)
        assert main(["track", str(f), "57", "57", "--eps", "0", "--json", "--plot", str(tmp_path / "i.png"),
                     "--compare", "10", "--workers", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["iterations"] == len(pos) - 1 and out["first_iteration"] == 0
    assert out["islands"][0]["time_in"] == len(pos) - 6 and out["outside"] == 5
    assert len(out["comparison"]) == 5
    assert (tmp_path / "i.png").exists()
    assert main(["track", str(f), "57", "57", "--eps", "0"]) == 0
    assert "outside: 5 iterations" in capsys.readouterr().out


@pytest.mark.parametrize("mod", ["diffusion", "diffusion.langevin", "diffusion.membership",
                                 "diffusion.sojourns", "diffusion.study", "diffusion.tracks",
                                 "diffusion.executor", "diffusion.checkpoint", "diffusion.plotting"])
def test_doctests(mod):
    import matplotlib

    matplotlib.use("Agg")
    r = doctest.testmod(importlib.import_module(mod), optionflags=doctest.ELLIPSIS)
    assert r.failed == 0 and r.attempted > 0


def test_public_api():
    import diffusion

    for name in diffusion.__all__:
        obj = getattr(diffusion, name)
        if callable(obj):
            assert obj.__doc__, name


def test_track_errors_name_the_physical_line_and_catch_units(tmp_path):
    from diffusion import read_track

    f = tmp_path / "b.csv"
    f.write_text("iteration,x,y,z\n\n0,10,-50,5\n\n1,nan,-48,6\n")
    with pytest.raises(ValueError, match="line 5: x is NaN"):
        read_track(f)
    g = tmp_path / "r.csv"
    g.write_text("iteration,x,z\n0,0.3,0.2\n1,-0.4,0.1\n")
    with pytest.raises(ValueError, match="units of R"):
        read_track(g)  # default units mm: a track in units of R is refused, not misread
    assert read_track(g, units="R").positions.shape == (2, 3)


def test_cli_small_input_errors(tmp_path, capsys):
    from tumbler.cli import build_parser, main

    assert main(["residence", "57", "57", "--eps", "0", "--iterations", "0"]) == 2
    assert "--iterations must be an integer in [1," in capsys.readouterr().err
    assert main(["track", str(tmp_path / "missing.csv"), "57", "57", "--eps", "0"]) == 2
    err = capsys.readouterr().err
    assert "FILE: no track file" in err and len(err.strip().splitlines()) == 1
    sub = build_parser()._subparsers._group_actions[0].choices
    assert "95%%" not in sub["residence"].format_help() and "95%" in sub["residence"].format_help()
    assert all(a.help for a in sub["track"]._actions)  # every option of track is explained
