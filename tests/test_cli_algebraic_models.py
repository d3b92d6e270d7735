"""The flowing-layer and diffusion subcommands at algebraic angles (issue 17):
`tumbler section`, `islands`, `residence` and `track` take `acos(1/3)`, print
the protocol as written, and their JSON (the section file's metadata for
`section`) carries the expression as typed and the float in degrees -- the
protocol object of `tumbler cells --json` -- and holds the library's numbers;
bad input is one line and exit code 2."""

import json
import math

import numpy as np
import pytest

import flowing_layer as fl
from diffusion import run_study
from pwi_geom import Protocol, dumps_json, find_cells, forward
from tumbler.cli import main

ALG = ["acos(2/6)", "acos(1/3)", "--axis-angle", "60", "--sense", "right"]  # theta_z typed another way
P = Protocol("acos(1/3)", "acos(1/3)", 60, "right")
DEG = math.degrees(math.acos(1 / 3))
LABEL = "Protocol(acos(2/6), acos(1/3), axis_angle=60, sense='right')"


def _check_protocol_json(d):
    assert d == {"theta_z": "acos(2/6)", "theta_x": "acos(1/3)", "axis_angle": "60", "sense": "right",
                 "theta_z_deg": pytest.approx(DEG, abs=1e-12), "theta_x_deg": pytest.approx(DEG, abs=1e-12),
                 "axis_angle_deg": 60.0}


