"""Bounded resources, no orphaned workers, input checks and strict JSON of ``diffusion``."""

import concurrent.futures as cf
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import diffusion
from diffusion import (DiscRegion, Runner, SequentialExecutor, TracerState, as_executor, default_workers,
                       read_track, run_study, virtual_experiment)
from pwi_geom import Protocol

P = Protocol(57, 57)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class _NoWork(cf.Executor):
    """Fails the test if a study gets as far as submitting work."""

    def submit(self, fn, /, *args, **kwargs):
        raise AssertionError("the run should have been refused before any work was submitted")


def _strict(text):
    def refuse(tok):
        raise AssertionError(f"non-strict JSON token {tok}")
    return json.loads(text, parse_constant=refuse)


# -- workers ---------------------------------------------------------------------------------------
def test_workers_above_the_usable_cpus_are_refused_before_any_process_starts():
    limit = default_workers()
    for bad in (limit + 1, 100000):
        with pytest.raises(ValueError, match=rf"workers must be an integer in \[1, {limit}\]"):
            as_executor(None, workers=bad)
        t = time.perf_counter()
        with pytest.raises(ValueError, match="workers"):
            run_study(P, 0.0, tracers=20, iterations=5, workers=bad, progress=False)
        assert time.perf_counter() - t < 30
    with pytest.raises(ValueError, match="workers"):
        virtual_experiment(P, 0.0, n_repeats=4, iterations=5, workers=100000, progress=False)
    # with an executor of the caller's (a cluster), workers only shapes the chunking: not capped
    r = run_study(P, 0.0, tracers=20, iterations=3, workers=64, executor=SequentialExecutor(), progress=False)
    assert r.positions.shape == (20, 3)


