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
import signal
import sys
import threading
import time

from pwi_geom import check_int, check_real

from .resources import proc_fields, usable_cpus

__all__ = ["as_executor", "SequentialExecutor", "Runner", "check_workers", "connect", "connect_timeout",
           "default_workers",
           "die_with_parent", "executor_slots", "process_pool"]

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
    """Number of CPUs this process may use (:func:`diffusion.resources.usable_cpus`)."""
    return usable_cpus()


def check_workers(workers, name: str = "workers", *, local: bool = True) -> int | None:
    """Validate a worker count: ``None`` (the default) or an integer >= 1, at
    most ``default_workers()`` for a local pool (``local``; more processes
    than usable CPUs only slow a CPU-bound run down and cost about 120 MB
    each, so they are refused).  For an executor given by the caller (e.g. a
    dask cluster) ``workers`` only shapes the chunking and is not capped."""
    if workers is None:
        return None
    workers = check_int(workers, name)
    limit = default_workers()
    if local and not 1 <= workers <= limit:
        raise ValueError(f"{name} must be an integer in [1, {limit}] (the usable CPUs of this machine), "
                         f"got {workers!r}")
    return check_int(workers, name, 1)


# -- orphan protection -----------------------------------------------------------
_PR_SET_PDEATHSIG = 1


def _proc_start_time(pid: int):
    """Start time (clock ticks since boot) of process ``pid`` from /proc, or None;
    ``"dead"`` when the process is gone or a zombie."""
    try:
        fields = proc_fields(f"{pid}/stat")
    except FileNotFoundError:
        return "dead"
    if not fields:  # pragma: no cover - no /proc
        return None
    if fields[0] in ("Z", "X"):
        return "dead"
    return fields[19]


def _parent_alive(pid: int, start) -> bool:
    now = _proc_start_time(pid)
    if now is None:  # pragma: no cover - no /proc: signal 0 probes the pid
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True
    return now != "dead" and now == start


def _watch_parent(pid: int, start, interval: float) -> None:
    while _parent_alive(pid, start):
        time.sleep(interval)
    os._exit(70)


def die_with_parent(parent_pid: int, interval: float = 0.5) -> None:
    """Make the calling (worker) process exit when ``parent_pid`` dies.

    On Linux the kernel sends SIGKILL when the process's own parent exits
    (``prctl(PR_SET_PDEATHSIG)``, through ctypes); as the parent of a
    forkserver worker is the forkserver, not the process that owns the pool,
    a daemon thread also polls ``parent_pid`` (its /proc start time, so a
    reused pid does not count) every ``interval`` seconds and ends the process
    when it is gone.  Once its workers are gone the forkserver sees the end
    of its last client and exits too."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass
    start = _proc_start_time(parent_pid)
    if start == "dead":
        os._exit(70)
    threading.Thread(target=_watch_parent, args=(parent_pid, start, interval), daemon=True,
                     name="diffusion-parent-watchdog").start()


def _init_worker(parent_pid: int):
    """Process-pool initializer: exit with the parent, one numba / BLAS /
    OpenMP thread per worker."""
    die_with_parent(parent_pid)
    _pin_worker()


def _pin_worker():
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


def process_pool(workers: int | None = None, *, max_tasks: int | None = None) -> cf.ProcessPoolExecutor:
    """A local process pool of ``min(workers, max_tasks)`` processes
    (``workers`` default: the usable CPUs; :func:`check_workers`), each
    pinned to one thread and ending when this process dies
    (:func:`die_with_parent`)."""
    n = check_workers(workers) or default_workers()
    if max_tasks is not None:
        n = min(n, check_int(max_tasks, "max_tasks", 1))
    return cf.ProcessPoolExecutor(max_workers=n, mp_context=_context(), initializer=_init_worker,
                                  initargs=(os.getpid(),))


def as_executor(executor=None, workers: int | None = None, *, max_tasks: int | None = None) -> cf.Executor:
    """Turn ``executor`` into a :class:`concurrent.futures.Executor`.

    Parameters
    ----------
    executor : None, Executor or distributed.Client
        ``None``: a new local process pool (:func:`process_pool`: forkserver
        or spawn context, each worker pinned to one numba/BLAS thread and
        ending with this process); an Executor: returned as is; a dask
        ``distributed.Client``: ``client.get_executor()``.
    workers : int, optional
        Pool size for ``executor=None``, in ``[1, usable CPUs]`` (default:
        the usable CPUs).  Ignored otherwise.
    max_tasks : int, optional
        Number of tasks that can run at once (e.g. the chunks of a study): a
        new pool never starts more processes than that.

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
    workers = check_workers(workers, local=executor is None)
    if executor is None:
        return process_pool(workers, max_tasks=max_tasks)
    if isinstance(executor, cf.Executor):
        return executor
    get = getattr(executor, "get_executor", None)
    if callable(get) and type(executor).__name__ == "Client":
        return get()
    raise TypeError("executor must be None, a concurrent.futures.Executor or a dask "
                    f"distributed.Client, got {type(executor).__name__}")