@pytest.fixture(scope="module")
def cells_protocol():
    """The protocol object of `tumbler cells --json` for the same arguments."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["cells", *ALG, "--max-period", "1", "--json"]) == 0
    d = json.loads(buf.getvalue())["protocol"]
    _check_protocol_json(d)
    return d


def test_section(capsys, tmp_path, cells_protocol):
    f = tmp_path / "s.npz"
    assert main(["section", *ALG, "--eps", "0.1", "--tracers", "5", "--iterations", "3", "--seed", "4",
                 "--npz", str(f), "--no-progress"]) == 0
    assert capsys.readouterr().out.startswith(LABEL + " eps=0.1 ")
    with np.load(f) as z:
        meta = json.loads(str(z["meta"]))
    assert meta["protocol"] == cells_protocol
    s = fl.load_section(f)
    assert s.protocol == P
    ref = fl.poincare_section(P, 0.1, radius=0.9, tracers=5, iterations=3, seed=4, progress=False)
    assert np.array_equal(s.blue, ref.blue.astype(s.blue.dtype)) and np.array_equal(s.red, ref.red.astype(s.red.dtype))


def test_islands(capsys, cells_protocol):
    argv = ["islands", *ALG, "--eps", "0.05", "--max-period", "2", "--grid", "200", "--no-progress"]
    assert main(argv + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["protocol"] == cells_protocol
    ref = fl.find_islands(P, 0.05, max_period=2, grid=200, progress=False)
    assert d["islands"] == json.loads(dumps_json([i.to_dict() for i in ref]))
    assert any(i["kind"] == "elliptic" for i in d["islands"])
    assert main(argv) == 0
    assert capsys.readouterr().out.startswith(f"{LABEL} eps=0.05 interface=paper: {len(ref)} periodic points")


def test_residence(capsys, cells_protocol):
    argv = ["residence", *ALG, "--eps", "0", "--tracers", "20", "--iterations", "20", "--max-period", "3",
            "--seed", "3", "--workers", "1", "--no-progress"]
    assert main(argv + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["protocol"] == cells_protocol
    ref = run_study(Protocol("acos(2/6)", "acos(1/3)", 60, "right"), 0.0, tracers=20, iterations=20,
                    max_period=3, seed=3, workers=1, progress=False)
    assert d == json.loads(dumps_json(ref.to_dict()))
    assert [x["period"] for x in d["islands"]] == [2, 2, 3]
    assert main(argv) == 0
    assert capsys.readouterr().out.startswith(LABEL + "  eps = 0.0 ")


def test_residence_of_a_rational_valued_text_is_the_rational_run(capsys):
    argv = ["--eps", "0", "--tracers", "20", "--iterations", "20", "--max-period", "3", "--seed", "1",
            "--workers", "1", "--json", "--no-progress"]
    out = []
    for tz in ("acos(1/2)", "60"):
        assert main(["residence", tz, "57", *argv]) == 0
        out.append(json.loads(capsys.readouterr().out))
    a, b = (d.pop("protocol") for d in out)
    assert (a["theta_z"], b["theta_z"]) == ("acos(1/2)", "60") and a["theta_z_deg"] == b["theta_z_deg"] == 60.0
    assert out[0] == out[1] and out[0]["islands"]


def test_track(capsys, tmp_path, cells_protocol):
    """A track along the orbit of a period-2 cell centre of the spec example, then
    elsewhere: classified as the library does, the orbit in its two cells in turn."""
    from diffusion import read_track, track_statistics

    c = [x for x in find_cells(P, max_period=3) if x.period == 2][0].center_float
    pos = [c]
    for _ in range(11):
        pos.append(forward(pos[-1], P, 1).reshape(3))
    pos = 0.9 * np.array(pos)
    pos[-3:] = 0.9 * np.array([0.6, -0.48, 0.64])
    f = tmp_path / "t.csv"
    f.write_text("iteration,x,y,z\n" + "\n".join(f"{i},{p[0]:.9f},{p[1]:.9f},{p[2]:.9f}" for i, p in enumerate(pos)))
    argv = ["track", str(f), *ALG, "--eps", "0", "--units", "R", "--max-period", "3"]
    assert main(argv + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["protocol"] == cells_protocol
    period_of = {m: i["period"] for i in d["islands"] for m in i["members"]}
    lab = d["labels"]
    assert all(period_of.get(x) == 2 for x in lab[:9])
    assert len(set(lab[0:9:2])) == 1 and len(set(lab[1:9:2])) == 1 and lab[0] != lab[1]
    stats, labels, _ = track_statistics(read_track(f, units="R"), P, 0.0, max_period=3)
    assert lab == labels.tolist() and d["outside"] == int(stats.outside_time()[0])
    assert main(argv) == 0
    assert LABEL in capsys.readouterr().out


def test_reduced_angle_and_algebraic_axis_like_cells(capsys):
    rest = ["--axis-angle", "acos(1/3)"]
    assert main(["cells", "-acos(1/3)", "57", *rest, "--max-period", "1", "--json"]) == 0
    cells = json.loads(capsys.readouterr().out)["protocol"]
    assert cells["theta_z"] == "180-acos(1/3)" and cells["axis_angle"] == "acos(1/3)"
    assert cells["theta_z_deg"] == pytest.approx(180 - DEG, abs=1e-12) and cells["axis_angle_deg"] == pytest.approx(DEG)
    assert main(["islands", "-acos(1/3)", "57", *rest, "--eps", "0.05", "--max-period", "1", "--grid", "100",
                 "--json", "--no-progress"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["protocol"] == cells
    assert "theta_z -acos(1/3) reduced modulo 180 to 180-acos(1/3)" in out.err
    assert main(["section", "-acos(1/3)", "57", *rest, "--eps", "0.1", "--tracers", "2", "--iterations", "1",
                 "--no-progress"]) == 0
    assert capsys.readouterr().out.startswith("Protocol(180-acos(1/3), 57, axis_angle=acos(1/3)) eps=0.1")


TAILS = {"section": ["--eps", "0.1", "--tracers", "2", "--iterations", "1"],
         "islands": ["--eps", "0.1", "--max-period", "1", "--grid", "100"],
         "residence": ["--eps", "0", "--tracers", "2", "--iterations", "2"],
         "track": ["--eps", "0", "--units", "R"]}


@pytest.mark.parametrize("command", sorted(TAILS))
@pytest.mark.parametrize("angles, word", [
    (["acos(2)", "57"], "theta_z: acos(X) needs -1 <= X <= 1"),
    (["57", "acos(pi/4)"], "theta_x must be degrees or acos/asin/atan"),
    (["acos(1/3", "57"], "theta_z must be degrees or acos/asin/atan"),
    (["57", "57", "--axis-angle", "asin(3/2)"], "axis_angle: asin(X) needs -1 <= X <= 1"),
    (["acos(1/3)", "atan(2)", "--axis-angle", "1/7"], "supports degree <= 192"),
])
def test_bad_angles_one_line_exit_2(capsys, tmp_path, command, angles, word):
    f = tmp_path / "t.csv"
    f.write_text("iteration,x,y,z\n0,0,-0.9,0\n1,0,-0.9,0\n")
    head = [command, str(f)] if command == "track" else [command]
    assert main(head + angles + TAILS[command] + ["--no-progress"]) == 2
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert out.out == "" and len(lines) == 1
    assert lines[0].startswith(f"tumbler {command}: error: ") and word in lines[0]
