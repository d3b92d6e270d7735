"""tumbler explore without a browser: the shipped atlas, the page's inputs, the
worker runner, the command line."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest

from tumbler.explore import cells_command, cells_request, islands_request, open_store, protocol_from_text
from tumbler.explore.make_default_atlas import DEFAULT_PARAMS


def test_shipped_atlas_holds_the_paper_protocols():
    ds = open_store()
    assert ds.attrs["max_period"] == DEFAULT_PARAMS["max_period"] == 12
    assert ds.sizes["theta_z"] == ds.sizes["theta_x"] == 31 and list(ds["axis_angle"].values) == [90.0]
    p57 = ds.sel(theta_z=57, theta_x=57, axis_angle=90)
    assert int(p57.largest_period) == 3 and int(p57.n_cells) == 24
    p90 = ds.sel(theta_z=90, theta_x=90, axis_angle=90)
    assert bool(p90.periodic) and float(p90.coverage_upper) == 0.0


def test_shipped_atlas_equals_a_fresh_computation():
    # a subset of the grid (the full one takes minutes), computed without symmetry filling
    from tumbler.atlas import atlas

    ds = open_store()
    tz, tx = [0, 57, 90], [33, 57, 90]
    fresh = atlas(tz, tx, [90], max_period=DEFAULT_PARAMS["max_period"], min_area=DEFAULT_PARAMS["min_area"],
                  sense=DEFAULT_PARAMS["sense"], symmetry=False, progress=False)
    sub = ds.sel(theta_z=tz, theta_x=tx)
    for v in ("coverage_upper", "cells_area_lo_sr", "cells_area_hi_sr", "n_cells", "n_orbits", "periodic",
              "periodic_period", "largest_period", "largest_area_sr", "largest_radius_deg", "largest_shape"):
        a, b = np.asarray(sub[v].values), np.asarray(fresh[v].values)
        if a.dtype.kind == "f":
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15, equal_nan=True, err_msg=v)
        else:
            assert np.array_equal(a, b), v


def test_package_data_is_declared():
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    conf = tomllib.loads((root / "pyproject.toml").read_text())
    globs = conf["tool"]["setuptools"]["package-data"]["tumbler.explore"]
    data = root / "tumbler" / "explore"
    assert any((data / "data" / "atlas_g90_3deg.npz").match(str(data / g)) for g in globs)
    extra = conf["project"]["optional-dependencies"]
    assert any(d.startswith("bokeh") for d in extra["explore"])
    assert set(extra["explore"]) <= set(extra["test"])


def test_npz_round_trip(tmp_path):
    from tumbler.explore import load_npz, save_npz

    ds = open_store()
    save_npz(ds, tmp_path / "a.npz")
    back = load_npz(tmp_path / "a.npz")
    assert back.identical(ds)


@pytest.mark.parametrize("path, words", [("missing.zarr", "no such file"), ("bad.npz", "not an atlas .npz")])
def test_bad_store_is_refused(tmp_path, path, words):
    if path.endswith(".npz"):
        (tmp_path / path).write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=words):
        open_store(tmp_path / path)


# ---------------------------------------------------------------- the page's inputs
def test_angles_read_as_the_command_line_reads_them():
    proto, label, notes = protocol_from_text(" 115/2 ", "-57", "90", "paper")
    assert label == "Protocol(115/2, 123)" and notes == ["theta_x -57 reduced modulo 180 to 123"]
    assert proto.to_dict()["theta_z_deg"] == 57.5


@pytest.mark.parametrize("args, words", [
    (("fifty", "57", "90", "paper", "12", "1e-4", "40"), "theta_z must be a finite number of degrees"),
    (("57", "", "90", "paper", "12", "1e-4", "40"), "theta_x is empty"),
    (("57", "57", "200", "paper", "12", "1e-4", "40"), "axis"),
    (("57", "57", "90", "left", "12", "1e-4", "40"), "sense must be one of paper, right"),
    (("57", "57", "90", "paper", "0", "1e-4", "40"), r"max period must be an integer in \[1, 10\^5\]"),
    (("57", "57", "90", "paper", "31", "1e-4", "40"), "max period must be at most 30 in the explorer"),
    (("57", "57", "90", "paper", "12", "7", "40"), r"min area must be a number in \[0.0, 6.28"),
    (("57", "57", "90", "paper", "12", "nan", "40"), "min area"),
    (("57", "57", "90", "paper", "12", "1e-4", "2001"), "iterations must be at most 2000"),
    (("57", "57", "90", "paper", "12", "1e-4", "x" * 300), "iterations must be an integer"),
    (("5" * 201, "57", "90", "paper", "12", "1e-4", "40"), "longer than 200"),
    (("__import__('os')", "57", "90", "paper", "12", "1e-4", "40"), "theta_z must be .*'__import__' is not in the grammar"),
])
def test_bad_inputs_name_the_field(args, words):
    with pytest.raises(ValueError, match=words):
        cells_request(*args)


def test_islands_request_bounds_and_estimates():
    r = islands_request("57", "57", "90", "paper", "0.15")
    assert (r["eps"], r["fl_max_period"], r["grid"], r["interface"]) == (0.15, 3, 6000, "paper")
    with pytest.raises(ValueError, match=r"eps must be a number in \[0.0, 0.5\)"):
        islands_request("57", "57", "90", "paper", "0.5")
    with pytest.raises(ValueError, match="fl grid must be at most 60000"):
        islands_request("57", "57", "90", "paper", "0.15", grid="70000")
    with pytest.raises(ValueError, match="interface must be one of"):
        islands_request("57", "57", "90", "paper", "0.15", interface="../etc")


def test_command_line_reproduces_the_json(capsys):
    # the page's JSON is the CLI's, for the command line the page prints
    from tumbler.cli import main
    from tumbler.explore import cells_task

    params = cells_request("90", "90", "90", "paper", "4", "1e-4", "2")
    res = cells_task(params, lambda *a, **k: None)
    cmd = cells_command(params).split()
    assert cmd[:2] == ["tumbler", "cells"]
    argv = [a for a in cmd[1:] if a not in ("--plot", "cells.png")]
    assert main(argv) == 0
    cli, page = json.loads(capsys.readouterr().out), json.loads(res["json"])
    cli.pop("predicates"), page.pop("predicates")
    assert cli == page
    assert len(page["cells"]) == 4 and {c["period"] for c in page["cells"]} == {2}
    assert res["png"][:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- the runner
def _wait(cond, timeout=60.0):
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        if cond():
            return True
        time.sleep(0.05)
    return False


def test_runner_one_at_a_time_cancel_kills_the_worker():
    from tumbler.explore import Runner

    runner = Runner(warm=False)
    try:
        slow = cells_request("57", "57", "90", "paper", "30", "0", "40")   # minutes: period 30, no area cut
        a = runner.submit("tab A", "cells", slow)
        b = runner.submit("tab B", "cells", cells_request("90", "90", "90", "paper", "2", "1e-4", "1"))
        assert _wait(lambda: a.state == "running")
        assert b.state == "queued" and runner.snapshot(b)["ahead"] == 1
        pid = a.pid
        assert os.path.exists(f"/proc/{pid}")
        runner.cancel(a)
        assert _wait(lambda: a.state == "cancelled")
        assert not os.path.exists(f"/proc/{pid}")          # killed and reaped: nothing of it runs
        assert pid in runner.killed_pids and runner.worker_pid != pid
        assert _wait(lambda: b.state == "done"), runner.snapshot(b)
        assert [c["period"] for c in b.result["cells"]] == [2, 2, 2, 2]
        # a new request of the same tab replaces its old one
        c = runner.submit("tab B", "cells", slow)
        d = runner.submit("tab B", "cells", cells_request("90", "90", "90", "paper", "2", "1e-4", "1"))
        assert _wait(lambda: d.state == "done") and c.state == "cancelled"
    finally:
        pids = [runner.worker_pid]
        runner.shutdown()
    assert all(p is None or not os.path.exists(f"/proc/{p}") for p in pids)


def _proc_state(pid):
    """The state letter of /proc/PID/stat (R running, S sleeping, T stopped), None when gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return None


