"""diffusion: real interruptions -- Ctrl-C of the CLI, a worker process killed -- then resume."""

import concurrent.futures as cf
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from pwi_geom import Protocol

from diffusion import SequentialExecutor, as_executor, run_study

P = Protocol(57, 57)


def _cli(args, **kw):
    code = "import sys; from tumbler.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def test_ctrl_c_then_resume_gives_the_uninterrupted_result(tmp_path):
    args = ["residence", "57", "57", "--eps", "0", "--tracers", "6000", "--iterations", "1500",
            "--seed", "4", "--workers", "1", "--json"]
    ck = tmp_path / "ck"
    p = _cli(args + ["--checkpoint", str(ck)])
    t0 = time.time()
    while time.time() - t0 < 120:
        if ck.exists() and any(n.startswith("chunk-") for n in os.listdir(ck)):
            break
        if p.poll() is not None:
            pytest.fail(f"run ended before it could be interrupted: {p.communicate()}")
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    if p.returncode == 0:
        pytest.skip("the run finished before the interrupt arrived")
    assert p.returncode == 130 and "interrupted" in err
    n_done = len([n for n in os.listdir(ck) if n.startswith("chunk-")])
    assert 1 <= n_done < 4
    assert not [n for n in os.listdir(ck) if n.startswith(".tmp-")]  # no partial files
    p = _cli(args + ["--checkpoint", str(ck)])
    resumed, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    p = _cli(args)
    whole, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert json.loads(resumed) == json.loads(whole)


class _KillOneWorker(cf.Executor):
    """A real process pool whose k-th task kills its worker (os._exit)."""

    def __init__(self, k):
        self.pool = as_executor(None, workers=2)
        self.k, self.n = k, 0

    def submit(self, fn, *a):
        self.n += 1
        if self.n == self.k:
            return self.pool.submit(os._exit, 1)
        return self.pool.submit(fn, *a)

    def shutdown(self, wait=True, **kw):
        self.pool.shutdown(wait=wait, **kw)


def test_killed_worker_then_resume(tmp_path):
    kw = dict(tracers=80, iterations=60, seed=8, chunk_size=10, progress=False)
    ex = _KillOneWorker(5)
    try:
        with pytest.raises(cf.BrokenExecutor):
            run_study(P, 0.0, executor=ex, checkpoint=tmp_path, **kw)
    finally:
        ex.shutdown(wait=True)
    n_done = len([n for n in os.listdir(tmp_path) if n.startswith("chunk-")])
    assert n_done < 8
    r = run_study(P, 0.0, executor=SequentialExecutor(), checkpoint=tmp_path, **kw)
    ref = run_study(P, 0.0, executor=SequentialExecutor(), **kw)
    assert np.array_equal(r.positions, ref.positions)
    assert np.array_equal(r.stats.hist, ref.stats.hist) and np.array_equal(r.stats.time_in, ref.stats.time_in)
