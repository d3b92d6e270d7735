"""The catalogue of periodic protocols on the plane theta_z = theta_x: the
half map g = W o M (derivation checked on the float map), the enumeration of
candidates, the exact verdicts, and an independent float reference."""

import json
import math

import numpy as np
import pytest

from pwi_geom import Protocol, action_map, forward, periodicity
from tumbler.cli import main
from tumbler.periodic import decide_candidate, plane_candidates, rotoreflection_cosines


def _bed(n=3000, seed=5):
    q = np.random.default_rng(seed).normal(size=(n, 3))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[:, 1] = -np.abs(q[:, 1])
    return q


@pytest.mark.parametrize("t, G, sense", [("acos(1/3)", 60, "right"), (50, 70, "right"), (50, 70, "paper"),
                                         (33, 123, "paper"), (81, 20, "right")])
def test_half_map_squares_to_f_and_its_rotoreflection_angles(t, G, sense):
    p = Protocol(t, t, G, sense)
    ca, cb, M = rotoreflection_cosines(p)
    q = _bed()
    g = lambda x: action_map(x @ M.T, p, "W")  # noqa: E731
    assert np.abs(g(g(q)) - forward(q, p)).max() < 1e-12
    W = p.actions[1]
    assert np.linalg.det(W.rotation @ M) == pytest.approx(-1) and np.linalg.det(W.flipped @ M) == pytest.approx(-1)
    c = math.cos(p.actions[0].theta)
    cg = math.cos(math.radians(float(G)))
    C = (1 + cg) / 2 if sense == "right" else (1 - cg) / 2
    assert ca == pytest.approx(C * c + 1 - C, abs=1e-12) and cb == pytest.approx(-C * c + 1 - C, abs=1e-12)
    # the test can fail: off the plane g o g is not f
    p2 = Protocol(t, 40, G, sense)
    assert np.abs(action_map(action_map(q @ M.T, p2, "W") @ M.T, p2, "W") - forward(q, p2)).max() > 0.1


def test_candidates_have_the_asked_rotoreflection_angles():
    cands = plane_candidates((2, 3, 4))
    assert len(cands) == 12 and {c.sense for c in cands} == {"right", "paper"}
    for c in cands:
        ca, cb, _ = rotoreflection_cosines(c.protocol())
        assert ca == pytest.approx(math.cos(math.pi * c.alpha), abs=1e-12)
        assert cb == pytest.approx(math.cos(math.pi * c.beta), abs=1e-12)
        assert 0 < c.theta_deg <= 90 and 0 < c.axis_angle_deg < 180
    known = [c for c in cands if (str(c.alpha), str(c.beta), c.sense) == ("1/3", "1/2", "right")]
    assert len(known) == 1 and known[0].protocol() == Protocol("acos(1/3)", "acos(1/3)", 60, "right")


def _returns(p, points, n):
    """Whether each point is back within 1e-9 after n iterations (random points: none lies
    within 1e-9 of a cut, so none is allowed to fail)."""
    back = forward(points, p, n)
    return np.linalg.norm(back - points, axis=1) < 1e-9


