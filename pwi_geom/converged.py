"""Converged coverage: the mixing share pinned from both sides.

The coverage of a protocol (the measure of the region where mixing is
possible, the complement of the periodic cells, as a share of the
hemisphere) lies between two computable numbers:

* above: the certified bound :func:`pwi_geom.coverage_upper` of the cells
  found up to period ``P`` (complete for area ``>= A``), which falls as ``P``
  grows and ``A`` falls;
* below, up to discretisation: the sampled coverage outside those cells
  (:func:`pwi_geom.sampled_coverage`), the share of pixels outside every
  certified cell whose backward orbit reaches the free surface within ``N``
  iterations, which grows with ``N``.

:func:`converged_coverage` raises ``P`` (then lowers ``A``) and ``N`` until the
two differ by at most a tolerance or a cap is reached.  The pixels inside a
certified cell are never iterated, and the sampler continues the pixels not
hit yet from where they stopped, so doubling ``N`` costs only the new
iterations of the unresolved pixels.

The gap ``coverage_upper - sampled_coverage`` is made of the pixel share
outside the certified cells that no orbit hit yet (unresolved cells of
higher period or smaller area, or orbits that need more iterations) and of
the pixel discretisation of the cells' area (``outside_share`` against
``coverage_upper``), which can make it slightly negative.

Examples
--------
>>> from pwi_geom import Protocol
>>> r = converged_coverage(Protocol(90, 90))
>>> r["coverage_upper"], r["sampled_coverage"], r["gap"], r["converged"], r["periodic"]
(0.0, 0.0, 0.0, True, True)
"""

from __future__ import annotations

import math
import time

import numpy as np

from .validation import check_int, check_real
from .vocabulary import renamed

__all__ = ["converged_coverage", "converged_cost", "CAPS", "STOP_REASONS"]

#: Names of the caps that can stop :func:`converged_coverage`.
CAPS = ("max_period_limit", "min_area_limit", "max_iterations", "time_budget")
#: What can stop an unconverged run: a cap, or the sampled side standing still
#: (its last doubling of ``N`` gained less than ``stall_gain``) with the caps
#: of the certified side reached.
STOP_REASONS = CAPS + ("sampled_stalled",)
#: The period limit of the first round when ``start_period`` is not given
#: (capped at ``max_period_limit``).
DEFAULT_START_PERIOD = 10


# lower bounds of the cost (measured on the 2-core machine, rounded up in speed): the cell search of
# (57, 57) takes 0.12 s to P = 20 and 0.9 s to P = 40 at A = 1e-4 on one quiet core (the search grows
# about as P^3 to P^4); the sampler runs 2.1e8 (G != 90) to 2.8e8 (G = 90) pixel-iterations per second
# and thread.
CELL_SECONDS_P20 = 0.03
PIXEL_ITERATIONS_PER_S = 3e8
BYTES_PER_PIXEL = 120


def converged_cost(max_period_limit: int, min_area: float, min_area_limit: float, pixels: int,
                   max_iterations: int) -> tuple[float, float]:
    """``(seconds, bytes)``: the estimate at the caps that ``tumbler coverage``
    and the atlas refuse by (one protocol, one core): the cell search to the
    period cap (about ``P^4``, once more per tenfold lower area limit) and 1%
    of the pixels run to the iteration cap; the memory of the pixels.

    >>> s, b = converged_cost(40, 1e-4, 1e-4, 400, 100000)
    >>> round(s, 2), b
    (0.9, 19200000.0)
    """
    seconds = CELL_SECONDS_P20 * (max_period_limit / 20) ** 4 * \
        (1 + math.log10(min_area / min_area_limit) if min_area_limit > 0 else 10)
    seconds += 0.785 * pixels * pixels * max_iterations / PIXEL_ITERATIONS_PER_S * 0.01
    return seconds, float(BYTES_PER_PIXEL * pixels * pixels)


def _check(name, v, lo, hi, integer=False, lo_open=False):
    if integer:
        return check_int(v, name, lo, hi)
    return check_real(v, name, lo, hi, lo_open=lo_open, hi_open=False, what="a number")


