"""njit_variant keeps one on-disk cache entry per option set.

With plain ``numba.njit(parallel=...)(f)`` and ``cache=True`` the serial and
parallel variants share a cache entry: a process that finds the serial
variant cached runs the "parallel" kernel on one thread.  Checked by thread
ids seen inside a prange loop, in two fresh processes sharing a cache dir.
"""

import os
import subprocess
import sys
import textwrap

MODULE = textwrap.dedent('''
    import numpy as np
    import numba
    from pwi_geom import njit_variant

    def ids(n):
        out = np.empty(n, np.int64)
        for i in numba.prange(n):
            x = 0.0
            for k in range(20000):
                x += (i * k) % 7
            out[i] = numba.get_thread_id() + 0 * int(x)
        return out

    def build(parallel, variant):
        if variant:
            return njit_variant(ids, parallel=parallel, cache=True)
        return numba.njit(parallel=parallel, cache=True)(ids)
''')

SCRIPT = textwrap.dedent('''
    import sys, numpy as np
    sys.path.insert(0, sys.argv[1])
    import kmod
    variant = sys.argv[2] == "1"
    if sys.argv[3] == "serial-first":
        kmod.build(False, variant)(8)
    f = kmod.build(True, variant)
    print(len(set(f(2000).tolist())))
''')


def _run(tmp_path, variant, order):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NUMBA_NUM_THREADS="2")
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path), "1" if variant else "0", order],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return int(r.stdout.strip().splitlines()[-1])


def test_parallel_variant_runs_parallel_after_serial_was_cached(tmp_path):
    (tmp_path / "kmod.py").write_text(MODULE)
    _run(tmp_path, True, "serial-first")          # fills the cache with both variants
    assert _run(tmp_path, True, "parallel-only") == 2   # loaded from cache, still parallel