@pytest.mark.parametrize("dens", [(2, 3, 4), pytest.param((2, 3, 4, 6), marks=pytest.mark.slow)])
def test_catalogue_verdicts_and_float_reference(dens):
    """Denominators 2, 3, 4 (and 6, slow; one sense: the other is conjugate, checked
    below): exactly (90, 90, 90) and (acos(1/3), acos(1/3), 60) are periodic, the
    others certified non-periodic; float iteration of random points confirms both sides."""
    q = _bed()
    periodic, nonperiodic = [], []
    for c in plane_candidates(dens, ("right",)):
        r = decide_candidate(c, max_period=12)
        (periodic if r["verdict"] == "periodic" else nonperiodic).append((c, r))
        assert r["verdict"] in ("periodic", "non-periodic")
    assert sorted((str(c.alpha), str(c.beta)) for c, _ in periodic) == [("1/3", "1/2"), ("1/3", "1/3")]
    for c, r in periodic:
        p, N = c.protocol(), r["pointwise_period"]
        assert _returns(p, q, N).all()  # every point back after the pointwise period
        for d in range(1, N):  # and N is the least: some point is not back earlier
            if N % d == 0:
                assert not _returns(p, q, d).all()
        # the share of points back after each tile period equals the tiles' area share
        for per in {t["period"] for t in r["tiles"]}:
            share = sum(t["area_sr"] for t in r["tiles"] if per % t["period"] == 0) / (2 * math.pi)
            assert np.mean(_returns(p, q, per)) == pytest.approx(share, abs=0.03)
    for c, r in nonperiodic:
        p = c.protocol()
        w = r["witness"]
        # the witness disc's points (not its centre) do not return within 120 periods
        centre = np.asarray(w["center"])
        a = np.cross(centre, [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        x = math.cos(math.radians(w["radius_deg"] / 2)) * centre + math.sin(math.radians(w["radius_deg"] / 2)) * a
        y = x[None, :]
        for k in range(1, 121):
            y = forward(y, p, w["period"])
            assert np.linalg.norm(y[0] - x) > 1e-9
        # and not every random point is back after 60 iterations
        assert not _returns(p, q[:500], 60).all()


def test_paper_sense_is_the_conjugate_of_right_at_180_minus_G():
    c = [c for c in plane_candidates((2, 3), ("paper",)) if str(c.beta) == "1/2"][0]
    assert c.axis_angle_deg == pytest.approx(120)
    v = periodicity(c.protocol(), 12)
    assert v.verdict == "periodic" and v.level == 6 and v.pointwise_period == 6 and len(v.tiles) == 7


def test_cli_periodic_json_and_errors(capsys):
    assert main(["periodic", "--denominators", "2,3", "--sense", "right", "--json", "--no-progress"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["counts"] == {"periodic": 2}
    row = [r for r in d["candidates"] if r["beta"] == "1/2"][0]
    assert row["theta_z"] == "acos(1/3)" and row["periodic_period"] == 6 and row["pointwise_period"] == 6
    assert math.fsum(t["area_sr"] for t in row["tiles"]) == pytest.approx(2 * math.pi, abs=1e-12)
    assert main(["periodic", "--denominators", "2,3", "--alpha", "1/3", "--sense", "right", "--json",
                 "--no-progress"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["alphas"] == ["1/3"] and {r["alpha"] for r in d["candidates"]} == {"1/3"}
    for args, word in [(["--denominators", "1"], "--denominators must be an integer in [2, 60]"),
                       (["--alpha", "1"], "--alpha must be fractions in (0, 1)"), (["--alpha", ","], "--alpha must hold at least one"),
                       (["--alpha", "a"], "--alpha must be fractions in (0, 1)"),
                       (["--denominators", ""], "--denominators must be integers"),
                       (["--max-period", "0"], "--max-period must be an integer in [1, 200]"),
                       (["--denominators", ",".join(map(str, range(2, 61)))], "pass --yes")]:
        assert main(["periodic", *args]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and word in err[0], err


@pytest.mark.parametrize("alpha, beta, theta, G", [("1/5", "3/5", "acos(sqrt(5)/3)", 60.0),
                                                     ("1/5", "1/2", None, 78.98979)])
def test_periodic_protocols_of_denominator_five(alpha, beta, theta, G):
    """alpha = pi/5 with beta = 3 pi/5 ((acos(sqrt(5)/3), acos(sqrt(5)/3), G = 60)) or
    beta = pi/2 (t = 47.21, G = 78.99), sense right: certified periodic at level 30
    (past a limit of 24), with 31 tiles: 5 hexagons of period 5, 20 triangles of
    period 10, 6 pentagons of period 15; pointwise period 30.  Float iteration of
    random points agrees."""
    c = [c for c in plane_candidates((2, 5, 10), ("right",)) if (str(c.alpha), str(c.beta)) == (alpha, beta)][0]
    if theta is not None:
        assert c.theta == theta
    assert c.axis_angle_deg == pytest.approx(G, abs=1e-4)
    p = c.protocol()
    assert periodicity(p, 24).verdict == "undecided"
    v = periodicity(p, 40)
    assert (v.verdict, v.level, v.pointwise_period, len(v.tiles)) == ("periodic", 30, 30, 31)
    tiles = v.to_dict(tiles=True)["tiles"]
    kinds = sorted({(t["period"], t["shape"], sum(u["period"] == t["period"] for u in tiles)) for t in tiles})
    assert kinds == [(5, "6-gon", 5), (10, "3-gon", 20), (15, "5-gon", 6)]
    assert math.fsum(t["area_sr"] for t in tiles) == pytest.approx(2 * math.pi, abs=1e-12)
    q = _bed()
    assert _returns(p, q, 30).all()
    for d in (1, 2, 3, 5, 6, 10, 15):
        assert not _returns(p, q, d).all()
    for per in (5, 10, 15):
        share = sum(t["area_sr"] for t in tiles if per % t["period"] == 0) / (2 * math.pi)
        assert np.mean(_returns(p, q, per)) == pytest.approx(share, abs=0.03)


def _record_periodic():
    import pathlib

    out, seen = [], set()
    for name in ("periodic_catalogue.json", "periodic_catalogue_alpha.json"):
        rec = json.loads((pathlib.Path(__file__).parent.parent / "docs" / name).read_text())
        for r in rec["candidates"]:
            if r["verdict"] == "periodic" and (r["alpha"], r["beta"]) not in seen:
                seen.add((r["alpha"], r["beta"]))
                out.append(r)
    return out


@pytest.mark.parametrize("row", [pytest.param(r, id=f"{r['alpha']}-{r['beta']}",
                                              marks=[pytest.mark.slow] if r["field_degree"] > 8 else [])
                                 for r in _record_periodic()])
def test_recorded_periodic_protocols_return_by_float_iteration(row):
    """Every periodic protocol of the recorded catalogues (docs/periodic_catalogue.json and
    docs/periodic_catalogue_alpha.json, the smaller angle pi/3 or pi/5 at denominators 15 to 24):
    float iteration returns every random point after the recorded pointwise period,
    not all after a proper divisor, and the tiles' recorded areas add up to 2 pi."""
    p = Protocol(row["theta_z"], row["theta_x"], row["axis_angle"], row["sense"])
    N = row["pointwise_period"]
    q = _bed()
    assert _returns(p, q, N).all()
    assert not any(_returns(p, q, d).all() for d in range(1, N) if N % d == 0)
    assert math.fsum(t["area_sr"] for t in row["tiles"]) == pytest.approx(2 * math.pi, abs=1e-9)


def test_catalogue_file_resumes_and_workers_do_not_change_verdicts(tmp_path, monkeypatch):
    """``periodic_catalogue(out=...)``: the file holds the catalogue returned; two worker
    processes give the same verdicts as one; a rerun keeps the decided rows and decides
    only the missing and the refused ("not expressible") ones; other settings are refused."""
    import tumbler.periodic as tp

    out = tmp_path / "cat.json"
    one = tp.periodic_catalogue((2, 3, 4), ("right",), 12)
    two = tp.periodic_catalogue((2, 3, 4), ("right",), 12, workers=2, out=out)
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in one["candidates"]]
    assert [{k: v for k, v in r.items() if k != "seconds"} for r in two["candidates"]] == strip
    assert json.loads(out.read_text())["candidates"] == json.loads(json.dumps(two["candidates"]))
    assert two["done"] == two["n_candidates"] == len(plane_candidates((2, 3, 4), ("right",)))
    rec = json.loads(out.read_text())
    gone, refused = rec["candidates"][0], rec["candidates"][1]
    rec["candidates"] = [dict(refused, verdict="not expressible")] + rec["candidates"][2:]
    out.write_text(json.dumps(rec))
    asked = []
    real = tp.decide_candidate
    monkeypatch.setattr(tp, "decide_candidate", lambda c, *a: asked.append((str(c.alpha), str(c.beta))) or real(c, *a))
    again = tp.periodic_catalogue((2, 3, 4), ("right",), 12, out=out)
    assert sorted(asked) == sorted([(gone["alpha"], gone["beta"]), (refused["alpha"], refused["beta"])])
    assert [{k: v for k, v in r.items() if k != "seconds"} for r in again["candidates"]] == strip
    with pytest.raises(ValueError, match="out: .* other settings"):
        tp.periodic_catalogue((2, 3, 4), ("right",), 13, out=out)
    out.write_text("{")
    with pytest.raises(ValueError, match="not a catalogue"):
        tp.periodic_catalogue((2, 3, 4), ("right",), 12, out=out)


def test_candidates_of_given_smaller_angles():
    """``alphas``: only the candidates whose smaller angle is one of them, from any
    denominator (1/5 with the denominators 2, 3: the pairs (1/5, 1/3), (1/5, 1/2), (1/5, 2/3)
    and (1/5, 1/5)); the CLI's --alpha, its errors."""
    c = plane_candidates((2, 3), ("right",), alphas=["1/5"])
    assert sorted(str(x.beta) for x in c) == ["1/2", "1/3", "1/5", "2/3"]
    assert {str(x.alpha) for x in c} == {"1/5"}
    full = {(str(x.alpha), str(x.beta)) for x in plane_candidates((2, 3, 5), ("right",))}
    assert {(str(x.alpha), str(x.beta)) for x in c} <= full
    for bad in (["0"], ["1"], ["x"], [0.2], []):
        with pytest.raises(ValueError, match="alphas"):
            plane_candidates((2, 3), ("right",), alphas=bad)


def test_cli_periodic_out_resumes_and_names_the_option(tmp_path, capsys):
    """``--out``: the file is the printed catalogue; a rerun resumes from it; a file of
    other settings or not a catalogue is refused naming --out."""
    out = tmp_path / "c.json"
    args = ["periodic", "--denominators", "2,3", "--sense", "right", "--no-progress", "--workers", "1"]
    assert main([*args, "--json", "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert json.loads(out.read_text()) == printed and printed["done"] == 2
    assert main([*args, "--json", "--out", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["candidates"] == printed["candidates"]  # resumed: same rows
    assert main([*args, "--max-period", "7", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--out: " in err and "other settings" in err
    out.write_text("[1, 2]")
    assert main([*args, "--out", str(out)]) == 2
    assert "--out: " in capsys.readouterr().err and out.read_text() == "[1, 2]"
