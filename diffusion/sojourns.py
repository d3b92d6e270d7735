"""Sojourns (residence times) in island sets, from per-iteration labels.

Bookkeeping rules (shared by simulations and experimental tracks):

* Observations are the labels ``L_0, L_1, ..., L_N`` of a tracer (``L_0``: the
  initial position, ``L_t``: after iteration ``t``).  A label is a member
  index of a :class:`~diffusion.RegionSet` or ``-1`` (outside).
* A *sojourn* in island set ``X`` is a maximal run of consecutive labels in
  ``X`` in which each label is the successor of the previous one (A1 -> A2 ->
  A3 -> A1 ...; any member continues when the successor is unknown).  Its
  length is the number of labels in the run (iterations spent in ``X``).
* A sojourn containing ``L_0`` is *initial* (kind 1: for a tracer seeded in
  an island, its length is the first exit time); all others are *entered*
  (kind 0).  A sojourn still running at ``L_N`` is *censored*.
* ``time_in[i, X]`` counts the labels ``L_1..L_N`` in ``X`` and
  ``visits[i, X]`` the sojourns with at least one of those labels -- the
  bookkeeping of the paper's Figs. 1b and 2a ("326 iterations in A", "mean
  37.6 iterations per visit").
* ``hops[X, Y]``: after leaving ``X``, the next island set entered was ``Y``
  (possibly ``X`` again); column ``S`` counts exits with no later entry.
* ``transitions[a + 1, b + 1]``: set label ``a`` at ``t - 1`` and ``b`` at ``t``
  (``-1`` = outside -> row/column 0), for ``t = 1..N``.

Estimators of the mean residence time (:func:`mean_residence`): without
censored sojourns, the sample mean with a normal (CLT) 95 % interval; with
censoring, the exposure estimator ``(T - k_c) / k``: ``T`` the total labels in
complete and censored sojourns, ``k_c`` the number of censored ones (a
censored run of ``c`` labels has survived only ``c - 1`` stay-or-leave steps)
and ``k`` the completed exits; this is the maximum-likelihood mean of a
geometric law of sojourns of length >= 1, with the exact chi-square (Poisson)
interval on the same exposure. The escape (leakage) rate is its inverse,
``k / (T - k_c)`` per iteration.

Examples
--------
>>> import numpy as np
>>> from diffusion import DiscRegion, RegionSet, sojourns_from_labels
>>> rs = RegionSet([DiscRegion([0, -1, 0], 0.2, 1, "A")])
>>> st = sojourns_from_labels([[0, 0, -1, 0, 0, 0, -1]], rs)
>>> st.time_in.tolist(), st.visits.tolist()
([[4]], [[2]])
>>> st.summary()[0]["mean_residence"]
2.5
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pwi_geom import check_real, deprecated_alias, renamed
from scipy import stats as _stats

from . import _kernels as K

__all__ = ["SojournRecorder", "SojournStats", "sojourns_from_labels", "mean_residence",
           "HIST_CAP"]

HIST_CAP = 1 << 16
"""Sojourn lengths above ``HIST_CAP - 2`` share the last histogram bin (sums stay exact)."""


def _hist_len(n_iter: int) -> int:
    return int(min(n_iter + 2, HIST_CAP))


class SojournRecorder:
    """Live bookkeeping for a block of tracers (see module docstring).

    Parameters
    ----------
    regions : RegionSet
    n_tracers : int
    iterations : int
        Planned number of iterations (sizes the length histogram).
    """

    @renamed(n_tracers="tracers")
    @renamed(n_iter="iterations")
    def __init__(self, regions, tracers: int, iterations: int):
        n_iter = iterations
        n_tracers = tracers
        S = regions.n_sets
        self.regions = regions
        self.iterations = int(n_iter)
        self.t = -1  # index of the last observation
        self.state = np.zeros((n_tracers, K.NSTATE), dtype=np.int64)
        self.state[:, [0, 5, 6]] = -1
        self.time_in = np.zeros((n_tracers, S), dtype=np.int64)
        self.visits = np.zeros((n_tracers, S), dtype=np.int64)
        H = _hist_len(n_iter)
        self.hist = np.zeros((2, S, H), dtype=np.int64)
        self.sums = np.zeros((2, S, 3), dtype=np.int64)
        self.hops = np.zeros((S, S + 1), dtype=np.int64)
        self.transitions = np.zeros((S + 1, S + 1), dtype=np.int64)
        self.set_of = np.ascontiguousarray(regions.set_of if S else np.zeros(0, np.int64))
        self.successor = np.ascontiguousarray(regions.successor if S else np.zeros(0, np.int64))

    def observe(self, labels) -> None:
        """Record the member labels of the next observation (``L_0`` first)."""
        lab = np.ascontiguousarray(labels, dtype=np.int64)
        if lab.shape != (self.state.shape[0],):
            raise ValueError(f"labels must have shape ({self.state.shape[0]},), got {lab.shape}")
        self.t += 1
        K.observe(lab, self.t > 0, self.set_of, self.successor, self.state, self.time_in,
                  self.visits, self.hist, self.sums, self.hops, self.transitions)

    def result(self) -> "SojournStats":
        """Statistics so far; sojourns still running are censored (the live state is kept)."""
        hist_c = np.zeros_like(self.hist)
        sums_c = np.zeros_like(self.sums)
        hops = self.hops.copy()
        K.finalize(self.state, hist_c, sums_c, hops)
        return SojournStats(names=list(self.regions.names), periods=list(self.regions.periods),
                            sizes=list(self.regions.sizes), iterations=max(self.t, 0),
                            time_in=self.time_in.copy(), visits=self.visits.copy(),
                            hist=self.hist.copy(), sums=self.sums.copy(), hist_censored=hist_c,
                            sums_censored=sums_c, hops=hops, transitions=self.transitions.copy())

    # checkpointing
    def arrays(self) -> dict:
        return {"bk_state": self.state, "bk_time_in": self.time_in, "bk_visits": self.visits,
                "bk_hist": self.hist, "bk_sums": self.sums, "bk_hops": self.hops,
                "bk_transitions": self.transitions, "bk_t": np.array(self.t)}

    def load_arrays(self, d) -> None:
        self.state = np.array(d["bk_state"])
        self.time_in = np.array(d["bk_time_in"])
        self.visits = np.array(d["bk_visits"])
        self.hist = np.array(d["bk_hist"])
        self.sums = np.array(d["bk_sums"])
        self.hops = np.array(d["bk_hops"])
        self.transitions = np.array(d["bk_transitions"])
        self.t = int(d["bk_t"])


def mean_residence(sums_complete, sums_censored=(0, 0, 0), level: float = 0.95) -> dict:
    """Mean residence time with a confidence interval.

    Parameters
    ----------
    sums_complete, sums_censored : (count, sum of lengths, sum of squares)
        Of complete and censored sojourns.
    level : float
        Confidence level in (0, 1).

    Returns
    -------
    dict
        ``mean``, ``ci`` ([lo, hi]), ``method`` ("sample" or "exposure"),
        ``escape_rate`` (exits per iteration in the set) and ``n``.

    Examples
    --------
    >>> r = mean_residence((4, 40, 500))
    >>> r["mean"], r["method"]
    (10.0, 'sample')
    """
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    k, s1, s2 = (int(x) for x in sums_complete)
    kc, sc1, _ = (int(x) for x in sums_censored)
    T = s1 + sc1 - kc  # exposure: stay-or-leave steps observed
    rate = k / T if T > 0 else float("nan")
    out = {"n": k, "n_censored": kc, "escape_rate": rate}
    z = float(_stats.norm.ppf(0.5 + level / 2))
    if kc == 0:
        if k == 0:
            return {**out, "mean": float("nan"), "ci": [float("nan"), float("nan")], "method": "sample"}
        m = s1 / k
        if k > 1:
            var = max(s2 - k * m * m, 0.0) / (k - 1)
            h = z * math.sqrt(var / k)
        else:
            h = float("inf")
        return {**out, "mean": m, "ci": [m - h, m + h], "method": "sample"}
    a = 1 - level
    if k == 0:
        lo = 2 * T / _stats.chi2.ppf(1 - a / 2, 2)
        return {**out, "mean": float("inf"), "ci": [float(lo), float("inf")], "method": "exposure"}
    m = T / k
    lo = 2 * T / _stats.chi2.ppf(1 - a / 2, 2 * k + 2)
    hi = 2 * T / _stats.chi2.ppf(a / 2, 2 * k)
    return {**out, "mean": m, "ci": [float(lo), float(hi)], "method": "exposure"}


@dataclass
class SojournStats:
    """Mergeable sojourn statistics of an ensemble (see module docstring).

    Arrays: ``hist[kind, set, length]`` (complete sojourns; kind 0 entered,
    1 initial), ``sums[kind, set, (count, sum, sum of squares)]``, the same
    for censored ones, per-tracer ``time_in`` and ``visits`` (n, S),
    ``hops`` (S, S+1) and ``transitions`` (S+1, S+1).
    """

    names: list
    periods: list
    sizes: list
    iterations: int
    time_in: np.ndarray
    visits: np.ndarray
    hist: np.ndarray
    sums: np.ndarray
    hist_censored: np.ndarray
    sums_censored: np.ndarray
    hops: np.ndarray
    transitions: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def tracers(self) -> int:
        """Number of tracers."""
        return int(self.time_in.shape[0])

    n_tracers = deprecated_alias("tracers", "n_tracers")
    n_iter = deprecated_alias("iterations", "n_iter")

    @staticmethod
    def merge(parts) -> "SojournStats":
        """Combine the statistics of disjoint tracer blocks (in tracer order)."""
        parts = list(parts)
        if not parts:
            raise ValueError("merge needs at least one SojournStats")
        p0 = parts[0]
        for p in parts[1:]:
            if p.names != p0.names or p.iterations != p0.iterations or p.hist.shape != p0.hist.shape:
                raise ValueError("cannot merge sojourn statistics of different studies")
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts], axis=0)
        add = lambda name: np.sum([getattr(p, name) for p in parts], axis=0)
        return SojournStats(p0.names, p0.periods, p0.sizes, p0.iterations, cat("time_in"), cat("visits"),
                            add("hist"), add("sums"), add("hist_censored"), add("sums_censored"),
                            add("hops"), add("transitions"))

    def _sums(self, s, kinds):
        c = self.sums[list(kinds), s].sum(axis=0)
        cc = self.sums_censored[list(kinds), s].sum(axis=0)
        return c, cc

    def residence(self, s: int, kind: str = "all", level: float = 0.95) -> dict:
        """:func:`mean_residence` of island set ``s``; ``kind`` in
        {"all", "initial", "entered"}."""
        kinds = {"all": (0, 1), "initial": (1,), "entered": (0,)}
        if kind not in kinds:
            raise ValueError(f"kind must be one of {sorted(kinds)}, got {kind!r}")
        c, cc = self._sums(s, kinds[kind])
        return mean_residence(c, cc, level)

    def distribution(self, s: int, kind: str = "all"):
        """``(lengths, counts, censored_counts)`` of the sojourns in set ``s``."""
        kinds = {"all": [0, 1], "initial": [1], "entered": [0]}[kind]
        h = self.hist[kinds, s].sum(axis=0)
        hc = self.hist_censored[kinds, s].sum(axis=0)
        L = np.arange(h.shape[0])
        return L, h, hc

    @renamed(shell="radius")
    def summary(self, kind: str = "all", level: float = 0.95, radius: float = 1.0) -> list[dict]:
        """One dict per island set: ``name``, ``period``, ``size_R``,
        ``mean_residence``, ``ci95``, ``method``, ``n_sojourns``,
        ``n_censored``, ``escape_rate``, ``time_in`` (total), ``visits``,
        ``mean_per_visit``, ``hops``.

        ``size_R`` is the island set's angular diameter (radians,
        :func:`~diffusion.region_diameter_rad`) times ``shell``: its size in units of
        the tumbler radius R on the shell of radius ``shell``.  Undefined
        values are non-finite floats here and ``null`` in the JSON written by
        the package (``pwi_geom.dumps_json``): ``mean_residence`` and the
        upper ``ci95`` bound are infinite (unbounded) when no exit was
        observed, ``escape_rate`` and ``mean_per_visit`` NaN without
        sojourns or visits."""
        shell = check_real(radius, "radius (the tracers' shell, units of R)", 0.0, 1.0, hi_open=False)
        out = []
        S = len(self.names)
        for s in range(S):
            r = self.residence(s, kind, level)
            tin = int(self.time_in[:, s].sum())
            vis = int(self.visits[:, s].sum())
            hops = {("none" if j == S else self.names[j]): int(self.hops[s, j]) for j in range(S + 1)}
            out.append({"name": self.names[s], "period": int(self.periods[s]),
                        "size_R": float(self.sizes[s]) * float(shell),
                        "mean_residence": r["mean"], "ci95": r["ci"], "method": r["method"],
                        "n_sojourns": r["n"], "n_censored": r["n_censored"],
                        "escape_rate": r["escape_rate"], "time_in": tin, "visits": vis,
                        "mean_per_visit": tin / vis if vis else float("nan"), "hops": hops})
        return out

    def outside_time(self) -> np.ndarray:
        """Per-tracer iterations (of ``1..N``) outside every island set."""
        return self.iterations - self.time_in.sum(axis=1)


def sojourns_from_labels(labels, regions) -> SojournStats:
    """Sojourn statistics of label sequences.

    Parameters
    ----------
    labels : array_like of int, shape (n_tracers, N + 1) or (N + 1,)
        Member labels ``L_0..L_N`` (``-1`` outside).
    regions : RegionSet

    Examples
    --------
    See the module docstring.
    """
    lab = np.asarray(labels)
    if lab.ndim == 1:
        lab = lab[None, :]
    if lab.ndim != 2 or lab.shape[1] < 1:
        raise ValueError(f"labels must have shape (n, N + 1) with N >= 0, got {np.shape(labels)}")
    if not np.issubdtype(lab.dtype, np.integer):
        raise TypeError(f"labels must be integers, got dtype {lab.dtype}")
    if lab.size and (lab.min() < -1 or lab.max() >= regions.n_members):
        raise ValueError(f"labels must be in [-1, {regions.n_members - 1}]")
    rec = SojournRecorder(regions, lab.shape[0], lab.shape[1] - 1)
    for t in range(lab.shape[1]):
        rec.observe(lab[:, t])
    return rec.result()
