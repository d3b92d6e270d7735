"""Checks made before a command computes: output paths, memory, time, workers."""

import os

import pytest

import diffusion
import flowing_layer
import pwi_geom
from tumbler.cli import main
from diffusion import resources as diffusion_resources
from tumbler.cli import resources


class _Reached(Exception):
    """Raised by a stand-in for the computation: the command got past its checks."""


def _stand_in(monkeypatch, module, name):
    def run(*args, **kw):
        raise _Reached(name)

    monkeypatch.setattr(module, name, run)


def _one_line(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for n in needles:
        assert n in err, err
    assert ".tmp" not in err
    return err


# -- output paths ------------------------------------------------------------------
def test_section_refuses_one_file_for_two_outputs(tmp_path, monkeypatch, capsys):
    _stand_in(monkeypatch, flowing_layer, "poincare_section")
    same = tmp_path / "same.png"
    assert main(["section", "57", "57", "--eps", "0.1", "--plot", str(same), "--npz", str(same)]) == 2
    _one_line(capsys, "--npz")
    assert not same.exists()


@pytest.mark.parametrize("argv", [
    ["section", "57", "57", "--eps", "0.1", "--plot", ""],
    ["section", "57", "57", "--eps", "0.1", "--npz", ""],
    ["cells", "57", "57", "--plot", ""],
    ["pwi", "57", "57", "--plot", ""],
    ["islands", "57", "57", "--eps", "0.1", "--plot", ""],
    ["residence", "57", "57", "--eps", "0", "--plot", ""],
])
def test_empty_output_path_is_an_error(argv, monkeypatch, capsys):
    for mod, name in ((flowing_layer, "poincare_section"), (flowing_layer, "find_islands"),
                      (diffusion, "run_study"), (pwi_geom, "exceptional_set"), (pwi_geom, "CellSearch")):
        _stand_in(monkeypatch, mod, name)
    assert main(argv) == 2
    _one_line(capsys, "--", "empty path")


@pytest.mark.parametrize("plot, needle", [("r.nope", "unknown format"), ("/nonexistent-tumbler-dir/r.png",
                                                                            "does not exist")])
def test_residence_checks_plot_before_computing(plot, needle, monkeypatch, capsys, tmp_path):
    _stand_in(monkeypatch, diffusion, "run_study")
    monkeypatch.chdir(tmp_path)
    assert main(["residence", "57", "57", "--eps", "0", "--json", "--plot", plot, "--workers", "1"]) == 2
    _one_line(capsys, "--plot", needle)


def test_residence_checkpoint_must_be_a_folder(monkeypatch, capsys, tmp_path):
    _stand_in(monkeypatch, diffusion, "run_study")
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["residence", "57", "57", "--eps", "0", "--checkpoint", str(f), "--workers", "1"]) == 2
    _one_line(capsys, "--checkpoint", "not a folder")


def test_track_checks_plot_before_reading(monkeypatch, capsys, tmp_path):
    _stand_in(monkeypatch, diffusion, "read_track")
    f = tmp_path / "t.csv"
    f.write_text("iteration,x,z\n0,1,2\n")
    assert main(["track", str(f), "57", "57", "--eps", "0", "--plot", str(tmp_path / "i.txt")]) == 2
    _one_line(capsys, "--plot", "unknown format")


@pytest.mark.parametrize("argv", [["cells", "57", "57", "--plot", "c.nope"],
                                  ["pwi", "57", "57", "--plot", "p.nope"],
                                  ["islands", "57", "57", "--eps", "0.1", "--plot", "i.nope"],
                                  ["section", "57", "57", "--eps", "0.1", "--npz", "s.png"]])
def test_unknown_formats_refused_first(argv, monkeypatch, capsys, tmp_path):
    for mod, name in ((flowing_layer, "poincare_section"), (flowing_layer, "find_islands"),
                      (pwi_geom, "exceptional_set"), (pwi_geom, "CellSearch")):
        _stand_in(monkeypatch, mod, name)
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    _one_line(capsys, "unknown format")
    assert os.listdir(tmp_path) == []


# -- memory -----------------------------------------------------------------------
def test_available_memory_is_read():
    m = resources.available_memory()
    assert m is None or 1e7 < m < 1e15


