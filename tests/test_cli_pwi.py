"""The tumbler CLI for the PWI: JSON contents, figures, readable errors."""

import json
import math
import os
import subprocess
import sys

import pytest

from tumbler.cli import main


def test_help_lists_subcommands(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "cells" in out and "pwi" in out


def test_cells_json(capsys):
    rc = main(["cells", "57", "57", "--max-period", "3", "--min-area", "1e-3", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["protocol"]["theta_z"] == "57"
    cells = d["cells"]
    assert len(cells) == 6
    for c in cells:
        for key in ("period", "orbit", "center", "shape", "radius_deg", "area_sr", "area_interval_sr",
                    "rotation_deg"):
            assert key in c
        lo, hi = c["area_interval_sr"]
        assert lo <= c["area_sr"] <= hi
        assert abs(sum(x * x for x in c["center"]) - 1) < 1e-12
        # disc area from the radius
        r = math.radians(c["radius_deg"])
        assert math.isclose(2 * math.pi * (1 - math.cos(r)), c["area_sr"], rel_tol=1e-9)
    assert 0 < d["coverage_upper"] < 1
    assert math.isclose(d["coverage_upper"], 1 - sum(c["area_sr"] for c in cells) / (2 * math.pi), rel_tol=1e-9)


def test_cells_9090_json(capsys):
    assert main(["cells", "90", "90", "--max-period", "4", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [c["period"] for c in d["cells"]] == [2, 2, 2, 2]
    assert all(c["shape"] == "polygon" and c["radius_deg"] is None for c in d["cells"])
    assert d["coverage_upper"] < 1e-12


def test_plots_written(tmp_path, capsys):
    f1, f2 = tmp_path / "cells.png", tmp_path / "pwi.png"
    assert main(["cells", "57", "57", "--max-period", "3", "--plot", str(f1), "--iterations", "5"]) == 0
    assert main(["pwi", "57", "57", "--iterations", "5", "--plot", str(f2)]) == 0
    assert f1.stat().st_size > 10000 and f2.stat().st_size > 10000
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".tmp-")]


@pytest.mark.parametrize("argv,needle", [
    (["cells", "57", "nan"], "theta_x"),
    (["cells", "57", "57", "--max-period", "0"], "--max-period"),
    (["cells", "57", "57", "--min-area", "-1"], "--min-area"),
    (["cells", "57", "57", "--axis-angle", "190"], "axis_angle"),
    (["cells", "abc", "57"], "theta_z"),
])
def test_errors_are_one_line(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err


def test_console_script_runs():
    r = subprocess.run([sys.executable, "-m", "tumbler.cli", "cells", "57", "inf"], capture_output=True, text=True)
    assert r.returncode == 2 and "theta_x" in r.stderr and "Traceback" not in r.stderr


def test_pwi_points_method(tmp_path, capsys):
    f = tmp_path / "pts.png"
    assert main(["pwi", "45", "45", "--method", "points", "--iterations", "50", "--seeds", "100",
                 "--plot", str(f)]) == 0
    assert f.stat().st_size > 10000


def test_unwritable_plot_fails_before_computing(capsys):
    assert main(["pwi", "57", "57", "--plot", "/nonexistent-dir-for-tumbler/x.png"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_identity_protocol_pictures(tmp_path, capsys):
    for method in ("arcs", "points"):
        f = tmp_path / f"{method}.png"
        assert main(["pwi", "0", "0", "--method", method, "--iterations", "3", "--plot", str(f)]) == 0
        assert f.exists()


def test_coverage_9090_is_exactly_zero(capsys):
    assert main(["coverage", "90", "90", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (d["coverage_upper"], d["sampled_coverage"], d["gap"], d["converged"]) == (0.0, 0.0, 0.0, True)
    assert d["periodic"] and d["iterations"] == 0
    assert main(["coverage", "90", "90"]) == 0
    assert "coverage 0 exactly" in capsys.readouterr().out


def test_coverage_json_small_case(capsys):
    argv = ["coverage", "45", "90", "--tolerance", "0.3", "--max-period-limit", "12", "--pixels", "60",
            "--max-iterations", "300", "--json", "--no-progress"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("coverage_upper", "sampled_coverage", "gap", "converged", "max_period", "min_area", "surface_distance",
              "iterations", "pixels", "stopped_by", "caps"):
        assert k in d
    assert d["gap"] == d["coverage_upper"] - d["sampled_coverage"]
    assert d["caps"] == {"max_period_limit": 12, "min_area_limit": 1e-4, "max_iterations": 300, "pixels": 60,
                         "time_budget": None}
    assert d["converged"] == (d["gap"] <= 0.3)
    assert d["converged"] or d["stopped_by"]


def test_coverage_max_period_limit_below_the_default_start_period(capsys):
    """--max-period-limit below the first round's period (10) starts there, as the atlas does."""
    argv = ["coverage", "45", "90", "--max-period-limit", "4", "--tolerance", "0.3", "--pixels", "30",
            "--max-iterations", "50", "--json", "--no-progress"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["caps"]["max_period_limit"] == 4
    assert d["history"][0]["max_period"] == 4 and d["max_period"] == 4


@pytest.mark.parametrize("argv, needle", [
    (["coverage", "57", "57", "--tolerance", "2"], "--tolerance"),
    (["coverage", "57", "57", "--max-period-limit", "0"], "--max-period-limit"),
    (["coverage", "57", "57", "--max-iterations", "1.5"], "--max-iterations"),
    (["coverage", "57", "57", "--pixels", "1"], "--pixels"),
    (["coverage", "57", "57", "--surface-distance", "2"], "--surface-distance"),
    (["coverage", "57", "57", "--time-budget", "-3"], "--time-budget"),
    (["coverage", "57", "57", "--min-area-limit", "0.5"], "--min-area-limit"),
    (["coverage", "57", "57", "--max-period-limit", "100000"], "--yes"),
])
def test_coverage_errors_are_one_line(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err
