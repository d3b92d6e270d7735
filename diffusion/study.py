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
>>> res = run_study(Protocol(57, 57), 0.0, isl, n_tracers=20, n_iter=30, seed=3,
...                 executor=SequentialExecutor(), progress=False)
>>> res.stats.time_in.shape
(20, 1)
"""

from __future__ import annotations

import concurrent.futures as cf
import math
from dataclasses import dataclass, field

import numpy as np

from flowing_layer import check_eps

from .langevin import (DEFAULT_DIAMETER, StochasticModel, TracerState, check_diameter,
                       check_seed)
from .membership import RegionSet, region_disc
from .sojourns import SojournRecorder, SojournStats

__all__ = ["run_study", "StudyResult", "default_regions", "seed_positions", "scaling_study",
           "fit_power_law", "virtual_experiment"]

def _posint(x, name, lo=1):
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {x!r}")
    return int(x)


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
    if isinstance(min_area, bool) or not isinstance(min_area, (int, float)) or not (
            math.isfinite(min_area) and min_area >= 0):
        raise ValueError(f"min_area must be a finite number >= 0 (steradians), got {min_area!r}")
    if eps == 0:
        from pwi_geom.cells import find_cells

        cells = find_cells(protocol, max_period=max_period, min_area=min_area)
        return [c for c in cells if c.area_float >= min_area]
    try:
        from flowing_layer.islands import find_islands as find
    except ImportError as exc:
        raise ValueError("islands for eps > 0 need flowing_layer.find_islands, which is not "
                         "available; pass regions explicitly") from exc
    isl = find(protocol, eps, max_period=max_period)
    isl = [i for i in isl if getattr(i, "kind", "elliptic") == "elliptic"
           and getattr(i, "area", min_area) >= min_area]
    if tubes:
        from flowing_layer.island_tube import island_tube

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


def seed_positions(regions, n: int, seed: int, *, where="islands", shell: float = 0.9):
    """Initial positions (n, 3) on the shell of radius ``shell``.

    ``where="islands"``: tracer ``i`` uniform in member ``i mod M`` of the
    regions (by rejection from a covering cap or the hemisphere);
    ``"everywhere"``: uniform on the lower hemisphere of the shell; an
    array (3,) or (n, 3): those positions.  Deterministic in ``seed``.
    """
    n = _posint(n, "n_tracers")
    if not (isinstance(shell, (int, float)) and 0 < shell <= 1):
        raise ValueError(f"shell (tracer radius, units of R) must be in (0, 1], got {shell!r}")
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
        """Per island set statistics (see :meth:`SojournStats.summary`).  Default
        ``kind``: "initial" when tracers were seeded in the islands, else "all"."""
        if kind is None:
            kind = "initial" if self.params.get("where") == "islands" else "all"
        out = self.stats.summary(kind)
        for d, desc in zip(out, self.regions.describe()):
            d["orbit"] = desc["orbit"]
            d["members"] = desc["members"]
            d["size"] = desc["size"] * self.params.get("shell", 1.0)
            dia = self.params["diameter"]
            d["diffusive_estimate"] = (d["size"] / dia) ** 2 if dia > 0 else float("inf")
        return out

    def to_dict(self) -> dict:
        """JSON-friendly summary (the CLI's ``--json``)."""
        p = self.params
        return {"protocol": p["protocol_dict"], "eps": p["eps"], "diameter": p["diameter"],
                "seed": p["seed"], "n_tracers": p["n_tracers"], "n_iter": p["n_iter"],
                "radial": p["radial"], "shell": p["shell"], "where": p["where"],
                "passes_per_iteration": float(self.passes.mean() / max(p["n_iter"], 1)),
                "islands": _json_clean(self.summary())}


def _json_clean(x):
    if isinstance(x, dict):
        return {str(k): _json_clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_clean(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def advance_and_observe(model, state, regions, recorder, n_iter, labels=None, fused=True):
    """Advance ``state`` by ``n_iter`` iterations, observing the member labels
    after each one with ``recorder``; ``labels[:, t]`` (t = recorder time)
    are filled if given.  eps = 0 with disc regions runs one compiled pass
    per tracer (``fused``); otherwise iteration by iteration.  Both give
    identical results (tested)."""
    from . import _kernels as K

    t0 = recorder.t
    if fused and model.eps == 0 and regions._discs is not None and n_iter > 0:
        rec = labels is not None
        lab = labels[:, t0:] if rec else np.zeros((1, 1), np.int16)
        if rec and not lab.flags.c_contiguous:
            lab = np.ascontiguousarray(lab)
        K.fused_pwi_discs(state.positions, state.keys, state.counters, state.passes, model._geo,
                          model._mats, model._thetas, model._sigmas, model.diameter, model.mode,
                          int(n_iter), regions._discs[0], regions._discs[1], recorder._set_of,
                          recorder._succ, recorder.state, recorder.time_in, recorder.visits,
                          recorder.hist, recorder.sums, recorder.hops, recorder.transitions, lab, rec)
        if rec:
            labels[:, t0:] = lab
        recorder.t += int(n_iter)
        state.iteration += int(n_iter)
        return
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


def _n_workers(executor) -> int:
    """How many tasks an executor runs at once (for the default chunking)."""
    from .executor import default_workers

    if executor is None:
        return default_workers()
    nthreads = getattr(executor, "nthreads", None)  # distributed.Client
    if callable(nthreads) and type(executor).__name__ == "Client":
        try:
            return max(1, int(sum(nthreads().values())))
        except Exception:  # noqa: BLE001 - fall back to one
            return 1
    return max(1, int(getattr(executor, "_max_workers", 1) or 1))


def _chunks(n, chunk_size):
    return [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]


def run_study(protocol, eps: float = 0.0, regions=None, *, diameter: float = DEFAULT_DIAMETER,
              n_tracers: int = 1000, n_iter: int = 500, seed: int = 0, where="islands",
              shell: float = 0.9, radial: str | None = None, executor=None, workers: int | None = None,
              chunk_size: int | None = None, checkpoint=None, record: bool = False,
              progress: bool = True, max_period: int = 4, min_area: float = 0.01,
              substeps: int = 4, interface: str = "paper", iter_block: int | None = None) -> StudyResult:
    """Run an ensemble of tracers and record their sojourns in the islands.

    Parameters
    ----------
    protocol : pwi_geom.Protocol
    eps : float
        Layer thickness (0: PWI).
    regions : list of region objects or RegionSet, optional
        Default: :func:`default_regions` (``max_period``, ``min_area``).
    diameter : float
        rms displacement per layer pass (units of R).
    n_tracers, n_iter, seed : int
    where : "islands", "everywhere" or positions
        Initial positions (:func:`seed_positions`), on the shell ``shell``.
    radial : {"fixed", "free", None}
        See :class:`~diffusion.StochasticModel`.
    executor : None, Executor or distributed.Client
        Where chunks run (:func:`~diffusion.as_executor`); ``None`` with
        ``workers=1`` runs in this process.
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

    Returns
    -------
    StudyResult

    Examples
    --------
    See the module docstring.
    """
    from .checkpoint import Checkpoint
    from .executor import SequentialExecutor, as_executor

    if not hasattr(protocol, "actions"):
        raise TypeError(f"protocol must be a pwi_geom.Protocol, got {type(protocol).__name__}")
    eps = check_eps(eps)
    diameter = check_diameter(diameter)
    n_tracers = _posint(n_tracers, "n_tracers")
    n_iter = _posint(n_iter, "n_iter", 0)
    seed = check_seed(seed)
    model = StochasticModel(protocol, eps, diameter, radial=radial, substeps=substeps,
                            interface=interface)
    model_kw = {"eps": eps, "diameter": diameter, "radial": model.radial, "substeps": substeps,
                "interface": interface}
    if regions is None:
        regions = default_regions(protocol, eps, max_period=max_period, min_area=min_area)
    if not isinstance(regions, RegionSet):
        regions = RegionSet(regions, mapper=model.map_deterministic)
    positions = seed_positions(regions, n_tracers, seed, where=where, shell=shell)
    from .langevin import check_positions

    check_positions(positions)
    nw = workers or _n_workers(executor)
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
    params = {"protocol": repr(protocol), "protocol_dict": protocol.to_dict(), "eps": eps,
              "diameter": diameter, "seed": seed, "n_tracers": n_tracers, "n_iter": n_iter,
              "where": where if isinstance(where, str) else "positions", "shell": shell,
              "radial": model.radial, "substeps": substeps, "interface": interface,
              "regions": regions.describe(), "record": bool(record)}
    ck = None
    if checkpoint is not None:
        man = {k: v for k, v in params.items()}
        man["chunk_size"] = chunk_size
        man["iter_block"] = iter_block
        man["positions_sum"] = repr(float(np.sum(positions)))
        ck = Checkpoint(checkpoint, man)
    state: dict = {}
    for a, b in chunks:
        if ck is not None and ck.has(a, b):
            state[(a, b)] = ck.load(a, b)
    it_of = lambda c: int(state[c]["iteration"]) if c in state else 0
    ready = [c for c in chunks if c not in state or it_of(c) < n_iter]
    own = False
    if executor is None and nw == 1:
        ex = SequentialExecutor()
    else:
        ex = as_executor(executor, workers)
        own = executor is None
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_tracers * n_iter, unit="tr-it", unit_scale=True, desc="residence",
                   initial=sum((b - a) * it_of((a, b)) for a, b in chunks))
    futs = {}
    max_inflight = max(2, nw + 1)
    try:
        while ready or futs:
            while ready and len(futs) < max_inflight:
                c = ready.pop(0)
                a, b = c
                t0 = it_of(c)
                t1 = min(n_iter, t0 + iter_block)
                init = state[c] if c in state else positions[a:b]
                task = (protocol, model_kw, regions, a, b, init, seed, n_iter, t0, t1, bool(record))
                futs[ex.submit(_run_chunk, task)] = (c, t0, t1)
            done, _ = cf.wait(list(futs), return_when=cf.FIRST_COMPLETED)
            err = None
            for f in sorted(done, key=lambda f: futs[f]):
                c, t0, t1 = futs.pop(f)
                if f.exception() is not None:
                    err = err or f.exception()
                    continue
                out = f.result()
                if ck is not None:
                    ck.save(*c, out)
                state[c] = out
                if bar is not None:
                    bar.update((c[1] - c[0]) * (t1 - t0))
                if t1 < n_iter:
                    ready.insert(0, c)  # finish started chunks first
            if err is not None:
                raise err
    except BaseException:
        for f in futs:
            f.cancel()
        if own:
            ex.shutdown(wait=False, cancel_futures=True)
            own = False
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            ex.shutdown(wait=True)
    results = {c: state[c] for c in chunks}
    pstats = [_chunk_stats(regions, n_iter, results[c]) for c in chunks]
    parts = [results[c] for c in chunks]
    cat = lambda k: np.concatenate([p[k] for p in parts], axis=0)
    stats = SojournStats.merge(pstats)
    labels = cat("labels") if record else None
    return StudyResult(stats, cat("positions"), cat("passes"), labels, params, regions)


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


def scaling_study(cases, *, n_tracers: int = 400, n_iter: int = 2000, seed: int = 0,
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
        ``points``: one per (case, island set) with ``size``, ``diameter``,
        ``mean_residence``, ``ci95``, ``diffusive_estimate``; ``fit``: the
        power law ``T = C (size/d)^b`` (:func:`fit_power_law`, weights from
        the CIs); ``diffusive_exponent`` 2.

    Examples
    --------
    >>> from pwi_geom import Protocol
    >>> from diffusion import SequentialExecutor
    >>> out = scaling_study([{"protocol": Protocol(57, 57), "diameter": d} for d in (0.05, 0.1)],
    ...                     n_tracers=40, n_iter=300, executor=SequentialExecutor(), progress=False)
    >>> len(out["points"]), out["fit"]["n"]
    (4, 4)
    """
    from .executor import SequentialExecutor, as_executor

    nw = workers or _n_workers(executor)
    own = executor is None and nw > 1
    ex = as_executor(executor, workers) if (executor is not None or nw > 1) else SequentialExecutor()
    points = []
    try:
        for k, case in enumerate(cases):
            case = dict(case)
            prot = case.pop("protocol")
            eps = case.pop("eps", 0.0)
            opts = {**kw, **case}
            res = run_study(prot, eps, opts.pop("regions", None), n_tracers=n_tracers, n_iter=n_iter,
                            seed=seed + k, executor=ex, progress=progress, **opts)
            for d in res.summary():
                points.append({"protocol": repr(prot), "eps": eps, "diameter": res.params["diameter"],
                               "name": d["name"], "period": d["period"], "size": d["size"],
                               "mean_residence": d["mean_residence"], "ci95": d["ci95"],
                               "n_sojourns": d["n_sojourns"], "n_censored": d["n_censored"],
                               "diffusive_estimate": d["diffusive_estimate"]})
    finally:
        if own:
            ex.shutdown()
    ok = [p for p in points if p["n_sojourns"] > 0 and math.isfinite(p["mean_residence"])
          and p["size"] > 0 and p["diameter"] > 0 and math.isfinite(p["ci95"][1])]
    fit = None
    if len(ok) >= 2:
        x = [p["size"] / p["diameter"] for p in ok]
        y = [p["mean_residence"] for p in ok]
        err = [max((p["ci95"][1] - p["ci95"][0]) / (2 * 1.96), 1e-12) for p in ok]
        fit = fit_power_law(x, y, err)
    return {"points": points, "fit": fit, "diffusive_exponent": 2.0}


def virtual_experiment(protocol, eps: float = 0.0, regions=None, *, n_repeats: int = 200,
                       n_iter: int = 500, start=None, shell: float = 0.9, seed: int = 0,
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
    >>> ve = virtual_experiment(Protocol(57, 57), 0.0, n_repeats=5, n_iter=50, seed=1,
    ...                         executor=SequentialExecutor(), progress=False)
    >>> ve["names"], ve["time_in"].shape
    (['A', 'B'], (5, 2))
    >>> bool((ve["time_in"].sum(axis=1) + ve["outside"] == 50).all())
    True
    """
    from .membership import region_center

    if regions is None:
        regions = default_regions(protocol, eps, max_period=kw.pop("max_period", 4),
                                  min_area=kw.pop("min_area", 0.01))
    model = StochasticModel(protocol, eps, diameter, radial="fixed")
    rs = regions if isinstance(regions, RegionSet) else RegionSet(regions, mapper=model.map_deterministic)
    if start is None:
        if not rs.regions:
            raise ValueError("start is required when there are no regions")
        c = region_center(rs.regions[0])
        if c is None:
            raise ValueError("the first region has no centre; pass start")
        start = shell * c
    res = run_study(protocol, eps, rs, n_tracers=n_repeats, n_iter=n_iter, seed=seed, where=start,
                    shell=shell, radial="fixed", diameter=diameter, record=True, **kw)
    st = res.stats
    tin = st.time_in
    with np.errstate(invalid="ignore", divide="ignore"):
        mpv = np.where(st.visits > 0, tin / np.maximum(st.visits, 1), np.nan)
    out = st.outside_time()
    q = {name: np.percentile(tin[:, s], [5, 50, 95]).tolist() for s, name in enumerate(st.names)}
    q["outside"] = np.percentile(out, [5, 50, 95]).tolist()
    return {"names": st.names, "time_in": tin, "outside": out, "visits": st.visits,
            "mean_per_visit": mpv, "quantiles": q, "result": res}