@pytest.mark.parametrize("argv, stand_in", [
    (["pwi", "45", "45", "--method", "points", "--iterations", "10000", "--seeds", "4000"],
     (pwi_geom, "exceptional_points")),
    (["section", "57", "57", "--eps", "0.1", "--tracers", "100000", "--iterations", "10000", "--plot", "s.png"],
     (flowing_layer, "poincare_section")),
    (["islands", "57", "57", "--eps", "0.1", "--grid", "10000000"], (flowing_layer, "find_islands")),
    (["residence", "57", "57", "--eps", "0", "--tracers", "1000000000", "--iterations", "1"],
     (diffusion, "run_study")),
])
def test_runs_that_do_not_fit_are_refused_with_the_numbers(argv, stand_in, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(diffusion_resources, "available_memory", lambda: 2 * 10 ** 9)
    _stand_in(monkeypatch, *stand_in)
    if argv[0] == "pwi":
        argv = argv + ["--plot", "p.png"]
    assert main(argv) == 2
    err = _one_line(capsys, "not enough memory", "needs about", "2 GB available")
    est = float(err.split("needs about ")[1].split()[0])
    assert est > 2  # GB or more
    # the same run on a machine with the memory gets past the check
    monkeypatch.setattr(diffusion_resources, "available_memory", lambda: 10 ** 15)
    with pytest.raises(_Reached):
        main(argv + ["--yes"])


def test_pwi_points_estimate_matches_the_measured_peak():
    # measured: 7.1 GB for --iterations 10000 --seeds 4000
    est = resources.BASE_BYTES + resources.PWI_POINTS_BYTES * 10000 * 4000
    assert 6e9 < est < 9e9


# -- time -------------------------------------------------------------------------
def test_absurd_runs_need_yes(monkeypatch, capsys):
    _stand_in(monkeypatch, diffusion, "run_study")
    argv = ["residence", "57", "57", "--eps", "0", "--tracers", "10", "--iterations", "1000000000000",
            "--workers", "1"]
    assert main(argv) == 2
    _one_line(capsys, "--iterations 1000000000000", "days", "--yes")
    with pytest.raises(_Reached):
        main(argv + ["--yes"])
    with pytest.raises(_Reached):  # an ordinary run is not refused
        main(["residence", "57", "57", "--eps", "0", "--tracers", "1000", "--iterations", "500", "--workers", "1"])


def test_absurd_islands_search_needs_yes(monkeypatch, capsys):
    _stand_in(monkeypatch, flowing_layer, "find_islands")
    assert main(["islands", "57", "57", "--eps", "0.1", "--grid", "5000000", "--max-period", "50"]) == 2
    _one_line(capsys, "--grid", "--yes")


# -- workers ----------------------------------------------------------------------
@pytest.mark.parametrize("cmd", [["residence", "57", "57", "--eps", "0"],
                                 ["track", "t.csv", "57", "57", "--eps", "0", "--compare", "3"]])
def test_workers_above_the_cpus_refused(cmd, monkeypatch, capsys):
    _stand_in(monkeypatch, diffusion, "run_study")
    _stand_in(monkeypatch, diffusion, "read_track")
    n = resources.usable_cpus()
    assert main(cmd + ["--workers", str(n + 1)]) == 2
    _one_line(capsys, "--workers", f"use {n} CPU", f"--workers 1 .. {n}")
    assert main(cmd + ["--workers", "0"]) == 2
    _one_line(capsys, "--workers")


def _full_disk(tmp):
    raise OSError(28, "No space left on device", tmp)


def test_a_failed_write_names_the_file_not_its_temporary(monkeypatch, capsys, tmp_path):
    import pwi_geom

    target = str(tmp_path / "s.png")

    def section(*args, **kw):  # the write of the result fails on a full disk
        pwi_geom.atomic_write(target, _full_disk)

    monkeypatch.setattr(flowing_layer, "poincare_section", section)
    assert main(["section", "57", "57", "--eps", "0.1", "--plot", target]) == 2
    err = _one_line(capsys, "No space left on device")
    assert f"cannot write {target}" in err and ".tmp" not in err


def test_atomic_write_errors_name_the_target(tmp_path):
    import pwi_geom

    target = tmp_path / "r.json"
    with pytest.raises(OSError, match=f"cannot write {target}: No space left on device") as info:
        pwi_geom.atomic_write(target, _full_disk)
    assert info.value.errno == 28 and ".tmp" not in str(info.value)
    assert list(tmp_path.iterdir()) == []  # the temporary file is gone, nothing written
