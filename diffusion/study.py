"""Monte Carlo residence-time studies: ensembles, sweeps, virtual experiments.

An ensemble of tracers is split into chunks of consecutive tracer indices;
each chunk runs every iteration (:class:`~diffusion.StochasticModel`), labels
the tracers after each iteration with a :class:`~diffusion.RegionSet` and
keeps the sojourn bookkeeping (:mod:`diffusion.sojourns`).  Chunks run
through any executor (:func:`~diffusion.as_executor`) and can be
checkpointed (:class:`~diffusion.Checkpoint`); the merged result is
identical whatever the chunking, the executor or interruptions.

Examples
--------
>>> from pwi_geom import Protocol
>>> from diffusion import DiscRegion, run_study, SequentialExecutor
>>> isl = [DiscRegion([0, -1, 0], 0.3, 1, "A")]
>>> res = run_study(Protocol(57, 57), 0.0, isl, tracers=20, iterations=30, seed=3,
...                 executor=SequentialExecutor(), progress=False)
>>> res.stats.time_in.shape
(20, 1)
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np
from pwi_geom import renamed

from flowing_layer import check_eps
from pwi_geom import check_int, check_real

from .resources import check_memory, check_time

from .langevin import (DEFAULT_DIAMETER, StochasticModel, TracerState, check_diameter,
                       check_positions, check_seed)
from .membership import RegionSet, region_disc
from .sojourns import SojournRecorder, SojournStats

__all__ = ["run_study", "StudyResult", "default_regions", "seed_positions", "scaling_study",
           "fit_power_law", "virtual_experiment", "estimate_resources", "check_resources",
           "SECONDS_PER_TRACER_ITERATION"]

def _posint(x, name, lo=1):
    return check_int(x, name, lo)


def default_regions(protocol, eps: float, *, max_period: int = 4, min_area: float = 0.01, tubes: bool = True):
    """Islands of a protocol: ``pwi_geom`` cells (eps = 0) or the elliptic
    ``flowing_layer`` islands (eps > 0, ``find_islands`` with its defaults:
    section sphere r = 0.9) of period ``<= max_period`` and area
    ``>= min_area`` steradians.

    For eps > 0 with ``tubes`` (default) each island is followed through the
    ball (``flowing_layer.island_tube``), so membership uses its cross-section
    at the tracer's radius; without, the cone through its section at 0.9.
    (At eps = 0 the cells are cones: the PWI acts on directions only.)"""
    eps = check_eps(eps)
    _posint(max_period, "max_period")
    min_area = check_real(min_area, "min_area", 0.0, lo_open=False, what="a finite number of steradians",
                          shown="[0, inf)")
    if eps == 0:
        from pwi_geom import find_cells

        cells = find_cells(protocol, max_period=max_period, min_area=min_area)
        return [c for c in cells if c.area_sr >= min_area]
    from flowing_layer import find_islands, island_tube

    isl = [i for i in find_islands(protocol, eps, max_period=max_period)
           if i.kind == "elliptic" and i.area_sr >= min_area]
    if tubes:
        isl = [island_tube(protocol, eps, i) for i in isl]
    return isl


def _seed_rng(seed):
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0xFFFFFFFF, 0)))


def _uniform_cap(rng, c, rho, n):
    """n uniform points in the spherical cap about unit ``c`` of angular radius ``rho``."""
    c = np.asarray(c, float)
    a = np.cross(c, [0.0, 1.0, 0.0] if abs(c[1]) < 0.9 else [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(c, a)
    cosr = rng.uniform(math.cos(rho), 1.0, n)
    phi = rng.uniform(0, 2 * math.pi, n)
    s = np.sqrt(np.maximum(0.0, 1 - cosr * cosr))
    return cosr[:, None] * c + s[:, None] * (np.cos(phi)[:, None] * a + np.sin(phi)[:, None] * b)


def _uniform_hemisphere(rng, n):
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[:, 1] = -np.abs(v[:, 1])
    return v


@renamed(n="tracers")
@renamed(shell="radius")
def seed_positions(regions, tracers: int, seed: int, *, where="islands", radius: float = 0.9):
    """Initial positions (n, 3) on the shell of radius ``shell``.

    ``where="islands"``: tracer ``i`` uniform in member ``i mod M`` of the
    regions (by rejection from a covering cap or the hemisphere);
    ``"everywhere"``: uniform on the lower hemisphere of the shell; an
    array (3,) or (n, 3): those positions.  Deterministic in ``seed``.
    """
    shell = radius
    n = tracers
    n = _posint(n, "tracers")
    if not (isinstance(shell, (int, float)) and 0 < shell <= 1):
        raise ValueError(f"radius (the tracers' shell, units of R) must be in (0, 1], got {shell!r}")
    rng = _seed_rng(seed)
    if isinstance(where, str):
        if where == "everywhere":
            return shell * _uniform_hemisphere(rng, n)
        if where != "islands":
            raise ValueError(f"where must be 'islands', 'everywhere' or positions, got {where!r}")
        regs = list(regions.regions if isinstance(regions, RegionSet) else regions)
        if not regs:
            raise ValueError("where='islands' needs at least one region")
        out = np.empty((n, 3))
        for m, r in enumerate(regs):
            idx = np.arange(m, n, len(regs))
            need = len(idx)
            if need == 0:
                continue
            got = []
            disc = region_disc(r)
            tries = 0
            while need > 0:
                k = max(64, 4 * need)
                cand = _uniform_cap(rng, *disc, k) if disc is not None else _uniform_hemisphere(rng, 16 * k)
                cand = cand[cand[:, 1] <= 0]
                cand = cand[np.asarray(r.contains(shell * cand), bool)]
                got.append(cand[:need])
                need -= len(got[-1])
                tries += 1
                if tries > 200:
                    raise ValueError(f"could not sample points inside region {m} (is it empty?)")
            out[idx] = np.concatenate(got)[: len(idx)]
        return shell * out
    pos = np.array(where, dtype=float)
    if pos.shape == (3,):
        pos = np.repeat(pos[None, :], n, axis=0)
    if pos.shape != (n, 3):
        raise ValueError(f"positions must have shape (3,) or ({n}, 3), got {pos.shape}")
    return pos


@dataclass
class StudyResult:
    """Result of :func:`run_study`.

    Attributes
    ----------
    stats : SojournStats
    positions : ndarray (n, 3)  -- final positions
    passes : ndarray (n,)  -- layer passes (kicks) per tracer
    labels : ndarray (n, N + 1) of int16 or None  -- member labels, if recorded
    params : dict
    regions : RegionSet
    """

    stats: SojournStats
    positions: np.ndarray
    passes: np.ndarray
    labels: np.ndarray | None
    params: dict
    regions: RegionSet
    extra: dict = field(default_factory=dict)

    def summary(self, kind: str | None = None) -> list[dict]:
        """Per island set statistics (:meth:`SojournStats.summary` on the
        tracers' shell, so ``size_R`` is in units of R there), with
        ``orbit``, ``members`` and ``diffusive_estimate``, ``(size_R /
        diameter)^2`` iterations (infinite, ``null`` in JSON, for
        ``diameter = 0``: no diffusion, no exit).  Default ``kind``:
        "initial" when tracers were seeded in the islands, else "all"."""
        if kind is None:
            kind = "initial" if self.params.get("where") == "islands" else "all"
        out = self.stats.summary(kind, radius=self.params.get("radius", 1.0))
        dia = self.params["diameter"]
        for d, desc in zip(out, self.regions.describe()):
            d["orbit"] = desc["orbit"]
            d["members"] = desc["members"]
            d["diffusive_estimate"] = (d["size_R"] / dia) ** 2 if dia > 0 else float("inf")
        return out

    def to_dict(self) -> dict:
        """Strict-JSON-able summary (the CLI's ``--json``): the run's
        parameters, ``passes_per_iteration`` and ``islands`` (:meth:`summary`).
        Non-finite values are ``None`` (``null``): ``mean_residence``, the
        upper ``ci95`` bound and ``diffusive_estimate`` when unbounded (no
        exit observed, or ``diameter = 0``), ``escape_rate`` and
        ``mean_per_visit`` when undefined (no sojourn, no visit), ``size_R``
        of a region of undefined size."""
        from pwi_geom import json_value

        p = self.params
        return json_value({"protocol": p["protocol_dict"], "eps": p["eps"], "diameter": p["diameter"],
                           "seed": p["seed"], "tracers": p["tracers"], "iterations": p["iterations"],
                           "radial": p["radial"], "radius": p["radius"], "where": p["where"],
                           "passes_per_iteration": float(self.passes.mean() / max(p["iterations"], 1)),
                           "islands": self.summary()})


def advance_and_observe(model, state, regions, recorder, n_iter, labels=None, fused=True):
    """Advance ``state`` by ``n_iter`` iterations, observing the member labels
    after each one with ``recorder``; ``labels[:, t]`` (t = recorder time)
    are filled if given.  eps = 0 with disc regions runs one compiled pass
    per tracer (``fused``, :meth:`StochasticModel.advance_observed`);
    otherwise iteration by iteration.  Both give identical results (tested)."""
    if fused and model.eps == 0 and regions.all_discs and n_iter > 0:
        model.advance_observed(state, regions, recorder, n_iter, labels)
        return
    t0 = recorder.t
    for t in range(1, n_iter + 1):
        model.advance(state, 1)
        lab = regions.classify(state.positions)
        recorder.observe(lab)
        if labels is not None:
            labels[:, t0 + t] = lab


def _run_chunk(task):
    """Worker: run tracers ``start..stop`` from iteration ``t0`` to ``t1``
    (top level, picklable).  ``init`` is the initial positions (``t0 = 0``) or
    the state returned by the previous block; returns the new state."""
    (protocol, model_kw, regions, start, stop, init, seed, n_iter, t0, t1, record) = task
    model = StochasticModel(protocol, **model_kw)
    n = stop - start
    rec = SojournRecorder(regions, n, n_iter)
    if t0 == 0:
        st = TracerState.at(init, seed=seed, start=start)
        labels = np.empty((n, t1 + 1), np.int16) if record else None
        lab = regions.classify(st.positions)
        rec.observe(lab)
        if record:
            labels[:, 0] = lab
    else:
        st = TracerState.from_arrays(init)
        rec.load_arrays(init)
        if int(init["bk_t"]) != t0 or st.iteration != t0:
            raise ValueError(f"chunk {start}-{stop}: state is at iteration {st.iteration}, expected {t0}")
        labels = None
        if record:
            labels = np.empty((n, t1 + 1), np.int16)
            labels[:, : t0 + 1] = init["labels"]
    advance_and_observe(model, st, regions, rec, t1 - t0, labels)
    out = {**st.arrays(), **rec.arrays()}
    if record:
        out["labels"] = labels
    return out


def _chunk_stats(regions, n_iter, out):
    rec = SojournRecorder(regions, out["positions"].shape[0], n_iter)
    rec.load_arrays(out)
    return rec.result()


def _chunks(n, chunk_size):
    return [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]


# -- resources ---------------------------------------------------------------------
SECONDS_PER_TRACER_ITERATION = {"pwi_discs": 7e-7, "pwi": 3e-6, "flowing_layer": 7e-6}
"""Cost of one tracer-iteration on one core, measured on the development
machine (2 cores shared, load about 10): eps = 0 with disc islands (one fused
compiled pass; ``bench/bench_diffusion.py``: 1.1e6 per second), eps = 0 with
other regions (iteration by iteration: 2.9e5 per second) and eps = 0.15 with
island tubes (1.0e5 per second), rounded towards faster so that only runs
that are surely absurd are refused.  Used to refuse runs estimated at over
:data:`MAX_SECONDS` unless ``confirm=True``."""

_WORKER_BYTES = 150e6  # one local worker process (interpreter, numpy, numba, kernels)


@renamed(n_tracers="tracers")
@renamed(n_iter="iterations")
def estimate_resources(tracers: int, iterations: int, n_sets: int, *, record: bool, n_chunks: int,
                       workers: int, processes: int, kind: str) -> dict:
    """Peak memory (bytes) and run time (seconds) of a study, estimated before
    anything is allocated.

    Memory: per tracer its state and bookkeeping (~ ``200 + 48 S`` bytes, held
    up to three times: chunk results, merge, result), recorded labels
    (``2 (N + 1)`` bytes per tracer, three times), the length histograms of
    every chunk (``2 S min(N + 2, 65536)`` int64 each, twice) and
    ``processes`` new local worker processes.  Time: ``n_tracers * n_iter``
    tracer-iterations at :data:`SECONDS_PER_TRACER_ITERATION` ``[kind]``,
    shared by ``workers`` tasks running at once."""
    n_iter = iterations
    n_tracers = tracers
    from .sojourns import HIST_CAP

    per_tracer = 200.0 + 48.0 * n_sets + (2.0 * (n_iter + 1) if record else 0.0)
    hist = 2.0 * n_sets * min(n_iter + 2, HIST_CAP) * 8.0 * 2 * n_chunks
    mem = 3.0 * per_tracer * n_tracers + hist + _WORKER_BYTES * processes
    secs = float(n_tracers) * float(n_iter) * SECONDS_PER_TRACER_ITERATION[kind] / max(1, workers)
    return {"memory_bytes": mem, "seconds": secs}


def check_resources(est: dict, *, confirm: bool, what: str = "run_study", how: str = "pass confirm=True") -> None:
    """Refuse (``ValueError``) a run whose estimated peak memory exceeds the
    available memory, or whose estimated time exceeds :data:`MAX_SECONDS`
    unless ``confirm``."""
    check_memory(est["memory_bytes"], what, "use fewer tracers or iterations (or record=False)")
    check_time(est["seconds"], what, confirm=confirm, how=how)


# -- run_study ---------------------------------------------------------------------
@dataclass
class _Plan:
    """Everything a study's chunks need, fixed before any work starts."""

    protocol: object
    model_kw: dict
    regions: RegionSet
    positions: np.ndarray
    chunks: list
    chunk_size: int
    iter_block: int
    n_iter: int
    seed: int
    record: bool
    params: dict

    def task(self, chunk, state):
        """The :func:`_run_chunk` argument for the next block of ``chunk``."""
        a, b = chunk
        t0 = int(state["iteration"]) if state is not None else 0
        t1 = min(self.n_iter, t0 + self.iter_block)
        init = state if state is not None else self.positions[a:b]
        return (self.protocol, self.model_kw, self.regions, a, b, init, self.seed, self.n_iter, t0, t1,
                self.record), t1 - t0


def _check_protocol(protocol):
    from pwi_geom import check_protocol

    check_protocol(protocol)


def _plan(protocol, eps, regions, *, diameter, n_tracers, n_iter, seed, where, shell, radial, executor,
          workers, chunk_size, checkpoint, record, max_period, min_area, substeps, interface, iter_block,
          confirm):
    from .checkpoint import Checkpoint
    from .executor import check_workers, executor_slots

    _check_protocol(protocol)
    eps = check_eps(eps)
    diameter = check_diameter(diameter)
    n_tracers = _posint(n_tracers, "tracers")
    n_iter = _posint(n_iter, "iterations", 1)
    seed = check_seed(seed)
    workers = check_workers(workers, local=executor is None)
    if checkpoint is not None and not isinstance(checkpoint, (str, os.PathLike)):
        raise TypeError(f"checkpoint must be a directory path, got {type(checkpoint).__name__}")
    model = StochasticModel(protocol, eps, diameter, radial=radial, substeps=substeps, interface=interface)
    model_kw = {"eps": eps, "diameter": diameter, "radial": model.radial, "substeps": substeps,
                "interface": interface}
    if regions is None:
        regions = default_regions(protocol, eps, max_period=max_period, min_area=min_area)
        if not regions and isinstance(where, str) and where == "islands":
            raise ValueError(f"where='islands': no island of period <= {max_period} has an area of at least "
                             f"min_area = {min_area} sr; lower min_area, raise max_period or seed "
                             "where='everywhere'")
    if not isinstance(regions, RegionSet):
        regions = RegionSet(regions, mapper=model.map_deterministic)
    nw = workers or executor_slots(executor)
    if checkpoint is not None and (chunk_size is None or iter_block is None):
        # resuming: keep the stored chunking (results do not depend on it, but
        # the chunk files do), so a run resumes with other workers or machines
        stored = Checkpoint.stored_manifest(checkpoint)
        if stored is not None:
            if chunk_size is None and isinstance(stored.get("chunk_size"), int):
                chunk_size = stored["chunk_size"]
            if iter_block is None and isinstance(stored.get("iter_block"), int):
                iter_block = stored["iter_block"]
    if chunk_size is None:
        chunk_size = max(1, min(8192, -(-n_tracers // (4 * nw))))
    chunk_size = _posint(chunk_size, "chunk_size")
    chunks = _chunks(n_tracers, chunk_size)
    if iter_block is None:
        iter_block = max(1, int(2e7 // chunk_size))
    iter_block = _posint(iter_block, "iter_block")
    kind = "flowing_layer" if eps > 0 else ("pwi_discs" if regions.all_discs else "pwi")
    at_once = max(1, min(nw, len(chunks)))
    est = estimate_resources(n_tracers, n_iter, regions.n_sets, record=bool(record), n_chunks=len(chunks),
                             workers=at_once, processes=at_once if executor is None and at_once > 1 else 0,
                             kind=kind)
    check_resources(est, confirm=confirm)
    positions = seed_positions(regions, n_tracers, seed, where=where, radius=shell)
    check_positions(positions)
    params = {"protocol": repr(protocol), "protocol_dict": protocol.to_dict(), "eps": eps,
              "diameter": diameter, "seed": seed, "tracers": n_tracers, "iterations": n_iter,
              "where": where if isinstance(where, str) else "positions", "radius": shell,
              "radial": model.radial, "substeps": substeps, "interface": interface,
              "regions": regions.describe(), "record": bool(record)}
    return _Plan(protocol, model_kw, regions, positions, chunks, chunk_size, iter_block, n_iter, seed,
                 bool(record), params)


#: keys of a checkpoint's manifest renamed in tumbler 0.2 (old: new); an older checkpoint resumes
MANIFEST_RENAMES = {"n_tracers": "tracers", "n_iter": "iterations", "shell": "radius"}


def _manifest_by_value(manifest: dict) -> dict:
    """A checkpoint manifest as compared with another: the protocol by exact value
    (a :class:`pwi_geom.Protocol` from ``protocol_dict``, in place of its text), so
    that a run of ``acos(1/2)`` (or ``acos(2/6)``) resumes as the run of ``60``
    (``acos(1/3)``), as ``57.0`` does as ``57``."""
    from pwi_geom import Protocol

    pd = manifest.get("protocol_dict")
    try:
        prot = Protocol(pd["theta_z"], pd["theta_x"], pd["axis_angle"], pd["sense"])
    except (KeyError, TypeError, ValueError, ArithmeticError):
        return manifest  # not a protocol this version reads: compared as written
    out = {k: v for k, v in manifest.items() if k != "protocol_dict"}
    out["protocol"] = prot
    return out


def _open_checkpoint(plan, checkpoint):
    from .checkpoint import Checkpoint

    if checkpoint is None:
        return None, {}
    man = dict(plan.params)
    man["chunk_size"] = plan.chunk_size
    man["iter_block"] = plan.iter_block
    man["positions_sum"] = repr(float(np.sum(plan.positions)))
    ck = Checkpoint(checkpoint, man, old_keys=MANIFEST_RENAMES, compare_as=_manifest_by_value)
    return ck, {c: ck.load(*c) for c in plan.chunks if ck.has(*c)}


def _execute(plan, state, ck, runner):
    """Run every chunk to ``plan.n_iter`` through ``runner``, a chain of
    blocks per chunk (started chunks first); each finished block is stored
    in ``state`` and checkpointed."""
    ready = [c for c in plan.chunks if c not in state or int(state[c]["iteration"]) < plan.n_iter]
    blocks = {}

    def finished(c, out):
        if ck is not None:
            ck.save(*c, out)
        state[c] = out
        runner.advance((c[1] - c[0]) * blocks.pop(c))
        if int(out["iteration"]) < plan.n_iter:
            ready.insert(0, c)  # finish started chunks first

    while ready or runner.in_flight:
        while ready and not runner.full:
            c = ready.pop(0)
            task, blocks[c] = plan.task(c, state.get(c))
            runner.submit(c, _run_chunk, task)
        runner.wait(finished)


def _merge(plan, state) -> "StudyResult":
    parts = [state[c] for c in plan.chunks]
    stats = SojournStats.merge([_chunk_stats(plan.regions, plan.n_iter, p) for p in parts])
    cat = lambda k: np.concatenate([p[k] for p in parts], axis=0)
    labels = cat("labels") if plan.record else None
    return StudyResult(stats, cat("positions"), cat("passes"), labels, plan.params, plan.regions)


@renamed(shell="radius")
@renamed(n_tracers="tracers")
@renamed(n_iter="iterations")
def run_study(protocol, eps: float = 0.0, regions=None, *, diameter: float = DEFAULT_DIAMETER,
              tracers: int = 1000, iterations: int = 500, seed: int = 0, where="islands",
              radius: float = 0.9, radial: str | None = None, executor=None, workers: int | None = None,
              chunk_size: int | None = None, checkpoint=None, record: bool = False,
              progress: bool = True, max_period: int = 4, min_area: float = 0.01,
              substeps: int = 4, interface: str = "paper", iter_block: int | None = None,
              confirm: bool = False) -> StudyResult:
    """Run an ensemble of tracers and record their sojourns in the islands.

    Parameters
    ----------
    protocol : pwi_geom.Protocol
    eps : float
        Layer thickness (0: PWI).
    regions : list of pwi_geom.Region or RegionSet, optional
        Default: :func:`default_regions` (``max_period``, ``min_area``).
    diameter : float
        rms displacement per layer pass (units of R), in ``[0, 0.25]``.
    n_tracers, n_iter : int
        Tracers (>= 1) and iterations per tracer (>= 1).
    seed : int
        Random seed (>= 0).
    where : "islands", "everywhere" or positions
        Initial positions (:func:`seed_positions`), on the shell ``shell``.
    radial : {"fixed", "free", None}
        See :class:`~diffusion.StochasticModel`.
    executor : None, Executor or distributed.Client
        Where chunks run (:func:`~diffusion.as_executor`); ``None`` with
        ``workers=1`` runs in this process.
    workers : int, optional
        Local worker processes for ``executor=None``, in ``[1, usable CPUs]``
        (default: the usable CPUs); never more processes than chunks.  With
        an executor of the caller's it only sets the default chunking (>= 1).
    chunk_size : int, optional
        Tracers per chunk (default: about 4 chunks per worker, at most 8192).
    iter_block : int, optional
        Iterations per task: a chunk runs as a chain of tasks of
        ``iter_block`` iterations, each checkpointed (default: about 2e7
        tracer-iterations per task), so a long run loses at most one block
        per worker when interrupted.
    checkpoint : str or path, optional
        Directory for resumable checkpoints.
    record : bool
        Keep every tracer's member labels (n, N + 1) as int16.
    confirm : bool
        Run even if the estimated time exceeds a day on this machine
        (:func:`estimate_resources`).  A run whose estimated peak memory
        exceeds the available memory is always refused.

    Returns
    -------
    StudyResult

    Raises
    ------
    TypeError, ValueError
        A parameter outside its range (the message names it); a run that
        would not fit in memory or is estimated at over a day without
        ``confirm``.

    Examples
    --------
    See the module docstring.
    """
    n_iter = iterations
    n_tracers = tracers
    shell = radius
    from .executor import Runner

    plan = _plan(protocol, eps, regions, diameter=diameter, n_tracers=n_tracers, n_iter=n_iter, seed=seed,
                 where=where, shell=shell, radial=radial, executor=executor, workers=workers,
                 chunk_size=chunk_size, checkpoint=checkpoint, record=record, max_period=max_period,
                 min_area=min_area, substeps=substeps, interface=interface, iter_block=iter_block,
                 confirm=confirm)
    ck, state = _open_checkpoint(plan, checkpoint)
    done = sum((b - a) * int(state[(a, b)]["iteration"]) for a, b in state)
    with Runner(executor, workers, max_tasks=len(plan.chunks), progress=progress,
                total=plan.params["tracers"] * plan.n_iter, initial=done, unit="tr-it",
                desc="residence") as runner:
        _execute(plan, state, ck, runner)
    return _merge(plan, state)


def fit_power_law(x, y, yerr=None) -> dict:
    """Weighted least-squares fit of ``y = C x^b`` in log-log.

    Parameters
    ----------
    x, y : array_like (positive)
    yerr : array_like, optional
        Standard errors of ``y`` (weights ``(y / yerr)^2`` in log space).

    Returns
    -------
    dict with ``exponent``, ``exponent_err``, ``prefactor``, ``prefactor_err``
    (standard errors), ``n``.

    Examples
    --------
    >>> f = fit_power_law([1, 2, 4, 8], [3, 12, 48, 192])
    >>> round(f["exponent"], 9), round(f["prefactor"], 9)
    (2.0, 3.0)
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.shape != y.shape or x.ndim != 1 or len(x) < 2:
        raise ValueError("x and y must be 1-D arrays of the same length >= 2")
    if np.any(~np.isfinite(x)) or np.any(~np.isfinite(y)) or np.any(x <= 0) or np.any(y <= 0):
        raise ValueError("x and y must be finite and positive for a power-law fit")
    lx, ly = np.log(x), np.log(y)
    if yerr is None:
        w = np.ones_like(lx)
    else:
        e = np.asarray(yerr, float)
        if e.shape != y.shape or np.any(~(e > 0)):
            raise ValueError("yerr must be positive, one per point")
        w = (y / e) ** 2
    A = np.vstack([np.ones_like(lx), lx]).T
    W = np.diag(w)
    cov = np.linalg.inv(A.T @ W @ A)
    beta = cov @ A.T @ W @ ly
    res = ly - A @ beta
    dof = len(x) - 2
    if dof > 0:
        s2 = float(res @ W @ res) / dof
        cov = cov * (s2 if yerr is None else max(s2, 1.0))
    else:
        cov = cov * (0.0 if yerr is None else 1.0)
    la, b = beta
    C = math.exp(la)
    return {"exponent": float(b), "exponent_err": float(math.sqrt(cov[1, 1])),
            "prefactor": C, "prefactor_err": float(C * math.sqrt(cov[0, 0])), "n": int(len(x))}


@renamed(n_tracers="tracers")
@renamed(n_iter="iterations")
def scaling_study(cases, *, tracers: int = 400, iterations: int = 2000, seed: int = 0,
                  executor=None, workers=None, progress: bool = True, **kw) -> dict:
    """Residence time against island size over a sweep.

    Parameters
    ----------
    cases : iterable of dict
        Each with ``protocol`` and optionally ``eps``, ``diameter``,
        ``regions`` (other :func:`run_study` keywords allowed).
    n_tracers, n_iter, seed, executor, workers, progress
        For every :func:`run_study`.

    Returns
    -------
    dict
        ``points``: one per (case, island set) with ``protocol`` (its
        ``to_dict()``: the angles as given and in degrees), ``size_R`` (island size
        in units of R on the tracers' shell), ``diameter``,
        ``mean_residence``, ``ci95``, ``diffusive_estimate``; ``fit``: the
        power law ``T = C (size_R/d)^b`` (:func:`fit_power_law`, weights from
        the CIs); ``diffusive_exponent`` 2.

    Examples
    --------
    >>> from pwi_geom import Protocol
    >>> from diffusion import SequentialExecutor
    >>> out = scaling_study([{"protocol": Protocol(57, 57), "diameter": d} for d in (0.05, 0.1)],
    ...                     tracers=40, iterations=300, executor=SequentialExecutor(), progress=False)
    >>> len(out["points"]), out["fit"]["n"]
    (4, 4)
    """
    n_iter = iterations
    n_tracers = tracers
    from .executor import SequentialExecutor, as_executor, check_workers, executor_slots

    workers = check_workers(workers, local=executor is None)
    nw = workers or executor_slots(executor)
    own = executor is None and nw > 1
    ex = as_executor(executor, workers) if (executor is not None or nw > 1) else SequentialExecutor()
    points = []
    try:
        for k, case in enumerate(cases):
            case = dict(case)
            prot = case.pop("protocol")
            eps = case.pop("eps", 0.0)
            opts = {**kw, **case}
            res = run_study(prot, eps, opts.pop("regions", None), tracers=n_tracers, iterations=n_iter,
                            seed=seed + k, executor=ex, progress=progress, **opts)
            for d in res.summary():
                points.append({"protocol": res.params["protocol_dict"], "eps": eps, "diameter": res.params["diameter"],
                               "name": d["name"], "period": d["period"], "size_R": d["size_R"],
                               "mean_residence": d["mean_residence"], "ci95": d["ci95"],
                               "n_sojourns": d["n_sojourns"], "n_censored": d["n_censored"],
                               "diffusive_estimate": d["diffusive_estimate"]})
    finally:
        if own:
            ex.shutdown()
    ok = [p for p in points if p["n_sojourns"] > 0 and math.isfinite(p["mean_residence"])
          and p["size_R"] > 0 and p["diameter"] > 0 and math.isfinite(p["ci95"][1])]
    fit = None
    if len(ok) >= 2:
        x = [p["size_R"] / p["diameter"] for p in ok]
        y = [p["mean_residence"] for p in ok]
        err = [max((p["ci95"][1] - p["ci95"][0]) / (2 * 1.96), 1e-12) for p in ok]
        fit = fit_power_law(x, y, err)
    return {"points": points, "fit": fit, "diffusive_exponent": 2.0}


@renamed(shell="radius")
@renamed(n_iter="iterations")
def virtual_experiment(protocol, eps: float = 0.0, regions=None, *, n_repeats: int = 200,
                       iterations: int = 500, start=None, radius: float = 0.9, seed: int = 0,
                       diameter: float = DEFAULT_DIAMETER, **kw) -> dict:
    """Repeat the paper's single-tracer experiment many times.

    One large tracer on the shell ``shell`` (kicks tangential, radius kept:
    the paper's tracer rides near r = 0.9), started at ``start`` (default the
    centre of the first member of island set A), run ``n_iter`` iterations,
    with the bookkeeping of Figs. 1b and 2a: iterations in each island set,
    outside, visits and mean per visit; repeated ``n_repeats`` times with
    independent streams.

    Returns
    -------
    dict
        ``names``, ``time_in`` (n_repeats, S), ``outside`` (n_repeats,),
        ``visits``, ``mean_per_visit`` (NaN without visits), ``quantiles`` of
        the times (5, 50, 95 %), ``result`` (the :class:`StudyResult`,
        labels recorded).

    Examples
    --------
    >>> from pwi_geom import Protocol
    >>> from diffusion import SequentialExecutor
    >>> ve = virtual_experiment(Protocol(57, 57), 0.0, n_repeats=5, iterations=50, seed=1,
    ...                         executor=SequentialExecutor(), progress=False)
    >>> ve["names"], ve["time_in"].shape
    (['A', 'B'], (5, 2))
    >>> bool((ve["time_in"].sum(axis=1) + ve["outside"] == 50).all())
    True

    Other keywords go to :func:`run_study` (``executor``, ``workers``,
    ``progress``, ``confirm``, ...), which refuses, before allocating, a run
    whose recorded labels (``2 n_repeats (n_iter + 1)`` bytes) and state do
    not fit in the available memory.
    """
    n_iter = iterations
    shell = radius
    _check_protocol(protocol)
    n_repeats = _posint(n_repeats, "n_repeats")
    n_iter = _posint(n_iter, "iterations")
    from .executor import check_workers

    check_workers(kw.get("workers"), local=kw.get("executor") is None)
    if regions is None:
        regions = default_regions(protocol, eps, max_period=kw.pop("max_period", 4),
                                  min_area=kw.pop("min_area", 0.01))
    model = StochasticModel(protocol, eps, diameter, radial="fixed")
    rs = regions if isinstance(regions, RegionSet) else RegionSet(regions, mapper=model.map_deterministic)
    if start is None:
        if not rs.regions:
            raise ValueError("start is required when there are no regions")
        c = np.asarray(rs.regions[0].center_float, dtype=float)
        start = shell * c / np.linalg.norm(c)
    res = run_study(protocol, eps, rs, tracers=n_repeats, iterations=n_iter, seed=seed, where=start,
                    radius=shell, radial="fixed", diameter=diameter, record=True, **kw)
    st = res.stats
    tin = st.time_in
    with np.errstate(invalid="ignore", divide="ignore"):
        mpv = np.where(st.visits > 0, tin / np.maximum(st.visits, 1), np.nan)
    out = st.outside_time()
    q = {name: np.percentile(tin[:, s], [5, 50, 95]).tolist() for s, name in enumerate(st.names)}
    q["outside"] = np.percentile(out, [5, 50, 95]).tolist()
    return {"names": st.names, "time_in": tin, "outside": out, "visits": st.visits,
            "mean_per_visit": mpv, "quantiles": q, "result": res}
