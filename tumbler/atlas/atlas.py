"""The atlas computation, its dataset and its zarr store (see :mod:`tumbler.atlas`)."""

from __future__ import annotations

import itertools
import json
import math
import os
from fractions import Fraction

import numpy as np
from pwi_geom import check_flag, check_int, check_min_area

from .core import SHAPES, SYMMETRY_GROUPS, protocol_summary, representatives
from .store import FLAGS, STORE_FORMAT, STORE_SUFFIX, StoreLock, open_store, write_blocks

__all__ = ["atlas", "atlas_json", "grid_values", "ATLAS_VARIABLES", "estimate_resources"]

DIMS = ("theta_z", "theta_x", "axis_angle")

#: name -> (dtype, missing value, extra dims, attributes)
ATLAS_VARIABLES = {
    "coverage_upper": ("f8", np.nan, (), {"units": "1", "long_name": "certified upper bound on the mixing share "
                                          "(1 - area of the cells found / 2 pi)"}),
    "cells_area_lo_sr": ("f8", np.nan, (), {"units": "sr", "long_name": "total cell area, certified lower bound"}),
    "cells_area_hi_sr": ("f8", np.nan, (), {"units": "sr", "long_name": "total cell area, certified upper bound"}),
    "n_cells": ("i4", -1, (), {"units": "1", "long_name": "number of cells (period <= max_period, "
                               "area upper bound >= min_area)"}),
    "n_orbits": ("i4", -1, (), {"units": "1", "long_name": "number of cell orbits"}),
    "periodic": ("bool", False, (), {"long_name": "certified periodic: every atom of f^n maps onto itself "
                                     "(a polygonal tiling, coverage exactly 0)"}),
    "periodic_period": ("i4", -1, (), {"units": "iterations", "long_name": "least n <= max_period at which "
                                       "the protocol is certified periodic (0: not found)"}),
    "largest_period": ("i4", -1, (), {"units": "iterations", "long_name": "period of the largest cell "
                                      "(0: no cell)"}),
    "largest_area_sr": ("f8", np.nan, (), {"units": "sr", "long_name": "area of the largest cell"}),
    "largest_radius_deg": ("f8", np.nan, (), {"units": "degree", "long_name": "angular radius of the largest "
                                              "cell (discs; NaN for polygons)"}),
    "largest_shape": ("i1", -1, (), {"long_name": "shape of the largest cell", "flag_values": [0, 1, 2],
                                     "flag_meanings": " ".join(SHAPES)}),
    "computed": ("bool", False, (), {"long_name": "cells computed directly (false: filled from a conjugate "
                                     "protocol by a mirror or the exchange theta_z <-> theta_x)"}),
}
PHI_VARIABLES = {
    "phi": ("f8", np.nan, (), {"units": "1", "long_name": "sampled coverage Phi of the backward pixel method"}),
    "phi_computed": ("bool", False, (), {"long_name": "Phi computed directly (false: filled from a mirror "
                                         "image; the exchange is not used for Phi)"}),
}
FL_VARIABLES = {
    "fl_island_area_sr": ("f8", np.nan, ("eps",), {"units": "sr", "long_name": "total elliptic island area "
                                                    "on the r = 0.9 section (flowing layer), overlapping "
                                                    "(nested) islands counted once"}),
    "fl_n_orbits": ("i4", -1, ("eps",), {"units": "1", "long_name": "number of elliptic island orbits (-1: "
                                         "single-axis protocol, integrable, no islands to bound)"}),
    "fl_largest_period": ("i4", -1, ("eps",), {"units": "iterations", "long_name": "period of the largest "
                                                "island (0: none)"}),
    "fl_largest_area_sr": ("f8", np.nan, ("eps",), {"units": "sr", "long_name": "area of the largest island"}),
}

#: grids of more points need ``confirm`` (``tumbler atlas --yes``)
MAX_POINTS = 10 ** 6
#: the accepted (inclusive) ranges of the atlas's integer parameters; the phi_
#: ones are those of :func:`pwi_geom.backward_coverage`
INT_RANGES = {"max_period": (1, 100000), "block_size": (1, 10 ** 7), "fl_max_period": (1, 1000),
              "phi_iterations": (1, 10 ** 7), "phi_pixels": (2, 20000)}