def test_cli_refuses_workers_100000_in_one_line(capsys):
    from tumbler.cli import main

    t = time.perf_counter()
    rc = main(["residence", "57", "57", "--eps", "0", "--tracers", "200", "--iterations", "20",
               "--workers", "100000", "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "workers" in err and "100000" in err, err
    assert time.perf_counter() - t < 30


def test_never_more_processes_than_chunks():
    ex = as_executor(None, workers=2, max_tasks=1)
    try:
        assert ex._max_workers == 1
    finally:
        ex.shutdown()
    # one chunk: the runner runs it here, no pool at all
    with Runner(None, 2, max_tasks=1) as run:
        assert isinstance(run.executor, SequentialExecutor) and not run.owned


# -- orphans ---------------------------------------------------------------------------------------
def _children():
    """{pid: parent pid} of every live (non-zombie) process."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat", "rb") as f:
                st = f.read().decode("ascii", "replace")
        except OSError:
            continue
        fields = st[st.rindex(")") + 2:].split()
        if fields[0] not in ("Z", "X"):
            out[int(d)] = int(fields[1])
    return out


def _still_alive(pids, seconds):
    """The processes of ``pids`` still alive (not zombies) after waiting up to ``seconds`` for them to end."""
    deadline = time.monotonic() + seconds
    alive = set(pids)
    while time.monotonic() < deadline:
        alive = set(pids) & set(_children())
        if not alive:
            break
        time.sleep(0.1)
    return alive


def _descendants(pid):
    tab = _children()
    found, todo = set(), [pid]
    while todo:
        p = todo.pop()
        for c, pp in tab.items():
            if pp == p and c not in found:
                found.add(c)
                todo.append(c)
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_exit_when_the_parent_is_killed(tmp_path):
    script = ("import sys\n"
              "from pwi_geom import Protocol\n"
              "from diffusion import run_study\n"
              "run_study(Protocol(57, 57), 0.0, tracers=4000, iterations=200000, workers=2, chunk_size=1000,\n"
              "          checkpoint=sys.argv[1], progress=False)\n")
    env = {**os.environ, "PYTHONPATH": ROOT}
    p = subprocess.Popen([sys.executable, "-c", script, str(tmp_path / "ck")], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seen = set()
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and p.poll() is None:
            seen |= _descendants(p.pid)
            # the forkserver and its two workers
            if len(seen) >= 3 and (tmp_path / "ck" / "manifest.json").exists():
                break
            time.sleep(0.5)
        assert p.poll() is None, p.stderr.read().decode()
        assert len(seen) >= 3, "the study did not start its workers"
        time.sleep(1.0)
        seen |= _descendants(p.pid)
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
        alive = _still_alive(seen, 10)
        assert not alive, f"processes {sorted(alive)} of the killed study are still alive 10 s later"
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)
        for pid in seen & set(_children()):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        p.stderr.close()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_an_interrupted_run_ends_its_running_workers():
    """Ctrl-C (or SIGTERM) inside a run: the pool's running task is not waited
    for, its worker process ends (before, the interpreter waited at exit for
    the running blocks, minutes of an atlas run)."""
    from diffusion import Runner

    with pytest.raises(KeyboardInterrupt):
        with Runner(None, 2, max_tasks=2) as run:
            run.submit(0, time.sleep, 120)
            run.submit(1, time.sleep, 120)
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and len(run.executor._processes or {}) < 2:
                time.sleep(0.1)
            pids = set(run.executor._processes)
            assert len(pids) == 2
            time.sleep(0.5)  # the tasks are running
            raise KeyboardInterrupt
    alive = _still_alive(pids, 10)
    assert not alive, f"workers {sorted(alive)} still run their 120 s task after the interrupt"


# -- memory and time -------------------------------------------------------------------------------
def test_a_study_that_cannot_fit_in_memory_is_refused_before_allocating():
    with pytest.raises(ValueError, match=r"not enough memory: run_study needs about \S+ [kMGT]B, \S+ [kMGT]B available"):
        run_study(P, 0.0, tracers=2000, iterations=10**9, record=True, executor=_NoWork(), progress=False)
    with pytest.raises(ValueError, match=r"not enough memory: run_study needs about \S+ [kMGT]B, \S+ [kMGT]B available"):
        virtual_experiment(P, 0.0, n_repeats=10**4, iterations=10**9, executor=_NoWork(), progress=False)


def test_an_absurdly_long_study_needs_confirm():
    with pytest.raises(ValueError, match=r"would take at least .* days .*confirm=True"):
        run_study(P, 0.0, tracers=10, iterations=10**12, executor=_NoWork(), progress=False)
    # with confirm the run starts (and reaches the executor)
    with pytest.raises(AssertionError, match="before any work"):
        run_study(P, 0.0, tracers=10, iterations=10**12, executor=_NoWork(), progress=False, confirm=True)


# -- Python API checks -----------------------------------------------------------------------------
def test_api_input_checks_name_the_parameter(tmp_path):
    with pytest.raises(TypeError, match="source"):
        read_track(None)
    with pytest.raises(ValueError, match=r"positions must have shape \(n, 3\)"):
        TracerState.at(np.zeros(2), seed=0)
    with pytest.raises(ValueError, match="iterations must be an integer >= 1"):
        run_study(P, 0.0, tracers=5, iterations=0, executor=SequentialExecutor(), progress=False)
    assert not hasattr(diffusion, "importlib") and "importlib" not in dir(diffusion)
    with pytest.raises(ValueError, match="no island of period <= 4 has an area of at least min_area = 0.5"):
        run_study(P, 0.0, tracers=5, iterations=5, min_area=0.5, executor=SequentialExecutor(), progress=False)


def test_binary_and_utf16_tracks_name_the_file(tmp_path):
    b = tmp_path / "image.png"
    b.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256)))
    u = tmp_path / "utf16.csv"
    u.write_text("iteration,x,z\n0,0,0\n1,10,5\n", encoding="utf-16")
    for f in (b, u):
        with pytest.raises(ValueError, match=f"track {f}: not a UTF-8 text file"):
            read_track(str(f))
    ok = tmp_path / "ok.csv"
    ok.write_text("\ufeffiteration,x,z\n0,0,0\n1,10,5\n", encoding="utf-8")
    assert read_track(str(ok)).n_iter == 1


# -- strict JSON -------------------------------------------------------------------------------------
class _Empty:
    """A region of the interface with no size (zero area, no radius)."""

    period, orbit, member = 1, "empty", None
    center_float = np.array([0.0, -1.0, 0.0])
    area_sr, radius_deg = 0.0, None

    def contains(self, points, *, validate=True):
        return np.zeros(len(points), dtype=bool)

    def to_dict(self):
        return {"period": 1, "orbit": "empty", "area_sr": 0.0, "radius_deg": None}


def test_json_written_is_strict(tmp_path):
    regs = [DiscRegion([0, -1, 0], 0.3, 1, "A"), _Empty()]
    r = run_study(P, 0.0, regs, tracers=10, iterations=5, diameter=0.0, where="everywhere", seed=1,
                  executor=SequentialExecutor(), progress=False, checkpoint=tmp_path / "ck")
    man = _strict((tmp_path / "ck" / "manifest.json").read_text())
    assert man["regions"][1]["size_R"] is None  # undefined size: null
    d = _strict(json.dumps(r.to_dict(), allow_nan=False))
    a = d["islands"][0]
    assert a["diffusive_estimate"] is None  # d = 0: unbounded
    assert d["islands"][1]["size_R"] is None