def _cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        rest = f.read().rsplit(")", 1)[1].split()
    return (int(rest[11]) + int(rest[12])) / os.sysconf("SC_CLK_TCK")


def _quiet(pid, seconds=0.5, timeout=120.0):
    """Wait until process ``pid`` uses no CPU for ``seconds`` (a spare worker that has warmed up)."""
    t0, last, since = time.monotonic(), _cpu_seconds(pid), time.monotonic()
    while time.monotonic() - t0 < timeout:
        time.sleep(0.1)
        now = _cpu_seconds(pid)
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= seconds:
            return True
    return False


def test_runner_state_and_the_spare_is_paused_while_a_computation_runs():
    from tumbler.explore import Runner

    runner = Runner(warm=False)
    try:
        assert _wait(lambda: runner.spare_pid is not None)               # started while nothing runs
        spare = runner.spare_pid
        assert _quiet(spare)                                             # and warmed up
        assert runner.state() == {"running": None, "pid": runner.worker_pid, "waiting": 0}
        a = runner.submit("tab A", "cells", cells_request("57", "57", "90", "paper", "30", "0", "40"))
        b = runner.submit("tab B", "cells", cells_request("90", "90", "90", "paper", "2", "1e-4", "1"))
        assert _wait(lambda: a.state == "running")
        assert runner.state() == {"running": a.id, "pid": a.pid, "waiting": 1} and a.pid != spare
        assert _wait(lambda: _proc_state(spare) == "T")                   # the spare does not compute meanwhile
        assert runner.spare_pid == spare
        runner.cancel(a)
        assert _wait(lambda: b.state == "done"), runner.snapshot(b)
        assert b.pid == spare and _proc_state(spare) in ("R", "S")        # it took over, running again
        assert _proc_state(a.pid) is None
        assert _wait(lambda: runner.state() == {"running": None, "pid": spare, "waiting": 0})
    finally:
        runner.shutdown()