# ---------------------------------------------------------------------------
def grid_values(values, name: str) -> list[Fraction]:
    """Angles of one grid axis as exact Fractions (degrees), validated."""
    from pwi_geom import parse_degrees

    if isinstance(values, (str, int, float, Fraction)):
        values = [values]
    if values is None or isinstance(values, bytes) or not hasattr(values, "__iter__"):
        raise TypeError(f"{name} must be an angle or a sequence of angles (degrees), got "
                        f"{type(values).__name__} {values!r}")
    out = [parse_degrees(v, name) for v in values]
    if not out:
        raise ValueError(f"{name} must hold at least one angle, got none")
    if len(set(out)) != len(out):
        raise ValueError(f"{name} must not repeat an angle")
    if any(b <= a for a, b in itertools.pairwise(out)):
        raise ValueError(f"{name} must be increasing (the axis of the maps), got {[float(v) for v in out][:8]}")
    if name == "axis_angle":
        from pwi_geom import format_degrees

        for G in out:
            if not 0 < G < 180:
                raise ValueError(f"axis_angle must be in the open range (0, 180) degrees, got {format_degrees(G)}")
    return out


def _params(tz, tx, G, sense, max_period, min_area, phi, eps, fl_max_period, fl_options, symmetry, block_size):
    from pwi_geom import format_degrees

    out = {"theta_z": [format_degrees(v) for v in tz], "theta_x": [format_degrees(v) for v in tx],
           "axis_angle": [format_degrees(v) for v in G], "sense": sense, "max_period": max_period,
           "min_area_sr": repr(float(min_area)), "phi": phi, "eps": [repr(float(e)) for e in eps],
           "fl_max_period": fl_max_period if eps else None,
           "symmetry": dict(SYMMETRY_GROUPS) if symmetry else "none",
           "block_size": block_size}  # with the grid it fixes the rows per block (the store's chunks)
    if eps:
        out["fl_options"] = {k: fl_options[k] for k in sorted(fl_options or {})}
    return out


def _fl_settings(params) -> dict:
    """How the islands were found: periods, section, the options of find_islands."""
    return {"max_period": params["fl_max_period"], "section_radius": 0.9, "eps": [float(e) for e in params["eps"]],
            "find_islands_options": params.get("fl_options", {}),
            "total": "overlapping islands counted once (tumbler.atlas.core.union_area_sr)"}


def _variables(phi, eps):
    v = dict(ATLAS_VARIABLES)
    if phi is not None:
        v.update(PHI_VARIABLES)
    if eps:
        v.update(FL_VARIABLES)
    return v