@renamed(eps="surface_distance")
def converged_coverage(protocol, tolerance: float = 0.02, max_period_limit: int = 40, *,
                       min_area: float = 1e-4, min_area_limit: float | None = None, surface_distance: float = 1e-3,
                       pixels: int = 400, max_iterations: int = 100000, start_period: int | None = None,
                       period_step: int = 5, start_iterations: int = 1000, time_budget: float | None = None,
                       stall_gain: float | None = None,
                       method: str = "numba", parallel: bool = False, progress=None) -> dict:
    """Pin the coverage of ``protocol`` between the certified bound and the sampled estimate.

    Parameters
    ----------
    protocol : Protocol
    tolerance : float
        Stop when ``coverage_upper - sampled_coverage <= tolerance`` (0 < T < 1).
    max_period_limit : int
        Cap on the period limit ``P`` of the cell search.
    min_area : float
        Area limit ``A`` (sr) of the search to start with.
    min_area_limit : float, optional
        Cap on lowering ``A``: when ``P`` has reached its cap, ``A`` is divided
        by 10 (not below this) and the search rerun at the capped ``P``.
        Default: ``min_area`` (``A`` is not lowered).
    surface_distance, pixels : as :func:`pwi_geom.backward_coverage` (not raised).
    max_iterations : int
        Cap on the iterations ``N`` of the sampled estimate.
    start_period : int, optional
        ``P`` starts here, at most ``max_period_limit``.  Default:
        ``min(10, max_period_limit)`` (a limit below 10 is the start).
    period_step : int
        ``P`` grows by this much a round.
    start_iterations : int
        ``N`` starts here and doubles every round.
    stall_gain : float, optional
        ``N`` is doubled only while its last doubling raised the sampled
        estimate by at least this much (default ``tolerance / 10``; 0 always
        doubles).  A doubling costs as much as all the iterations before it
        on the pixels still unresolved, and the gain of a doubling falls from
        one to the next (each adds the pixels whose first hit lies in
        ``(N, 2N]``), so once one gains less than a tenth of the tolerance
        the sampled side has stopped moving the gap and the rounds go to the
        certified side only.  When that side has reached its caps too the
        run stops (``stopped_by`` names the caps and ``sampled_stalled``).
    time_budget : float, optional
        Seconds: no new round starts after this much wall time (the only cap
        that makes the result depend on the machine's speed).
    method, parallel : as :func:`pwi_geom.backward_coverage`.
    progress : callable, optional
        Called with each round's record (a dict, as in ``history``).

    Returns
    -------
    dict
        ``coverage_upper`` (certified, for ``max_period`` and ``min_area``),
        ``sampled_coverage`` (for ``eps``, ``iterations``, ``pixels``),
        ``gap``, ``converged``, ``stopped_by`` (the caps reached when not
        converged, from :data:`STOP_REASONS`, else empty), ``periodic`` and
        ``periodic_period`` (certified periodic: coverage exactly 0, no
        sampling, ``iterations`` 0), ``outside_share`` (pixel share outside
        the certified cells), ``n_cells``, ``pixel_iterations``,
        ``history`` (one record per round) and the settings and caps.
    """
    from .backward_coverage import BackwardSampler, check_settings, inside_cells
    from .cells import CellSearch, coverage_upper
    from .periodic import certified_periodic
    from .protocol import check_protocol

    check_protocol(protocol)
    tolerance = _check("tolerance", tolerance, 0.0, 1.0, lo_open=True)
    Pmax = _check("max_period_limit", max_period_limit, 1, 100000, integer=True)
    P0 = min(DEFAULT_START_PERIOD, Pmax) if start_period is None else _check("start_period", start_period, 1,
                                                                              100000, integer=True)
    step = _check("period_step", period_step, 1, 100000, integer=True)
    A = _check("min_area", min_area, 0.0, 2 * math.pi)
    Amin = A if min_area_limit is None else _check("min_area_limit", min_area_limit, 0.0, 2 * math.pi)
    if Amin > A:
        raise ValueError(f"min_area_limit must be at most min_area ({A}), got {min_area_limit!r}")
    eps, _, pixels = check_settings(surface_distance, 1, pixels)
    Nmax = _check("max_iterations", max_iterations, 1, 10 ** 7, integer=True)
    N = min(_check("start_iterations", start_iterations, 1, 10 ** 7, integer=True), Nmax)
    budget = None if time_budget is None else _check("time_budget", time_budget, 0.0, 1e9, lo_open=True)
    stall = tolerance / 10 if stall_gain is None else _check("stall_gain", stall_gain, 0.0, 1.0)
    if P0 > Pmax:
        raise ValueError(f"start_period must be at most max_period_limit ({Pmax}), got {start_period!r}")

    t0 = time.perf_counter()
    P = P0
    history = []

    def grow(search, upto):
        """Run the search level by level to ``upto``; the first certified periodic level or 0."""
        for p in range(search.level + 1, upto + 1):
            search.max_period = p
            search.run()
            if certified_periodic(search):
                return p
        return 0

    search = CellSearch(protocol, max_period=1, min_area=A)
    period_n = grow(search, P)
    out = {"protocol": protocol.to_dict(), "tolerance": tolerance,
           "caps": {"max_period_limit": Pmax, "min_area_limit": Amin, "max_iterations": Nmax, "pixels": pixels,
                    "time_budget": budget},
           "stall_gain": stall,
           "surface_distance": eps, "pixels": pixels}
    if period_n:
        out.update(coverage_upper=0.0, sampled_coverage=0.0, gap=0.0, converged=True, stopped_by=[],
                   periodic=True, periodic_period=period_n, max_period=period_n, min_area=A, iterations=0,
                   n_cells=len(search.cells), outside_share=0.0, pixel_iterations=0,
                   history=[{"max_period": period_n, "min_area": A, "coverage_upper": 0.0, "iterations": 0,
                             "sampled_coverage": 0.0, "gap": 0.0}],
                   seconds=time.perf_counter() - t0)
        return out
    sampler = BackwardSampler(protocol, eps, pixels, method=method, parallel=parallel)
    n_seen = 0

    def skip_new(cells):
        nonlocal n_seen
        new = cells[n_seen:]
        n_seen = len(cells)
        if new:
            free = np.flatnonzero(~sampler.skipped)
            mask = np.zeros(sampler.n_pixels, dtype=bool)
            mask[free] = inside_cells(new, sampler.points[free])
            sampler.skip(mask)

    def run_N(n):
        """Continue the sampler to ``n`` iterations; the gain of the sampled estimate."""
        before = sampler.sampled_coverage()
        sampler.run(n)
        return sampler.sampled_coverage() - before

    skip_new(search.cells)
    gain = run_N(N)
    stopped = []
    while True:
        # in find_cells' order, so that the bound is the float `tumbler cells` prints
        bound = coverage_upper(search.sorted_cells())
        samp = sampler.sampled_coverage()
        rec = {"max_period": search.level, "min_area": search.min_area, "coverage_upper": bound,
               "iterations": sampler.iterations, "sampled_coverage": samp, "gap": bound - samp}
        history.append(rec)
        if progress is not None:
            progress(rec)
        if bound - samp <= tolerance:
            break
        can_P = search.level < Pmax
        can_A = not can_P and search.min_area > Amin
        stalled = gain < stall
        can_N = sampler.iterations < Nmax and not stalled
        if not (can_P or can_A or can_N):
            stopped = [c for c, hit in (("max_period_limit", True), ("min_area_limit", Amin < A),
                                        ("max_iterations", sampler.iterations >= Nmax),
                                        ("sampled_stalled", sampler.iterations < Nmax)) if hit]
            break
        if budget is not None and time.perf_counter() - t0 >= budget:
            stopped = ["time_budget"]
            break
        if can_P:
            period_n = grow(search, min(search.level + step, Pmax))
        elif can_A:
            # a smaller area limit keeps every atom the larger one kept: the cells found so far
            # are found again, with more; the skipped pixels stay skipped
            search = CellSearch(protocol, max_period=1, min_area=max(Amin, search.min_area / 10))
            period_n = grow(search, Pmax)
            n_seen = 0
        if period_n:
            # every point periodic: coverage exactly 0 (cannot follow a non-periodic level of the same
            # search in practice, but the certificate is the same)
            history.append({"max_period": period_n, "min_area": search.min_area, "coverage_upper": 0.0,
                            "iterations": sampler.iterations, "sampled_coverage": 0.0, "gap": 0.0})
            break
        skip_new(search.cells)
        if can_N:
            gain = run_N(min(2 * sampler.iterations, Nmax))
    if period_n:
        bound = samp = 0.0
    out.update(coverage_upper=bound, sampled_coverage=samp, gap=bound - samp,
               converged=bound - samp <= tolerance, stopped_by=stopped, periodic=bool(period_n),
               periodic_period=period_n, max_period=search.level, min_area=search.min_area,
               iterations=sampler.iterations, n_cells=len(search.cells),
               outside_share=float(np.count_nonzero(~sampler.skipped) / sampler.n_pixels),
               pixel_iterations=sampler.work, history=history, seconds=time.perf_counter() - t0)
    return out
