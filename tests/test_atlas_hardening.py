"""The atlas store and API under misuse: one writer at a time (a lock a killed
run leaves is not stale), flags that are true at every moment, a format
version, damaged chunks found and computed again, store names, arguments
that name themselves, big grids refused by their memory estimate."""

import concurrent.futures as cf
import glob
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from tumbler.atlas import STORE_FORMAT, AtlasStoreWarning, atlas
from tumbler.atlas.store import StoreLock
from tumbler.cli import main

xr = pytest.importorskip("xarray")
zarr = pytest.importorskip("zarr")

#: 8 rows of theta_z in blocks of one row; (tz, tx) with tz > tx are filled from (tx, tz)
GRID = dict(theta_z=[10, 20, 30, 40, 50, 60, 70, 80], theta_x=[10, 40, 70], axis_angle=[90], max_period=3,
            min_area=1e-3, block_size=2)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _load(path):
    return xr.open_zarr(path, consolidated=False).load()


@pytest.fixture(scope="module")
def reference():
    return atlas(**GRID)


# -- one writer at a time ------------------------------------------------------------
def test_a_second_writer_is_refused_in_one_line(tmp_path, capsys):
    out = str(tmp_path / "c.zarr")
    with StoreLock(out):
        assert main(["atlas", "--theta-z", "45", "--theta-x", "57", "--max-period", "2", "--out", out,
                     "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert f"store {out} is being written by another run (pid {os.getpid()} on " in err
        with pytest.raises(ValueError, match="being written by another run"):
            atlas(store=out, **GRID)
    assert not os.path.exists(out)  # refused before anything was written
    atlas(store=out, **GRID)  # the lock is free again
    assert not os.path.exists(out + ".lock")  # and removed by its holder


HOLD = textwrap.dedent("""
    import sys, time
    from tumbler.atlas.store import StoreLock
    StoreLock(sys.argv[1]).acquire()
    print("locked", flush=True)
    time.sleep(600)
""")


def test_a_lock_left_by_kill_9_is_not_stale(tmp_path, reference):
    """The lock is an flock: the kernel releases it when its holder dies,
    however it dies; the file it leaves behind does not block the next run."""
    out = str(tmp_path / "k.zarr")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT] + sys.path))
    proc = subprocess.Popen([sys.executable, "-c", HOLD, out], env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        with pytest.raises(ValueError, match=f"pid {proc.pid} on"):
            StoreLock(out).acquire()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdout.close()
    assert os.path.exists(out + ".lock")  # left behind by the killed run ...
    atlas(store=out, **GRID)              # ... and not in the way
    assert _load(out).identical(reference) or _same_values(_load(out), reference)


def _same_values(a, b):
    return all(np.array_equal(a[n].values, b[n].values, equal_nan=True) for n in b.data_vars)


def test_two_runs_at_once_into_a_new_store(tmp_path, reference):
    """Started together: one writes the store, the other is refused in one line
    (no raw rename error), and the store equals a run alone."""
    out = str(tmp_path / "two.zarr")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT] + sys.path))
    code = f"from tumbler.atlas import atlas\nif __name__ == '__main__':\n    atlas(store={out!r}, **{GRID!r})"
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    errs = [p.communicate(timeout=300)[1] for p in procs]
    codes = [p.returncode for p in procs]
    assert 0 in codes
    for c, e in zip(codes, errs):
        assert c == 0 or "is being written by another run" in e, e
        assert "Directory not empty" not in e
    assert _same_values(_load(out), reference)


# -- flags that are true at every moment ------------------------------------------------
class _StopAfter(cf.Executor):
    """Runs tasks in this process and raises KeyboardInterrupt at the k-th submit."""

    def __init__(self, k):
        self.k, self.n = k, 0

    def submit(self, fn, *args, **kw):
        self.n += 1
        if self.n > self.k:
            raise KeyboardInterrupt
        f = cf.Future()
        f.set_result(fn(*args, **kw))
        return f


