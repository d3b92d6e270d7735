"""One computation at a time, in a worker process that a cancel can stop.

The explorer's server owns one :class:`Runner`.  Every computation asked by
any page (any tab, any session) goes through it: one runs at a time in a
single worker process, the others wait in a short queue (a full queue refuses
a new one, with a message shown in the page).  A new request from the same
page replaces that page's waiting or running one.  Every page shows the
server's state (:meth:`Runner.state`: the computation running, how many
wait), so a tab sees that another tab's computation runs before its own.
Cancelling a running computation kills its worker process (``SIGKILL``; the exact searches cannot
be interrupted otherwise) and starts a fresh one, so nothing of it keeps
running.  The worker calls :func:`diffusion.executor.die_with_parent`, so it
never outlives the server (even one killed hard, even while paused), and
ignores Ctrl-C, which the server handles.

The tasks (:data:`tumbler.explore.tasks.TASKS`) receive only validated plain
values (angle texts, integers, floats, choices) and report progress and
partial results through a callback.
"""

from __future__ import annotations

import collections
import contextlib
import itertools
import multiprocessing as mp
import os
import signal
import threading
import time

__all__ = ["Runner", "Job", "QUEUE_LIMIT"]

#: computations that may wait behind the running one (beyond this, a request is refused)
QUEUE_LIMIT = 4

_ids = itertools.count(1)


class Job:
    """One requested computation and what is known of it (read under the runner's lock)."""

    def __init__(self, owner, kind: str, params: dict):
        self.id = next(_ids)
        self.owner = owner
        self.kind = kind
        self.params = dict(params)
        self.state = "queued"  # queued, running, done, error, cancelled, refused
        self.progress = 0.0
        self.text = "queued"
        self.partial: dict = {}
        self.result = None
        self.error = None
        self.pid = None
        self.t_submit = time.monotonic()
        self.t_start = None
        self.t_end = None
        self.cancel_requested = False

    @property
    def finished(self) -> bool:
        return self.state in ("done", "error", "cancelled", "refused")

    def __repr__(self):
        return f"Job({self.id}, {self.kind}, {self.state})"


def _worker_main(conn, parent_pid: int, warm: bool) -> None:
    """The worker process: run tasks sent on ``conn`` one after the other.

    It first makes sure it ends with the server and says so (``armed``: from
    then on it may be paused), then waits for ``go`` before its imports and
    warm-up (a spare gets it only while nothing runs), says ``ready``, and
    serves."""
    from diffusion.executor import die_with_parent

    die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group; the server ends us
    conn.send(("armed",))
    try:
        if conn.recv() != "go":
            return
    except (EOFError, OSError):
        return
    import matplotlib

    matplotlib.use("Agg")
    from .tasks import TASKS, warm_up

    if warm:
        with contextlib.suppress(Exception):  # a failed warm-up only costs time later
            warm_up()
    conn.send(("ready",))
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        job_id, kind, params = msg

        def report(fraction, text, partial=None, _id=job_id):
            conn.send(("progress", _id, float(fraction), str(text), partial))

        try:
            result = TASKS[kind](params, report)
        except MemoryError:
            conn.send(("error", job_id, "not enough memory for these limits; reduce them"))
        except Exception as exc:  # noqa: BLE001 - shown in the page as one line
            text = str(exc).strip().splitlines()
            conn.send(("error", job_id, text[0] if text else type(exc).__name__))
        else:
            conn.send(("done", job_id, result))