def _template(tz, tx, G, eps, variables, computed, phi_computed, params, rows):
    import xarray as xr

    shape = (len(tz), len(tx), len(G))
    data = {}
    for name, (dt, miss, extra, attrs) in variables.items():
        shp = shape + tuple(len(eps) for _ in extra)
        arr = np.full(shp, miss, dtype=dt)
        data[name] = (DIMS + tuple(extra), arr, dict(attrs))
    data["computed"] = (DIMS, computed.copy(), dict(ATLAS_VARIABLES["computed"][3]))
    if "phi_computed" in variables:
        data["phi_computed"] = (DIMS, phi_computed.copy(), dict(PHI_VARIABLES["phi_computed"][3]))
    coords = {"theta_z": ("theta_z", np.array([float(v) for v in tz]), {"units": "degree"}),
              "theta_x": ("theta_x", np.array([float(v) for v in tx]), {"units": "degree"}),
              "axis_angle": ("axis_angle", np.array([float(v) for v in G]), {"units": "degree"})}
    if eps:
        coords["eps"] = ("eps", np.array([float(e) for e in eps]), {"units": "1",
                                                                   "long_name": "flowing-layer thickness"})
    ds = xr.Dataset(data, coords=coords)
    n_blocks = -(-len(tz) // rows)
    for flag, text in FLAGS.items():
        ds[flag] = (("block",), np.zeros(n_blocks, dtype="i1"), {"long_name": text})
    P, A = params["max_period"], float(params["min_area_sr"])
    ds.attrs.update({
        "title": "tumbler protocol atlas",
        "atlas_format": STORE_FORMAT,
        "sense": params["sense"], "max_period": P, "min_area_sr": A,
        "completeness": f"all cells of period <= {P} and area >= {A} sr",
        "symmetry": ("none: every grid point computed" if params["symmetry"] == "none" else
                     "cells: filled points (computed == false) are conjugate to a computed protocol by the "
                     "mirrors (tz, tx, G) ~ (tz, 180 - tx, 180 - G) ~ (180 - tz, tx, 180 - G) ~ "
                     "(180 - tz, 180 - tx, G) and the exchange (tz, tx, G) ~ (tx, tz, G); "
                     "phi: mirrors only (phi_computed); flowing-layer islands: computed at every point"),
        "phi": json.dumps(params["phi"]) if params["phi"] is not None else "not computed",
        "fl": json.dumps(_fl_settings(params)) if params["eps"] else "not computed",
        "atlas_parameters": json.dumps(params, sort_keys=True),
        "references": "Zaman et al., Nat. Commun. 9, 3122 (2018)",
    })
    return ds


def _put(ds, i, j, k, s):
    """Write one protocol summary (the parts it holds) into the dataset arrays."""
    if "coverage_upper" in s:
        _put_cells(ds, i, j, k, s)
    if "phi" in s:
        ds["phi"].values[i, j, k] = s["phi"]
    for e, f in enumerate(s.get("fl", ())):
        if f["n_orbits"] is None:  # a single-axis protocol: no islands to speak of (missing values)
            continue
        ds["fl_island_area_sr"].values[i, j, k, e] = f["island_area_sr"]
        ds["fl_n_orbits"].values[i, j, k, e] = f["n_orbits"]
        ds["fl_largest_period"].values[i, j, k, e] = 0 if f["largest"] is None else f["largest"]["period"]
        ds["fl_largest_area_sr"].values[i, j, k, e] = np.nan if f["largest"] is None else f["largest"]["area_sr"]


def _put_cells(ds, i, j, k, s):
    ds["coverage_upper"].values[i, j, k] = s["coverage_upper"]
    ds["cells_area_lo_sr"].values[i, j, k], ds["cells_area_hi_sr"].values[i, j, k] = s["cells_area_sr"]
    ds["n_cells"].values[i, j, k] = s["n_cells"]
    ds["n_orbits"].values[i, j, k] = s["n_orbits"]
    ds["periodic"].values[i, j, k] = s["periodic"]
    ds["periodic_period"].values[i, j, k] = s["periodic_period"]
    big = s["largest"]
    ds["largest_period"].values[i, j, k] = 0 if big is None else big["period"]
    ds["largest_area_sr"].values[i, j, k] = np.nan if big is None else big["area_sr"]
    ds["largest_radius_deg"].values[i, j, k] = np.nan if big is None or big["radius_deg"] is None \
        else big["radius_deg"]
    ds["largest_shape"].values[i, j, k] = 0 if big is None else SHAPES.index(big["shape"])


def _run_block(points, sense, max_period, min_area, phi, eps, fl_max_period, fl_options):
    """Worker task: the summaries of a list of ``(i, j, k, tz, tx, G, cells, phi)``
    (the two flags: compute the cells, compute Phi, at that point)."""
    from pwi_geom import Protocol

    return [(i, j, k, protocol_summary(Protocol(tz, tx, G, sense), max_period, min_area,
                                       phi=phi if do_phi else None, eps=eps, fl_max_period=fl_max_period,
                                       fl_options=fl_options, cells=do_cells))
            for i, j, k, tz, tx, G, do_cells, do_phi in points]


def _check_eps(eps) -> tuple[float, ...]:
    """Flowing-layer thicknesses: one number or a sequence of numbers in [0, 0.5)."""
    import numbers

    form = "eps must be a flowing-layer thickness in [0, 0.5) or a sequence of them"
    if isinstance(eps, numbers.Real) and not isinstance(eps, bool):
        eps = (eps,)
    if isinstance(eps, (str, bytes)) or not hasattr(eps, "__iter__"):
        raise TypeError(f"{form}, got {type(eps).__name__} {eps!r}")
    out = []
    for e in eps:
        if isinstance(e, bool) or not isinstance(e, numbers.Real):
            raise TypeError(f"{form}, got {type(e).__name__} {e!r} in it")
        if not (math.isfinite(e) and 0 <= e < 0.5):
            raise ValueError(f"{form}, got {e!r}")
        out.append(float(e))
    if len(set(out)) != len(out):
        raise ValueError("eps must not repeat a thickness")
    return tuple(out)


#: keyword arguments of find_islands the atlas sets itself
_FL_FIXED = ("protocol", "eps", "max_period", "radius", "progress")


def _check_fl_options(opts) -> dict:
    import inspect

    from flowing_layer import find_islands

    if opts is None:
        return {}
    allowed = [n for n in inspect.signature(find_islands).parameters if n not in _FL_FIXED]
    if not isinstance(opts, dict) or not all(isinstance(k, str) for k in opts):
        raise TypeError(f"fl_options must be a dict of keyword arguments of flowing_layer.find_islands "
                        f"({', '.join(allowed)}), got {type(opts).__name__} {opts!r}")
    bad = [k for k in opts if k not in allowed]
    if bad:
        raise ValueError(f"fl_options: {bad[0]!r} is not an option of flowing_layer.find_islands the atlas "
                         f"passes on; accepted: {', '.join(allowed)}")
    return dict(opts)


def _namer(names):
    """``name(parameter)``: the parameter as the caller calls it (see ``atlas(names=)``)."""
    if names is not None and (not isinstance(names, dict) or not all(isinstance(v, str) for v in names.values())):
        raise TypeError(f"names must be a dict of parameter names to the names to use in messages, got {names!r}")
    names = dict(names or {})
    return lambda p: names.get(p, p)


def _check_store(store, name="store"):
    from pwi_geom import check_output_path

    if store is None:
        return None
    if not isinstance(store, (str, os.PathLike)):
        raise TypeError(f"{name} must be a path (str or os.PathLike) of a zarr store, got {type(store).__name__} "
                        f"{store!r}")
    store = os.fspath(store)
    if not store.rstrip(os.sep).lower().endswith(STORE_SUFFIX):
        raise ValueError(f"{name} {store}: a zarr store's name must end in {STORE_SUFFIX}")
    check_output_path(store, name, directory=True)
    return store.rstrip(os.sep)


def _grid_bytes(n_points: int, variables, n_eps: int) -> float:
    """Memory of the grid's own arrays: the dataset (twice: with a store, the
    template beside the store's values), the symmetry classes and masks."""
    per = sum(np.dtype(dt).itemsize * (n_eps if extra else 1) for dt, _, extra, _ in variables.values())
    return float(n_points) * (2 * per + 2 * 8 + 8 + 3 + 16)


def atlas(theta_z, theta_x, axis_angle=(90,), *, sense: str = "paper", max_period: int = 20,
          min_area: float = 1e-4, phi: bool = False, phi_eps: float = 1e-3, phi_iterations: int = 1000,
          phi_pixels: int = 400, eps=(), fl_max_period: int = 4, fl_options: dict | None = None,
          symmetry: bool = True, store=None,
          executor=None, workers: int | None = None, block_size: int = 64, progress: bool = False,
          confirm: bool = False, names: dict | None = None):
    """The atlas of a grid of protocols, as an :class:`xarray.Dataset`.

    Parameters
    ----------
    theta_z, theta_x, axis_angle : sequences of angles (degrees)
        The grid axes (numbers, decimal strings or fractions; exact).
    sense : {"paper", "right"}
    max_period, min_area : int, float
        Completeness of the cells (as :func:`pwi_geom.find_cells`).
    phi : bool
        Also the sampled coverage Phi (:func:`pwi_geom.backward_coverage`)
        with ``phi_eps`` (radians), ``phi_iterations``, ``phi_pixels``.
    eps : sequence of float
        Flowing-layer thicknesses for the islands (:func:`flowing_layer.find_islands`,
        periods up to ``fl_max_period``, section r = 0.9; ``fl_options``: further
        keyword arguments of ``find_islands``, e.g. ``grid``, ``n_rays``).
    symmetry : bool
        Compute one protocol per conjugacy class present in the grid and fill
        the others (default): the cells by the mirrors and the exchange
        ``theta_z <-> theta_x``, Phi by the mirrors; the islands are always
        computed at every point.  False computes everything everywhere.
    store : path, optional
        A zarr store written block by block (one region of ``theta_z`` rows per
        finished block); an existing store made with the same parameters is
        continued, one made with others is refused.
    executor, workers
        Where the blocks run: None (in this process when ``workers`` is None or
        1, else a local process pool of ``workers``), any
        ``concurrent.futures.Executor`` or a dask ``distributed.Client``.
        Results do not depend on it.  ``workers=None`` runs in this process
        (the ``tumbler atlas`` command passes all usable CPUs by default).
    block_size : int
        Target number of computed protocols per task (whole ``theta_z`` rows).
    confirm : bool
        Run even when the estimated time exceeds a day (:func:`estimate_resources`);
        a run whose local worker processes would not fit in the available
        memory is always refused.
    names : dict, optional
        How the caller names the parameters in error messages, e.g.
        ``{"workers": "--workers", "confirm": "--yes"}`` (the command line
        passes its options); a parameter not in it is named as here.

    Returns
    -------
    xarray.Dataset
        Dimensions ``theta_z``, ``theta_x``, ``axis_angle`` (and ``eps`` for the
        islands); units and completeness in the attributes.
    """
    name = _namer(names)
    if sense not in ("paper", "right"):
        raise ValueError(f"{name('sense')} must be one of ('paper', 'right'), got {sense!r}")
    tz = grid_values(theta_z, "theta_z")
    tx = grid_values(theta_x, "theta_x")
    G = grid_values(axis_angle, "axis_angle")
    max_period = check_int(max_period, name("max_period"), *INT_RANGES["max_period"])
    min_area = check_min_area(min_area)
    block_size = check_int(block_size, name("block_size"), *INT_RANGES["block_size"])
    phi = check_flag(phi, "phi")
    symmetry = check_flag(symmetry, "symmetry")
    progress = check_flag(progress, "progress")
    confirm = check_flag(confirm, "confirm")
    phi_par = None
    if phi:
        from pwi_geom.backward_coverage import check_settings

        e, n, m = check_settings(phi_eps, phi_iterations, phi_pixels)
        phi_par = {"eps": e, "iterations": n, "pixels": m}
    eps = _check_eps(eps)
    fl_options = _check_fl_options(fl_options)
    if eps:
        fl_max_period = check_int(fl_max_period, name("fl_max_period"), *INT_RANGES["fl_max_period"])
    if workers is not None:
        from diffusion import check_workers

        workers = check_workers(workers, name("workers"), local=executor is None)  # a local pool: at most the usable CPUs
    store = _check_store(store, name("store"))

    from diffusion import check_memory, check_time, executor_slots

    size = len(tz) * len(tx) * len(G)
    variables = _variables(phi_par, eps)
    grid_bytes = _grid_bytes(size, variables, len(eps))
    check_memory(grid_bytes, f"the atlas's grid of {size} protocols", "use a smaller grid")
    rep = representatives(tz, tx, G, symmetry, exchange=True)  # the cells: mirrors and the exchange
    flat = np.arange(rep.size).reshape(rep.shape)
    computed = rep == flat
    rep_phi = representatives(tz, tx, G, symmetry, exchange=False) if phi_par is not None else rep
    phi_computed = (rep_phi == flat) if phi_par is not None else np.zeros_like(computed)
    del flat
    work = computed | phi_computed | bool(eps)  # the islands are computed at every point
    per_row = work.reshape(len(tz), -1).sum(axis=1)
    mean_row = max(1.0, float(per_row[per_row > 0].mean()) if np.any(per_row) else 1.0)
    rows = max(1, min(len(tz), int(round(block_size / mean_row)) or 1))
    n_local = 1 if executor is not None or workers is None else min(workers, -(-len(tz) // rows))

    est = estimate_resources(int(computed.sum()), int(phi_computed.sum()), int(work.sum()) * len(eps), phi_par,
                             workers=n_local if executor is None else executor_slots(executor),
                             grid_bytes=grid_bytes)
    # the grid lives in this process whatever the executor; the workers' memory
    # is counted only for local processes (a cluster's memory is the cluster's)
    local = est["memory_bytes"] if executor is None else grid_bytes
    check_memory(local, f"the atlas of {size} protocols ({n_local} process{'es' if n_local > 1 else ''})",
                 f"use a smaller grid, fewer {name('phi_pixels')} or fewer {name('workers')}")
    check_time(est["seconds"], f"the atlas of {size} protocols", confirm=confirm,
               how=f"pass {name('confirm')}" if names and "confirm" in names else "pass confirm=True")
    params = _params(tz, tx, G, sense, max_period, min_area, phi_par, eps, fl_max_period, fl_options, symmetry,
                     block_size)
    template = _template(tz, tx, G, eps, variables, computed, phi_computed, params, rows)
    lock = StoreLock(store).acquire() if store is not None else None
    try:
        missing = {n: v[1] for n, v in variables.items()}
        ds = open_store(store, template, rows, missing) if store is not None else template
        del template
        _compute(ds, store, (tz, tx, G), rows, work, computed, phi_computed, rep, rep_phi, variables,
                 (sense, max_period, float(min_area), phi_par, eps, fl_max_period, fl_options),
                 executor, workers, progress)
    finally:
        if lock is not None:
            lock.release()
    return ds


def _compute(ds, path, axes, rows, work, computed, phi_computed, rep, rep_phi, variables, args, executor,
             workers, progress):
    """Compute the blocks not yet computed and fill each block as soon as the
    blocks its conjugates lie in are computed; write each to the store, values
    before flags."""
    from diffusion import Runner

    tz, tx, G = axes
    n_blocks = ds.sizes["block"]
    per_row = len(tx) * len(G)
    fill_names = [n for n in variables if n not in ("computed", "phi_computed") and n not in FL_VARIABLES]
    srcs = {n: (rep_phi if n in PHI_VARIABLES else rep).ravel() for n in fill_names}
    # which blocks each block's values come from; a block is done once they are computed
    deps = []
    for b in range(n_blocks):
        lo, hi = b * rows * per_row, min(len(tz), (b + 1) * rows) * per_row
        src = np.union1d(rep.ravel()[lo:hi], rep_phi.ravel()[lo:hi]) // per_row // rows
        deps.append(np.unique(src))
    done, comp = ds["block_done"].values, ds["block_computed"].values
    waiting = np.array([int((comp[d] == 0).sum()) for d in deps])
    dependents = [[] for _ in range(n_blocks)]
    for b, d in enumerate(deps):
        if not done[b]:
            for c in d:
                if not comp[c]:
                    dependents[c].append(b)

    def rows_of(b):
        return b * rows, min(len(tz), (b + 1) * rows)

    def fill(b):
        r0, r1 = rows_of(b)
        lo, hi = r0 * per_row, r1 * per_row
        for n in fill_names:
            v = ds[n].values
            flat = v.reshape((-1,) + v.shape[3:])
            src = srcs[n][lo:hi]
            off = src != np.arange(lo, hi)
            flat[lo:hi][off] = flat[src[off]]
        done[b] = 1

    def store(blocks):
        if path is not None and blocks:
            write_blocks(path, ds, blocks, rows)

    def computed_block(b, results) -> list[int]:
        """Put a block's results; returns the blocks to write (it and those it completes)."""
        for i, j, k, s in results:
            _put(ds, i, j, k, s)
        comp[b] = 1
        out = [b]
        for c in dependents[b]:
            waiting[c] -= 1
            if waiting[c] == 0:
                fill(c)
                out.append(c)
        return out

    resumed = [b for b in range(n_blocks) if comp[b] and not done[b] and waiting[b] == 0]
    for b in resumed:  # computed in an earlier run, their fill not stored
        fill(b)
    store(resumed)

    def points(b):
        r0, r1 = rows_of(b)
        idx = np.argwhere(work[r0:r1])
        return [(r0 + i, j, k, tz[r0 + i], tx[j], G[k], bool(computed[r0 + i, j, k]),
                 bool(phi_computed[r0 + i, j, k])) for i, j, k in idx.tolist()]

    todo = [b for b in range(n_blocks) if not comp[b]]
    n_work = [int(work[slice(*rows_of(b))].sum()) for b in todo]
    store([c for b, n in zip(todo, n_work) if n == 0 for c in computed_block(b, [])])
    busy = [b for b, n in zip(todo, n_work) if n]
    if not busy:
        return
    size = dict(zip(todo, n_work))
    with Runner(executor, workers if executor is not None else (workers or 1), max_tasks=len(busy),
                progress=progress, total=sum(size[b] for b in busy), unit="protocol", desc="atlas") as run:
        queue = list(busy)

        def on_done(b, results):
            store(computed_block(b, results))
            run.advance(size[b])

        while queue or run.in_flight:
            while queue and not run.full:
                b = queue.pop(0)
                run.submit(b, _run_block, points(b), *args)
            run.wait(on_done)


#: optimistic single-core rates of this machine (so that a refusal is sure): exact
#: cells of one protocol, Phi pixel-iterations per second, one find_islands call
SECONDS_PER_CELLS = 0.02
PHI_PIXEL_ITERATIONS_PER_SECOND = 2e8
SECONDS_PER_ISLANDS = 0.5
#: memory of one worker process and of one Phi pixel (measured: 0.96 GB at 3000 x 3000)
PROCESS_BYTES = 250e6
PHI_BYTES_PER_PIXEL = 120


def estimate_resources(n_cells: int, n_phi: int, n_islands: int, phi: dict | None, workers: int = 1,
                       grid_bytes: float = 0.0) -> dict:
    """Lower estimate of the wall time (s) and peak memory (bytes) of an atlas
    run computing ``n_cells`` cell searches, ``n_phi`` Phi maps (settings
    ``phi``) and ``n_islands`` island searches on ``workers`` processes,
    with ``grid_bytes`` for the grid's own arrays in the calling process.

    >>> e = estimate_resources(0, 1, 0, {"eps": 1e-3, "iterations": 10 ** 7, "pixels": 20000})
    >>> e["seconds"] > 86400, e["memory_bytes"] > 40e9
    (True, True)
    """
    pix = 0 if phi is None else phi["pixels"] ** 2
    seconds = n_cells * SECONDS_PER_CELLS + n_islands * SECONDS_PER_ISLANDS
    if phi is not None:
        seconds += n_phi * pix * math.pi / 4 * phi["iterations"] / PHI_PIXEL_ITERATIONS_PER_SECOND
    workers = max(1, int(workers))
    return {"seconds": seconds / workers,
            "memory_bytes": grid_bytes + workers * (PROCESS_BYTES + PHI_BYTES_PER_PIXEL * pix)}


# ---------------------------------------------------------------------------
def atlas_json(ds) -> dict:
    """The ``tumbler atlas --json`` object of an atlas dataset: ``grid`` (the
    three axes) and ``protocols`` (one entry per grid point, grid order)."""
    from pwi_geom import json_value

    out = {"grid": {d: [float(x) for x in ds[d].values] for d in DIMS}, "protocols": []}
    for k in ("sense", "max_period", "min_area_sr", "completeness"):
        out[k] = json_value(ds.attrs[k])
    has_phi, has_fl = "phi" in ds, "fl_island_area_sr" in ds
    if has_phi:
        out["phi_settings"] = json.loads(ds.attrs["phi"])
    if has_fl and ds.attrs.get("fl", "not computed") != "not computed":
        out["fl_settings"] = json.loads(ds.attrs["fl"])
    V = {n: ds[n].values for n in ds.data_vars if "block" not in ds[n].dims}
    for i, tz in enumerate(out["grid"]["theta_z"]):
        for j, tx in enumerate(out["grid"]["theta_x"]):
            for k, G in enumerate(out["grid"]["axis_angle"]):
                n = int(V["n_cells"][i, j, k])
                largest = None
                if int(V["largest_period"][i, j, k]) > 0:
                    r = float(V["largest_radius_deg"][i, j, k])
                    largest = {"period": int(V["largest_period"][i, j, k]),
                               "area_sr": float(V["largest_area_sr"][i, j, k]),
                               "radius_deg": None if math.isnan(r) else r,
                               "shape": SHAPES[int(V["largest_shape"][i, j, k])]}
                p = {"theta_z": tz, "theta_x": tx, "axis_angle": G,
                     "coverage_upper": float(V["coverage_upper"][i, j, k]),
                     "cells_area_sr": [float(V["cells_area_lo_sr"][i, j, k]), float(V["cells_area_hi_sr"][i, j, k])],
                     "n_cells": n, "n_orbits": int(V["n_orbits"][i, j, k]),
                     "periodic": bool(V["periodic"][i, j, k]),
                     "periodic_period": int(V["periodic_period"][i, j, k]),
                     "largest": largest, "computed": bool(V["computed"][i, j, k])}
                if has_phi:
                    p["phi"] = float(V["phi"][i, j, k])
                    p["phi_computed"] = bool(V["phi_computed"][i, j, k]) if "phi_computed" in V \
                        else bool(V["computed"][i, j, k])
                if has_fl:
                    fl = []
                    for e, ev in enumerate(ds["eps"].values):
                        lp = int(V["fl_largest_period"][i, j, k, e])
                        no = int(V["fl_n_orbits"][i, j, k, e])
                        fl.append({"eps": float(ev), "island_area_sr": float(V["fl_island_area_sr"][i, j, k, e]),
                                   "n_orbits": None if no < 0 else no,
                                   "largest": None if lp <= 0 else
                                   {"period": lp, "area_sr": float(V["fl_largest_area_sr"][i, j, k, e])}})
                    p["fl"] = fl
                out["protocols"].append(p)
    return json_value(out)