def _check_flags_true(path):
    s = _load(path)
    rows = 2  # block_size 2 over three computed points per row at most: one row per block
    n = s.sizes["block"]
    per = s.sizes["theta_z"] // n if s.sizes["theta_z"] % n == 0 else None
    rows = per or rows
    for b in range(n):
        sl = slice(b * rows, (b + 1) * rows)
        cells = s.n_cells.values[sl] >= 0
        if s.block_done.values[b]:
            assert cells.all(), f"block {b} says done with values missing"
        if s.block_computed.values[b]:
            assert cells[s.computed.values[sl]].all(), f"block {b} says computed with values missing"
    return s


@pytest.mark.parametrize("k", [2, 4, 6])
def test_interrupted_store_flags_are_true(tmp_path, reference, k):
    out = str(tmp_path / "i.zarr")
    with pytest.raises(KeyboardInterrupt):
        atlas(store=out, executor=_StopAfter(k), **GRID)
    s = _check_flags_true(out)
    assert 0 < int(s.block_computed.sum()) < s.sizes["block"]
    assert int(s.block_done.sum()) >= 1  # rows whose conjugates are computed are filled at once
    atlas(store=out, **GRID)  # the rerun completes it
    s = _check_flags_true(out)
    assert int(s.block_done.sum()) == s.sizes["block"]
    assert _same_values(s, reference)


def test_flags_while_a_run_writes(tmp_path):
    """A reader polling the store of a running atlas never sees a flag whose values are missing."""
    out = str(tmp_path / "w.zarr")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT] + sys.path))
    kw = dict(GRID, max_period=5, min_area=1e-4)
    code = f"from tumbler.atlas import atlas\nif __name__ == '__main__':\n    atlas(store={out!r}, **{kw!r})"
    proc = subprocess.Popen([sys.executable, "-c", code], env=env)
    seen = 0
    try:
        t0 = time.time()
        while proc.poll() is None and time.time() - t0 < 300:
            if os.path.exists(os.path.join(out, "zarr.json")):
                try:
                    _check_flags_true(out)
                    seen += 1
                except (OSError, ValueError, KeyError):
                    pass  # a chunk replaced while read: read again
            time.sleep(0.05)
    finally:
        proc.wait(timeout=300)
    assert proc.returncode == 0
    assert seen >= 1
    _check_flags_true(out)


# -- format, damage, names ------------------------------------------------------------------
def test_store_carries_its_format_and_an_older_one_is_refused(tmp_path, capsys):
    out = str(tmp_path / "f.zarr")
    cmd = ["atlas", "--theta-z", "45", "--theta-x", "57", "--max-period", "2", "--out", out, "--no-progress"]
    assert main(cmd) == 0
    assert _load(out).attrs["atlas_format"] == STORE_FORMAT
    g = zarr.open_group(out, mode="r+")
    del g.attrs["atlas_format"]  # as written by the first layout
    capsys.readouterr()
    assert main(cmd) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"store {out} has atlas store format 1" in err and "remove it" in err


def _chunk_files(path, var):
    return sorted(f for f in glob.glob(os.path.join(path, var, "c", "**"), recursive=True) if os.path.isfile(f))


def test_truncated_chunk_is_named_and_computed_again(tmp_path, reference, capsys):
    out = str(tmp_path / "d.zarr")
    atlas(store=out, **GRID)
    files = _chunk_files(out, "coverage_upper")
    assert files
    with open(files[0], "r+b") as f:
        f.truncate(5)
    args = ["atlas", "--theta-z", "10:80:10", "--theta-x", "10:70:30", "--max-period", "3", "--min-area", "1e-3",
            "--block-size", "2", "--out", out, "--no-progress"]
    capsys.readouterr()
    assert main(args) == 0
    err = capsys.readouterr().err
    notes = [ln for ln in err.splitlines() if "cannot be read" in ln]
    assert notes and all(ln.startswith(f"tumbler atlas: note: store {out}: block ") for ln in notes)
    assert "it is computed again" in notes[0] and "Traceback" not in err
    assert _same_values(_load(out), reference)