class Runner:
    """The server's single worker and its queue (see the module docstring).

    A second, idle worker is kept started so that a cancelled computation's
    replacement is ready at once; it only computes after the first one was
    stopped, so one computation at a time still holds.  It is started, and
    told to warm up, only while nothing runs, and is paused (``SIGSTOP``)
    whenever a computation starts, until the server is idle again or it
    replaces the worker (``SIGCONT``): no two processes of the server compute
    at once (but for a new spare's interpreter start, which is not paused: it
    has not yet armed its end with the server).

    Parameters
    ----------
    warm : bool
        Have each new worker run a tiny computation first (imports, compiled
        kernels), so the first click is fast.
    """

    def __init__(self, warm: bool = True):
        self._warm = warm
        self._lock = threading.Condition()
        self._queue: collections.deque[Job] = collections.deque()
        self._current: Job | None = None
        self._proc = None
        self._conn = None
        self._spare = None  # a started (warm) worker that replaces a killed one at once
        self._spare_armed = False  # the spare said it ends with the server (it may be paused from then on)
        self._spare_go = False  # the spare was told to import and warm up
        self._spare_paused = False  # the spare is stopped (SIGSTOP) while a computation runs
        self._ready = False  # the worker has warmed up (the spare starts only then, when idle)
        self._stopped = False
        # spawn (a clean interpreter, safe beside the server's threads), not forkserver: each worker is the
        # server's own child, so the kernel's parent-death signal (SIGKILL, die_with_parent) ends it when
        # the server is killed hard, even a spare paused by SIGSTOP, whose watchdog thread cannot run (a
        # forkserver outlives the server while it has a child, and so would a paused spare)
        self._ctx = mp.get_context("spawn")
        self.killed_pids: list[int] = []
        self._start_worker()
        self._thread = threading.Thread(target=self._loop, name="tumbler-explore-runner", daemon=True)
        self._thread.start()

    # -- public ---------------------------------------------------------------
    @property
    def worker_pid(self) -> int | None:
        p = self._proc
        return None if p is None else p.pid

    @property
    def spare_pid(self) -> int | None:
        """The spare worker's process id (None while there is none)."""
        sp = self._spare
        return None if sp is None else sp[0].pid

    def submit(self, owner, kind: str, params: dict) -> Job:
        """Queue a computation; the owner's earlier one is cancelled.  A full
        queue gives a job in state ``refused`` (with its message)."""
        from .tasks import TASKS

        if kind not in TASKS:
            raise ValueError(f"unknown computation {kind!r}")
        job = Job(owner, kind, params)
        with self._lock:
            for old in list(self._queue):
                if old.owner == owner:
                    self._queue.remove(old)
                    self._finish(old, "cancelled", text="replaced by a new request")
            cur = self._current
            if cur is not None and cur.owner == owner and not cur.finished:
                cur.cancel_requested = True
            if self._stopped:
                self._finish(job, "refused", text="the server is stopping")
            elif len(self._queue) >= QUEUE_LIMIT:
                self._finish(job, "refused", text=f"the server is busy ({len(self._queue)} computations are "
                                                  "waiting, one runs at a time); try again shortly")
            else:
                self._queue.append(job)
                self._lock.notify_all()
        return job

    def cancel(self, job: Job) -> None:
        """Cancel a waiting job, or kill the worker running it."""
        with self._lock:
            if job in self._queue:
                self._queue.remove(job)
                self._finish(job, "cancelled", text="cancelled")
            elif job is self._current and not job.finished:
                job.cancel_requested = True
                self._lock.notify_all()

    def state(self) -> dict:
        """The server-wide state every page shows: ``running`` (the id of the
        computation running, or None), ``pid`` (the worker process running it,
        or the idle worker's), ``waiting`` (how many wait behind it)."""
        with self._lock:
            cur = self._current
            busy = cur is not None and not cur.finished
            return {"running": cur.id if busy else None, "pid": cur.pid if busy else self.worker_pid,
                    "waiting": len(self._queue)}

    def position(self, job: Job) -> int:
        """How many computations run or wait before ``job`` (0: it runs)."""
        with self._lock:
            if job is self._current:
                return 0
            try:
                return self._queue.index(job) + (1 if self._current is not None else 0)
            except ValueError:
                return 0

    def snapshot(self, job: Job) -> dict:
        with self._lock:
            return {"id": job.id, "kind": job.kind, "state": job.state, "progress": job.progress,
                    "text": job.text, "partial": dict(job.partial), "result": job.result, "error": job.error,
                    "pid": job.pid, "ahead": self.position(job) if job.state == "queued" else 0,
                    "seconds": (None if job.t_start is None else (job.t_end or time.monotonic()) - job.t_start),
                    "t_start": job.t_start, "t_end": job.t_end}

    def shutdown(self) -> None:
        """Cancel everything and end the worker (idempotent)."""
        with self._lock:
            self._stopped = True
            for job in self._queue:
                self._finish(job, "cancelled", text="the server stopped")
            self._queue.clear()
            if self._current is not None:
                self._current.cancel_requested = True
            self._lock.notify_all()
        self._thread.join(10)
        self._kill_worker(spare=True)

    # -- internals --------------------------------------------------------------
    def _finish(self, job, state, text=None, result=None, error=None):
        job.state = state
        job.t_end = time.monotonic()
        if text is not None:
            job.text = text
        if result is not None:
            job.result = result
            job.progress = 1.0
        if error is not None:
            job.error = error

    def _spawn(self):
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_main, args=(child, os.getpid(), self._warm),
                                 name="tumbler-explore-worker", daemon=True)
        proc.start()
        child.close()
        return proc, parent

    def _new_spare(self):
        self._spare = self._spawn()
        self._spare_armed = self._spare_go = self._spare_paused = False

    def _start_worker(self):
        """The spare worker becomes the worker (a new one if it died); a new
        spare starts later, once the worker is warm and nothing runs."""
        spare, self._spare = self._spare, None
        if spare is not None and spare[0].is_alive():
            self._resume_spare(spare)
            self._proc, self._conn = spare
            go = not self._spare_go
        else:
            if spare is not None:
                self._end(*spare)
            self._proc, self._conn = self._spawn()
            go = True
        self._spare_armed = self._spare_go = self._spare_paused = False
        self._ready = False
        if go:
            with contextlib.suppress(OSError):
                self._conn.send("go")

    def _spare_says_armed(self) -> bool:
        """Whether the spare has armed its end with the server (read without waiting)."""
        if self._spare is not None and not self._spare_armed:
            conn = self._spare[1]
            with contextlib.suppress(OSError, EOFError):  # a dead spare is replaced later
                while conn.poll(0):
                    if conn.recv() == ("armed",):
                        self._spare_armed = True
        return self._spare_armed

    def _pause_spare(self):
        """Stop the spare (a computation starts): it neither warms up nor runs
        meanwhile.  One that has not armed its end with the server yet is left
        to start (it then waits for ``go``, which comes only while nothing runs)."""
        if self._spare is not None and not self._spare_paused and self._spare_says_armed():
            with contextlib.suppress(ProcessLookupError):
                os.kill(self._spare[0].pid, signal.SIGSTOP)
            self._spare_paused = True

    def _resume_spare(self, spare=None):
        spare = self._spare if spare is None else spare
        if spare is not None and self._spare_paused:
            with contextlib.suppress(ProcessLookupError):
                os.kill(spare[0].pid, signal.SIGCONT)
        self._spare_paused = False

    def _end(self, proc, conn):
        if proc.is_alive():
            proc.kill()
        proc.join(10)
        self.killed_pids.append(proc.pid)
        with contextlib.suppress(OSError):
            conn.close()

    def _kill_worker(self, spare: bool = False):
        if spare and self._spare is not None:
            self._end(*self._spare)  # SIGKILL ends a paused process too
            self._spare, self._spare_paused = None, False
        proc, conn = self._proc, self._conn
        self._proc = self._conn = None
        if proc is not None:
            self._end(proc, conn)

    def _loop(self):
        while True:
            with self._lock:
                while not self._queue and not self._stopped:
                    self._idle()
                    self._lock.wait(0.2)
                if self._stopped:
                    return
                job = self._queue.popleft()
                if self._proc is None or not self._proc.is_alive():
                    self._kill_worker()
                    self._start_worker()
                self._pause_spare()
                self._current = job
                job.state, job.text, job.t_start, job.pid = "running", "starting", time.monotonic(), self._proc.pid
                conn = self._conn
            try:
                conn.send((job.id, job.kind, job.params))
                self._follow(job, conn)
            finally:
                with self._lock:
                    self._current = None

    def _idle(self):
        """While nothing runs: the spare goes on (if paused); note when the
        worker is warm, then start the spare, and once it has armed its end
        with the server, tell it to warm up."""
        self._resume_spare()
        conn = self._conn
        if not self._ready and conn is not None:
            try:
                while conn.poll(0):
                    if conn.recv()[0] == "ready":
                        self._ready = True
            except (OSError, EOFError):
                return
        if self._ready and self._spare is None and not self._stopped:
            self._new_spare()
        if self._spare is not None and not self._spare_go and self._spare_says_armed():
            with contextlib.suppress(OSError):
                self._spare[1].send("go")
            self._spare_go = True

    def _follow(self, job, conn):
        while True:
            if job.cancel_requested:
                self._kill_worker()
                with self._lock:
                    self._finish(job, "cancelled", text="cancelled; its worker process was stopped")
                    stopped = self._stopped
                if not stopped:
                    self._start_worker()
                return
            try:
                ready = conn.poll(0.05)
            except (OSError, EOFError):
                ready = False
            if ready:
                try:
                    msg = conn.recv()
                except (EOFError, OSError):
                    msg = None
                if msg is not None:
                    kind = msg[0]
                    with self._lock:
                        if kind == "ready":
                            self._ready = True
                        elif kind == "progress":
                            job.progress, job.text = msg[2], msg[3]
                            if msg[4]:
                                job.partial.update(msg[4])
                        elif kind == "done":
                            self._finish(job, "done", text="done", result=msg[2])
                            return
                        elif kind == "error":
                            self._finish(job, "error", text=msg[2], error=msg[2])
                            return
                    continue
            if self._proc is None or not self._proc.is_alive():
                self._kill_worker()
                with self._lock:
                    self._finish(job, "error", text="the worker process ended unexpectedly (out of memory?); "
                                                    "a new one was started", error="worker died")
                self._start_worker()
                return
