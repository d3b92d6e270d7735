"""The atlas zarr store: identical whatever the workers or scheduler, resumable
after SIGKILL, refuses other parameters in one line."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from tumbler.atlas import atlas
from tumbler.cli import main

xr = pytest.importorskip("xarray")
zarr = pytest.importorskip("zarr")

GRID = dict(theta_z=[20, 45, 70, 160], theta_x=[57, 123], axis_angle=[90], max_period=4, min_area=1e-3,
            block_size=2)


def _load(path):
    return xr.open_zarr(path, consolidated=False).load()


def test_store_equals_returned_dataset_and_in_memory(tmp_path):
    a = atlas(store=tmp_path / "a.zarr", **GRID)
    b = atlas(**GRID)
    s = _load(tmp_path / "a.zarr")
    assert s.identical(a)
    assert s.identical(b)
    assert int(s.block_done.sum()) == s.sizes["block"] > 1


def test_workers_1_and_2_identical_stores(tmp_path):
    atlas(store=tmp_path / "w1.zarr", workers=1, **GRID)
    atlas(store=tmp_path / "w2.zarr", workers=2, **GRID)
    assert _load(tmp_path / "w1.zarr").identical(_load(tmp_path / "w2.zarr"))


def test_local_cluster_identical_store(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) \
            as cluster, distributed.Client(cluster) as client:
        atlas(store=tmp_path / "dask.zarr", executor=client, **GRID)
    atlas(store=tmp_path / "ref.zarr", **GRID)
    assert _load(tmp_path / "dask.zarr").identical(_load(tmp_path / "ref.zarr"))


def test_rerun_same_parameters_continues_and_other_parameters_refused(tmp_path, capsys):
    out = str(tmp_path / "s.zarr")
    args = ["atlas", "--theta-z", "45:90:45", "--theta-x", "57", "--max-period", "3", "--min-area", "1e-3",
            "--out", out, "--no-progress"]
    assert main(args) == 0
    before = _load(out)
    assert main(args) == 0  # nothing left to do: same store
    assert _load(out).identical(before)
    capsys.readouterr()
    other = list(args)
    other[other.index("--max-period") + 1] = "4"
    assert main(other) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "other parameters" in err and "max_period" in err
    assert _load(out).identical(before)
    # another block size changes the store's chunks: refused, naming the option's parameter
    assert main(args + ["--block-size", "1"]) == 2
    err = capsys.readouterr().err
    assert "block_size" in err and "rows_per_block" not in err


def test_not_an_atlas_store_refused(tmp_path, capsys):
    d = tmp_path / "x.zarr"
    d.mkdir()
    (d / "junk").write_text("x")
    assert main(["atlas", "--theta-z", "45", "--theta-x", "57", "--max-period", "2", "--out", str(d),
                 "--no-progress"]) == 2
    assert "not an atlas store" in capsys.readouterr().err


KW = dict(theta_z=list(range(10, 90, 10)), theta_x=[33, 57], axis_angle=[90], max_period=5, min_area=1e-4,
          block_size=2)
SCRIPT = textwrap.dedent(f"""
    import sys
    KW = {KW!r}
    from tumbler.atlas import atlas
    if __name__ == "__main__":
        atlas(**KW, store=sys.argv[1])
""")


def test_sigkill_midway_and_rerun_gives_the_same_store(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(SCRIPT)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.dirname(os.path.dirname(os.path.abspath(__file__)))] + sys.path))
    killed = str(tmp_path / "killed.zarr")
    proc = subprocess.Popen([sys.executable, str(script), killed], env=env)
    n_done = 0
    t0 = time.time()
    try:
        while time.time() - t0 < 120:
            if os.path.exists(killed):
                n_done = int(zarr.open_group(killed, mode="r")["block_done"][:].sum())
                if n_done >= 2:
                    break
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the run finished before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    partial = _load(killed)
    n_blocks = partial.sizes["block"]
    assert 2 <= int(partial.block_done.sum()) < n_blocks
    atlas(**KW, store=killed)  # the same command again, here in-process
    ref = str(tmp_path / "ref.zarr")
    atlas(**KW, store=ref)
    assert _load(killed).identical(_load(ref))
    assert int(_load(ref).n_cells.min()) >= 0


def test_interrupted_run_says_the_store_keeps_its_blocks(tmp_path, capsys, monkeypatch):
    import tumbler.atlas

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    out = str(tmp_path / "i.zarr")
    cmd = ["atlas", "--theta-z", "45", "--theta-x", "57", "--max-period", "2", "--out", out, "--no-progress"]
    real = tumbler.atlas.atlas
    monkeypatch.setattr(tumbler.atlas, "atlas", interrupted)
    assert main(cmd) == 130  # stopped before the store was made: it says so
    assert f"no store was written to {out} yet" in capsys.readouterr().err
    assert not os.path.exists(out)
    monkeypatch.setattr(tumbler.atlas, "atlas", real)
    assert main(cmd) == 0
    monkeypatch.setattr(tumbler.atlas, "atlas", interrupted)
    assert main(cmd) == 130
    err = capsys.readouterr().err
    assert f"the store {out} keeps the finished blocks; rerun the same command to continue" in err
    assert main(["atlas", "--theta-z", "45", "--theta-x", "57", "--no-progress"]) == 130
    assert "no partial result file was left" in capsys.readouterr().err


def test_changing_the_grid_names_only_the_grid(tmp_path, capsys):
    out = str(tmp_path / "g.zarr")
    base = ["atlas", "--theta-x", "57", "--max-period", "2", "--out", out, "--no-progress"]
    assert main(base + ["--theta-z", "45:90:45"]) == 0
    capsys.readouterr()
    assert main(base + ["--theta-z", "45:135:45"]) == 2
    err = capsys.readouterr().err
    assert "(theta_z differs)" in err