def test_deleted_chunk_is_found_missing_and_computed_again(tmp_path, reference):
    out = str(tmp_path / "x.zarr")
    atlas(store=out, **GRID)
    for f in _chunk_files(out, "n_cells"):
        os.remove(f)  # reads as the fill value: missing
    with pytest.warns(AtlasStoreWarning, match="values are missing; it is computed again"):
        atlas(store=out, **GRID)
    assert _same_values(_load(out), reference)


def test_store_names(tmp_path, capsys):
    base = ["atlas", "--theta-z", "45", "--theta-x", "57", "--max-period", "2", "--no-progress", "--out"]
    assert main(base + [str(tmp_path / "x.npz")]) == 2
    assert "unknown format '.npz'; accepted: .zarr" in capsys.readouterr().err
    with pytest.raises(ValueError, match="must end in .zarr"):
        atlas(store=tmp_path / "y.npz", **GRID)
    empty = tmp_path / "empty.zarr"
    empty.mkdir()  # made by the user: used
    assert main(base + [str(empty)]) == 0
    assert _load(empty).attrs["atlas_format"] == STORE_FORMAT


# -- the Python API names its arguments --------------------------------------------------------
@pytest.mark.parametrize("kw, exc, text", [
    (dict(theta_z=None), (TypeError, ValueError), "theta_z"),
    (dict(eps="0.15"), TypeError, "eps must be a flowing-layer thickness"),
    (dict(eps=[0.1, "x"]), TypeError, "eps must be"),
    (dict(eps=[0.7]), ValueError, r"eps must be .* in \[0, 0.5\)"),
    (dict(store=123), TypeError, "store must be a path"),
    (dict(fl_options="grid"), TypeError, "fl_options must be a dict"),
    (dict(fl_options={"gird": 10}), ValueError, "fl_options: 'gird' is not an option"),
    (dict(symmetry="no"), TypeError, "symmetry must be True or False"),
    (dict(progress="no"), TypeError, "progress must be True or False"),
    (dict(phi="yes"), TypeError, "phi must be True or False"),
    (dict(confirm=1), TypeError, "confirm must be True or False"),
])
def test_arguments_are_named(kw, exc, text):
    args = dict(theta_z=[45], theta_x=[57], max_period=2)
    args.update(kw)
    with pytest.raises(exc, match=text):
        atlas(**args)


def test_flags_take_numpy_booleans_and_a_single_eps():
    ds = atlas([45], [57], max_period=2, symmetry=np.bool_(False), progress=np.False_)
    assert bool(ds.computed.all())
    assert atlas([45], [57], max_period=2, eps=0.15, fl_max_period=1,
                 fl_options={"grid": 300, "boundary": False}).sizes["eps"] == 1


def test_tumbler_atlas_is_an_attribute():
    code = "import tumbler; print(tumbler.atlas.atlas.__name__, tumbler.cli.main.__name__)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT] + sys.path)))
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["atlas", "main"]


# -- big grids ---------------------------------------------------------------------------------
def test_big_grid_refused_by_memory_even_with_yes(monkeypatch, capsys, tmp_path):
    import diffusion.resources

    monkeypatch.setattr(diffusion.resources, "available_memory", lambda: int(8e9))
    t0 = time.monotonic()
    rc = main(["atlas", "--theta-z", "0:179.99:0.01", "--theta-x", "0:179.99:0.01", "--yes", "--no-progress",
               "--out", str(tmp_path / "big.zarr")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1
    assert "not enough memory: the atlas's grid of 324000000 protocols needs about" in err
    assert time.monotonic() - t0 < 60  # refused before any grid array is made
    assert not os.path.exists(tmp_path / "big.zarr")
