"""Executors: run chunks locally, in a process pool, or on a dask cluster.

:func:`as_executor` turns ``None``, any :class:`concurrent.futures.Executor`
or a dask ``distributed.Client`` into an Executor (in the style of
python-adaptive's ``runner``).  Results never depend on the executor: every
tracer has its own random stream.

Examples
--------
>>> from diffusion import as_executor, SequentialExecutor
>>> ex = as_executor(SequentialExecutor())
>>> ex.submit(pow, 2, 10).result()
1024
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import sys

__all__ = ["as_executor", "SequentialExecutor", "default_workers"]

_THREAD_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class SequentialExecutor(cf.Executor):
    """Runs each submitted call at once in the calling process (for tests, debugging)."""

    def submit(self, fn, /, *args, **kwargs):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - delivered through the future
            if isinstance(exc, KeyboardInterrupt):
                raise
            fut.set_exception(exc)
        return fut

    def map(self, fn, *iterables, timeout=None, chunksize=1):
        return map(fn, *iterables)

    def shutdown(self, wait=True, *, cancel_futures=False):
        pass


def default_workers() -> int:
    """Number of CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _pin_worker():
    """Process-pool initializer: one numba / BLAS / OpenMP thread per worker."""
    for v in _THREAD_VARS:
        os.environ[v] = "1"
    try:
        import numba

        numba.set_num_threads(1)
    except Exception:  # pragma: no cover - numba always present
        pass
    try:  # pragma: no cover - optional
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass


def _worker_threads():
    """(numba threads, thread variables) of the calling process (for tests)."""
    import numba

    return numba.get_num_threads(), {v: os.environ.get(v) for v in _THREAD_VARS}


def _context():
    # fork is unsafe after the parent ran a threaded numba kernel (measured:
    # the child crashes); forkserver or spawn start clean interpreters.
    if sys.platform != "win32" and "forkserver" in mp.get_all_start_methods():
        return mp.get_context("forkserver")
    return mp.get_context("spawn")


def as_executor(executor=None, workers: int | None = None) -> cf.Executor:
    """Turn ``executor`` into a :class:`concurrent.futures.Executor`.

    Parameters
    ----------
    executor : None, Executor or distributed.Client
        ``None``: a new local process pool (forkserver or spawn context, each
        worker pinned to one numba/BLAS thread); an Executor: returned as is;
        a dask ``distributed.Client``: ``client.get_executor()``.
    workers : int, optional
        Pool size for ``executor=None`` (default: the usable CPUs).  Ignored
        otherwise.

    Returns
    -------
    concurrent.futures.Executor
        The caller owns a pool created here and should shut it down.

    Examples
    --------
    >>> ex = as_executor(None, workers=1)
    >>> ex.submit(abs, -3).result()
    3
    >>> ex.shutdown()
    """
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if executor is None:
        return cf.ProcessPoolExecutor(max_workers=workers or default_workers(),
                                      mp_context=_context(), initializer=_pin_worker)
    if isinstance(executor, cf.Executor):
        return executor
    get = getattr(executor, "get_executor", None)
    if callable(get) and type(executor).__name__ == "Client":
        return get()
    raise TypeError("executor must be None, a concurrent.futures.Executor or a dask "
                    f"distributed.Client, got {type(executor).__name__}")


def connect(address: str, timeout: float = 20.0):
    """A dask ``distributed.Client`` for a scheduler address (needs the ``dask`` extra)."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover
        raise ValueError("--scheduler needs dask.distributed: pip install 'tumbler[dask]'") from exc
    try:
        return Client(address, timeout=timeout)
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f"--scheduler: cannot connect to {address!r}: {exc}") from None