def executor_slots(executor) -> int:
    """How many tasks ``executor`` runs at once: ``None`` the usable CPUs, a
    dask client its threads, a process or thread pool its ``max_workers``,
    other executors 1."""
    if executor is None:
        return default_workers()
    nthreads = getattr(executor, "nthreads", None)  # distributed.Client
    if callable(nthreads) and type(executor).__name__ == "Client":
        try:
            return max(1, int(sum(nthreads().values())))
        except Exception:  # noqa: BLE001 - fall back to one
            return 1
    if isinstance(executor, (cf.ProcessPoolExecutor, cf.ThreadPoolExecutor)):
        return max(1, int(executor._max_workers))  # the pools expose no public size
    return 1


class Runner:
    """Runs tasks through an executor, a bounded number in flight, with progress.

    Parameters
    ----------
    executor : None, Executor or distributed.Client
        As for :func:`as_executor`.  ``None`` with ``workers=1`` (or a single
        task) runs the tasks in this process; ``None`` otherwise starts a
        process pool of at most ``min(workers, max_tasks)`` processes, owned
        (and shut down) by the runner.
    workers : int, optional
        Local pool size (:func:`check_workers`).
    max_tasks : int, optional
        Most tasks that can ever be in flight at once (the chunks).
    progress : bool
        Show a tqdm bar of ``total`` units (``unit``, ``desc``), starting at
        ``initial``; :meth:`advance` moves it.

    Use as a context manager: on an exception (Ctrl-C included) the pending
    tasks are cancelled and an owned pool is shut down without waiting.

    Examples
    --------
    >>> with Runner(SequentialExecutor()) as run:
    ...     run.submit("a", pow, 2, 5)
    ...     run.submit("b", pow, 3, 2)
    ...     run.wait()
    [('a', 32), ('b', 9)]
    """

    def __init__(self, executor=None, workers: int | None = None, *, max_tasks: int | None = None,
                 progress: bool = False, total: int = 0, initial: int = 0, unit: str = "it",
                 desc: str | None = None):
        workers = check_workers(workers, local=executor is None)
        slots = workers or executor_slots(executor)
        if max_tasks is not None:
            slots = max(1, min(slots, int(max_tasks)))
        self.owned = False
        if executor is None and slots == 1:
            self.executor = SequentialExecutor()
        else:
            self.executor = as_executor(executor, workers, max_tasks=max_tasks)
            self.owned = executor is None
        self.slots = slots
        self.capacity = max(2, slots + 1)  # one queued task per worker keeps them busy
        self._futures: dict = {}
        self._bar = None
        if progress:
            from tqdm.auto import tqdm

            self._bar = tqdm(total=total, unit=unit, unit_scale=True, desc=desc, initial=initial)

    @property
    def in_flight(self) -> int:
        """Tasks submitted and not yet returned by :meth:`wait`."""
        return len(self._futures)

    @property
    def full(self) -> bool:
        """Whether :attr:`capacity` tasks are in flight (submit after a :meth:`wait`)."""
        return len(self._futures) >= self.capacity

    def submit(self, key, fn, /, *args) -> None:
        """Submit ``fn(*args)``; :meth:`wait` returns its result with ``key``."""
        self._futures[self.executor.submit(fn, *args)] = key

    def wait(self, on_done=None) -> list:
        """Wait until at least one task finishes and return ``[(key, result),
        ...]`` of the finished ones, in key order.  With ``on_done``,
        ``on_done(key, result)`` is called for each of them first.  If a task
        failed, its exception is raised after the successful ones were handed
        to ``on_done`` (so their results can be kept, e.g. checkpointed)."""
        if not self._futures:
            return []
        done, _ = cf.wait(list(self._futures), return_when=cf.FIRST_COMPLETED)
        out, err = [], None
        for f in sorted(done, key=lambda f: self._futures[f]):
            key = self._futures.pop(f)
            exc = f.exception()
            if exc is not None:
                err = err or exc
                continue
            out.append((key, f.result()))
            if on_done is not None:
                on_done(key, out[-1][1])
        if err is not None:
            raise err
        return out

    def advance(self, n: int) -> None:
        """Move the progress bar by ``n`` units."""
        if self._bar is not None:
            self._bar.update(n)

    def cancel(self) -> None:
        """Cancel every task not yet started."""
        for f in self._futures:
            f.cancel()
        self._futures.clear()

    def shutdown(self, wait: bool = True) -> None:
        """Close the progress bar and shut an owned pool down (``wait=False``:
        without waiting for running tasks, cancelling queued ones)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        if self.owned:
            self.owned = False
            if wait:
                self.executor.shutdown(wait=True)
            else:
                # the pool forgets its processes on shutdown: take them first
                procs = list((getattr(self.executor, "_processes", None) or {}).values())
                self.executor.shutdown(wait=False, cancel_futures=True)
                _end_workers(procs)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self.cancel()
            self.shutdown(wait=False)
        else:
            self.shutdown(wait=True)
        return False


def _end_workers(procs) -> None:
    """End the running workers of an owned process pool that was shut down
    without waiting (an interrupted run): ``shutdown(wait=False)`` only
    cancels the queued tasks, and at exit the interpreter would still wait
    for the running ones (minutes of a long block after Ctrl-C).  The pool is
    ours, so its tasks' results are not wanted; each worker gets SIGTERM,
    then SIGKILL after a second if still there."""
    from contextlib import suppress

    live = [p for p in procs if p is not None]
    for p in live:
        with suppress(OSError, ValueError):  # a worker already gone
            p.terminate()
    deadline = time.monotonic() + 1.0
    for p in live:
        with suppress(OSError, ValueError, AssertionError):  # a worker already gone
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()


class _NotScheduler(ValueError):
    """The server at a scheduler address answered, but not as a dask scheduler."""


def connect_timeout() -> float:
    """dask's connect timeout in seconds (``distributed.comm.timeouts.connect``,
    30 s by default; the environment variable
    ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT`` sets it, e.g. ``5s``)."""
    import dask.config
    from dask.utils import parse_timedelta

    return float(parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"), default="s"))


def _probe_scheduler(address: str, timeout: float, name: str) -> None:
    """Open a comm to ``address`` and read the scheduler's identity within
    ``timeout`` seconds in all (``distributed.Client`` bounds the TCP
    connection but waits for the handshake forever), then close it."""
    import asyncio

    from distributed.comm import connect as comm_connect

    async def probe():
        try:
            comm = await comm_connect(address, timeout=timeout)  # reads dask's handshake too
        except (OSError, asyncio.TimeoutError, TimeoutError):
            raise
        except (Exception, MemoryError) as exc:  # noqa: BLE001 - junk fails anywhere in dask's decoding
            raise _NotScheduler(f"{name} {address!r}: the server there is not a dask scheduler "
                                f"(its handshake is not a dask message: {type(exc).__name__})") from None
        try:
            await comm.write({"op": "identity"})
            reply = await comm.read()
        except (Exception, MemoryError) as exc:  # noqa: BLE001 - junk fails anywhere in dask's decoding
            raise _NotScheduler(f"{name} {address!r}: the server there is not a dask scheduler "
                                f"(its reply is not a dask message: {type(exc).__name__})") from None
        finally:
            comm.abort()
        if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
            raise _NotScheduler(f"{name} {address!r}: the server there is not a dask scheduler "
                                f"(it answered {type(reply).__name__} {str(reply)[:60]!r})")

    from distributed.comm.addressing import parse_address
    from distributed.comm.registry import get_backend

    try:
        get_backend(parse_address(address)[0])
    except ValueError as exc:
        raise ValueError(f"{name} {address!r}: cannot connect: {exc}") from None

    async def bounded():
        return await asyncio.wait_for(probe(), timeout)

    try:
        asyncio.run(bounded())
    except _NotScheduler:
        raise
    except (asyncio.TimeoutError, TimeoutError):
        raise ValueError(f"{name} {address!r}: no dask scheduler answered within {timeout:g} s "
                         "(nothing listens there, or another kind of server does)") from None
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f"{name} {address!r}: cannot connect: {exc}") from None


def connect(address: str, timeout: float | None = None, *, name: str = "scheduler"):
    """A dask ``distributed.Client`` for a scheduler address (needs the ``dask`` extra).

    The whole connection, handshake included, is bounded by ``timeout``
    seconds (default: :func:`connect_timeout`, dask's own setting): an
    address where no dask scheduler answers raises ValueError naming the
    address within about that time (plus the import of dask), as does a
    server that answers something else (an HTTP server, junk).  ``name``
    is the parameter named in the messages.
    """
    if not isinstance(address, str) or not address.strip():
        raise ValueError(f"{name} must be a dask scheduler address such as 'tcp://127.0.0.1:8786', "
                         f"got {address!r}")
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover
        raise ValueError(f"{name} needs dask.distributed: pip install 'tumbler[dask]'") from exc
    if timeout is None:
        timeout = connect_timeout()
    timeout = check_real(timeout, "timeout", 0.0, 3600.0, hi_open=False, what="a number of seconds",
                         shown="(0, 3600]")
    _probe_scheduler(address, timeout, name)
    try:
        return Client(address, timeout=timeout)
    except MemoryError:
        raise ValueError(f"{name} {address!r}: the server there is not a dask scheduler") from None
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f"{name} {address!r}: cannot connect: {exc}") from None