def test_a_server_killed_hard_leaves_no_worker_even_a_paused_spare():
    import subprocess
    import sys
    import textwrap
    from pathlib import Path

    code = textwrap.dedent("""
        import time
        from tumbler.explore import Runner, cells_request

        r = Runner(warm=False)
        t = time.monotonic()
        while r.spare_pid is None and time.monotonic() - t < 120:
            time.sleep(0.05)
        print(r.spare_pid, flush=True)
        input()                                     # the test says when the spare has warmed up
        a = r.submit("tab", "cells", cells_request("57", "57", "90", "paper", "30", "0", "40"))
        while a.state != "running" and time.monotonic() - t < 120:
            time.sleep(0.05)
        print(r.worker_pid, r.spare_pid, flush=True)
        time.sleep(600)
    """)
    root = str(Path(__file__).resolve().parents[1])
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            cwd=root, env=dict(os.environ, PYTHONPATH=root))
    try:
        assert _quiet(int(proc.stdout.readline()))
        proc.stdin.write("\n")
        proc.stdin.flush()
        worker, spare = map(int, proc.stdout.readline().split())
        assert _wait(lambda: _proc_state(spare) == "T") and _proc_state(worker) in ("R", "S")
    finally:
        proc.kill()                                                     # SIGKILL: no shutdown runs
        proc.wait(30)
        proc.stdout.close()
        proc.stdin.close()
    assert _wait(lambda: _proc_state(worker) is None and _proc_state(spare) is None, timeout=15), \
        (_proc_state(worker), _proc_state(spare))


def test_runner_reports_task_errors_as_one_line():
    from tumbler.explore import Runner

    runner = Runner(warm=False)
    try:
        bad = dict(cells_request("57", "57", "90", "paper", "2", "1e-4", "1"), theta_z="nope")
        job = runner.submit("tab", "cells", bad)
        assert _wait(lambda: job.finished)
        assert job.state == "error" and job.text.startswith("theta_z must be") and "\n" not in job.text
        with pytest.raises(ValueError, match="unknown computation"):
            runner.submit("tab", "os.system", {})
    finally:
        runner.shutdown()


# ---------------------------------------------------------------- the command line
def test_cli_without_the_extra_names_it(monkeypatch, capsys):
    import tumbler.cli.explore as ce
    from tumbler.cli import main

    monkeypatch.setattr(ce, "_missing_extra", lambda: "bokeh")
    assert main(["explore"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'explore' extra" in err[0] and "pip install" in err[0]


@pytest.mark.parametrize("argv, words", [(["--port", "70000"], "--port must be an integer in [0, 65535]"),
                                         (["--port", "x"], "--port must be an integer"),
                                         (["--host", " "], "--host must name an interface"),
                                         (["/nonexistent/a.zarr"], "no such file")])
def test_cli_bad_arguments(argv, words, capsys):
    from tumbler.cli import main

    assert main(["explore", *argv]) == 2
    assert words in capsys.readouterr().err


def test_cli_other_host_warns(monkeypatch, capsys):
    import tumbler.explore.server as srv
    from tumbler.cli import main

    seen = {}
    monkeypatch.setattr(srv, "serve", lambda stores, **kw: seen.update(kw, n=len(stores)) or 0)
    assert main(["explore", "--host", "0.0.0.0", "--port", "0"]) == 0
    assert seen["host"] == "0.0.0.0" and seen["port"] == 0 and seen["open_browser"] is False and seen["n"] == 1
    assert "warning: listening on 0.0.0.0" in capsys.readouterr().err
    assert main(["explore"]) == 0
    assert seen["host"] == "127.0.0.1" and seen["port"] == 5006
    assert capsys.readouterr().err == ""


def test_a_store_of_another_format_is_refused(tmp_path):
    """The explorer reads the atlas's store format only (block_done means complete there)."""
    import zarr

    from tumbler.atlas import atlas
    from tumbler.explore.store import open_store

    out = tmp_path / "f.zarr"
    atlas([45], [57], max_period=2, store=out)
    assert float(open_store(out).coverage_upper.values.ravel()[0]) == float(atlas([45], [57], max_period=2)
                                                                           .coverage_upper.values.ravel()[0])
    del zarr.open_group(str(out), mode="r+").attrs["atlas_format"]
    with pytest.raises(ValueError, match="has atlas store format 1, this tumbler reads format 2"):
        open_store(out)
