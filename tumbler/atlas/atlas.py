"""The atlas computation, its dataset and its zarr store (see :mod:`tumbler.atlas`)."""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from pwi_geom import check_flag, check_int, check_min_area, renamed

from .core import SHAPES, SYMMETRY_GROUPS, group_representatives, protocol_summary
from .store import FLAGS, STORE_FORMAT, STORE_SUFFIX, StoreLock, open_store, write_blocks

__all__ = ["atlas", "atlas_json", "grid_values", "ATLAS_VARIABLES", "estimate_resources"]

DIMS = ("theta_z", "theta_x", "axis_angle")

_UNSET = object()


@dataclass(frozen=True)
class AtlasVariable:
    """One variable of the atlas: how it is stored, which symmetries may fill
    it, how it is read from a protocol's summary (:func:`protocol_summary`)
    and how it is written to JSON (:func:`atlas_json`).

    ``group`` is a key of :data:`SYMMETRY_GROUPS` (the symmetries that may
    fill it, and the quantities computed together).  ``key`` is its path in
    the summary and in the JSON object of a protocol (a string per dict
    level, an int per list position; each extra dimension, e.g. ``eps``, is
    one list level after the first key, whose entries start with the
    coordinate).  ``put`` turns the summary's value into the stored one
    (default: as is); ``absent`` is stored when an object on the path is None
    (default: the missing value stays).  ``get`` turns a stored value into
    JSON (default: by dtype); when ``null_if`` holds for the stored value the
    enclosing JSON object is null.  ``skip_entry``: a summary entry where
    this value is None is left missing as a whole.  ``flag``: the group's
    "computed directly" flag (set by the atlas, not read from a summary;
    ``fallback``: the variable a dataset without it shows instead).
    ``witness``: present at every point the group computed (the store's
    completeness check).
    """

    dtype: str
    missing: object
    dims: tuple
    attrs: dict
    group: str
    key: tuple
    put: Callable | None = None
    get: Callable | None = None
    absent: object = _UNSET
    null_if: Callable | None = None
    skip_entry: bool = False
    flag: bool = False
    fallback: str | None = None
    witness: bool = False

    def to_json(self, v):
        if self.get is not None:
            return self.get(v)
        return bool(v) if self.dtype == "bool" else int(v) if self.dtype[0] == "i" else float(v)


def _none_if_nan(v):
    v = float(v)
    return None if math.isnan(v) else v


def _caps_mask(caps) -> int:
    from pwi_geom.converged import STOP_REASONS

    return sum(1 << STOP_REASONS.index(c) for c in caps)


def _caps_list(v) -> list | None:
    from pwi_geom.converged import STOP_REASONS

    if int(v) < 0:  # missing
        return None
    return [c for b, c in enumerate(STOP_REASONS) if int(v) >> b & 1]


V = AtlasVariable
_EPS = ("eps",)
#: the table of atlas variables, in the order of the dataset and the JSON
ATLAS_VARIABLES = {
    # the exact cells (fixed limits max_period, min_area): mirrors and exchange
    "coverage_upper": V("f8", np.nan, (), {"units": "1", "long_name": "certified upper bound on the mixing share "
                                          "(1 - area of the cells found / 2 pi)"}, "cells", ("coverage_upper",)),
    "cells_area_lo_sr": V("f8", np.nan, (), {"units": "sr", "long_name": "total cell area, certified lower bound"},
                          "cells", ("cells_area_interval_sr", 0)),
    "cells_area_hi_sr": V("f8", np.nan, (), {"units": "sr", "long_name": "total cell area, certified upper bound"},
                          "cells", ("cells_area_interval_sr", 1)),
    "n_cells": V("i4", -1, (), {"units": "1", "long_name": "number of cells (period <= max_period, "
                                "area upper bound >= min_area)"}, "cells", ("n_cells",), witness=True),
    "n_orbits": V("i4", -1, (), {"units": "1", "long_name": "number of cell orbits"}, "cells", ("n_orbits",)),
    "periodic": V("bool", False, (), {"long_name": "certified periodic: every atom of f^n maps onto itself "
                                      "(a polygonal tiling, coverage exactly 0)"}, "cells", ("periodic",)),
    "periodic_period": V("i4", -1, (), {"units": "iterations", "long_name": "least n <= max_period at which "
                                        "the protocol is certified periodic (0: not found)"}, "cells",
                         ("periodic_period",)),
    "largest_period": V("i4", -1, (), {"units": "iterations", "long_name": "period of the largest cell "
                                       "(0: no cell)"}, "cells", ("largest", "period"), absent=0,
                        null_if=lambda v: v <= 0),
    "largest_area_sr": V("f8", np.nan, (), {"units": "sr", "long_name": "area of the largest cell"}, "cells",
                         ("largest", "area_sr"), absent=np.nan),
    "largest_radius_deg": V("f8", np.nan, (), {"units": "degree", "long_name": "angular radius of the largest "
                                               "cell (discs; NaN for polygons)"}, "cells", ("largest", "radius_deg"),
                            put=lambda r: np.nan if r is None else r, get=_none_if_nan, absent=np.nan),
    "largest_shape": V("i1", -1, (), {"long_name": "shape of the largest cell", "flag_values": [0, 1, 2],
                                      "flag_meanings": " ".join(SHAPES)}, "cells", ("largest", "shape"),
                       put=SHAPES.index, get=lambda v: SHAPES[int(v)], absent=0),
    "computed": V("bool", False, (), {"long_name": "cells computed directly (false: filled from a conjugate "
                                      "protocol by a mirror or the exchange theta_z <-> theta_x)"}, "cells",
                  ("computed",), flag=True),
    # the sampled coverage Phi: mirrors only
    "phi": V("f8", np.nan, (), {"units": "1", "long_name": "sampled coverage Phi of the backward pixel method"},
             "phi", ("phi",), witness=True),
    "phi_computed": V("bool", False, (), {"long_name": "Phi computed directly (false: filled from a mirror "
                                          "image; the exchange is not used for Phi)"}, "phi", ("phi_computed",),
                      flag=True, fallback="computed"),
    # the flowing-layer islands: computed at every point
    "fl_island_area_sr": V("f8", np.nan, _EPS, {"units": "sr", "long_name": "total elliptic island area "
                                                "on the r = 0.9 section (flowing layer), overlapping "
                                                "(nested) islands counted once"}, "fl", ("fl", "island_area_sr")),
    "fl_n_orbits": V("i4", -1, _EPS, {"units": "1", "long_name": "number of elliptic island orbits (-1: "
                                      "single-axis protocol, integrable, no islands to bound)"}, "fl",
                     ("fl", "n_orbits"), get=lambda v: None if v < 0 else int(v), skip_entry=True),
    "fl_largest_period": V("i4", -1, _EPS, {"units": "iterations", "long_name": "period of the largest "
                                            "island (0: none)"}, "fl", ("fl", "largest", "period"), absent=0,
                           null_if=lambda v: v <= 0),
    "fl_largest_area_sr": V("f8", np.nan, _EPS, {"units": "sr", "long_name": "area of the largest island"}, "fl",
                            ("fl", "largest", "area_sr"), absent=np.nan),
    # the converged coverage (tolerance): mirrors only, the bound included (see tumbler.atlas.core)
    "converged_coverage_upper": V("f8", np.nan, (), {"units": "1", "long_name": "converged coverage: certified "
                                                     "upper bound at the period and area limits reached"},
                                  "converged", ("converged", "coverage_upper")),
    "converged_max_period": V("i4", -1, (), {"units": "iterations", "long_name": "converged coverage: period "
                                             "limit reached by the cell search"}, "converged",
                              ("converged", "max_period"), witness=True),
    "converged_min_area_sr": V("f8", np.nan, (), {"units": "sr", "long_name": "converged coverage: area limit "
                                                  "reached by the cell search"}, "converged",
                               ("converged", "min_area")),
    "sampled_coverage": V("f8", np.nan, (), {"units": "1", "long_name": "sampled coverage outside the certified "
                                             "cells (the converged run's lower side)"}, "converged",
                          ("converged", "sampled_coverage")),
    "sampled_iterations": V("i4", -1, (), {"units": "iterations", "long_name": "backward iterations N of "
                                           "sampled_coverage (0: certified periodic, not sampled)"}, "converged",
                            ("converged", "iterations")),
    "coverage_gap": V("f8", np.nan, (), {"units": "1", "long_name": "converged_coverage_upper - "
                                         "sampled_coverage (slightly negative from the pixels)"}, "converged",
                      ("converged", "gap")),
    "converged": V("bool", False, (), {"long_name": "gap at most the tolerance"}, "converged",
                   ("converged", "converged")),
    "converged_stopped_by": V("i1", -1, (), {"long_name": "caps that stopped an unconverged run (0: none)",
                                             "flag_masks": [1, 2, 4, 8, 16], "flag_meanings":
                                             "max_period_limit min_area_limit max_iterations time_budget "
                                             "sampled_stalled"},
                              "converged", ("converged", "stopped_by"), put=_caps_mask, get=_caps_list),
    "outside_share": V("f8", np.nan, (), {"units": "1", "long_name": "pixel share outside the certified cells "
                                          "(converged run)"}, "converged", ("converged", "outside_share")),
    "converged_computed": V("bool", False, (), {"long_name": "converged coverage computed directly (false: "
                                                "filled from a mirror image)"}, "converged",
                            ("converged", "computed"), flag=True),
}
del V

#: the groups of variables in the order of their first variable (a key of SYMMETRY_GROUPS each)
GROUPS = tuple(dict.fromkeys(v.group for v in ATLAS_VARIABLES.values()))


def _flag(group: str) -> str:
    """The name of a group's "computed directly" flag."""
    return next(n for n, v in ATLAS_VARIABLES.items() if v.group == group and v.flag)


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


def _params(tz, tx, G, sense, max_period, min_area, phi, eps, fl_max_period, fl_options, symmetry, block_size,
            converged=None):
    from pwi_geom import format_degrees

    out = {"theta_z": [format_degrees(v) for v in tz], "theta_x": [format_degrees(v) for v in tx],
           "axis_angle": [format_degrees(v) for v in G], "sense": sense, "max_period": max_period,
           "min_area_sr": repr(float(min_area)), "phi": phi, "eps": [repr(float(e)) for e in eps],
           "fl_max_period": fl_max_period if eps else None,
           # the groups of every run, and the converged one when it is computed (a store made before
           # it existed keeps its parameters)
           "symmetry": {g: SYMMETRY_GROUPS[g] for g in GROUPS if g != "converged" or converged is not None}
           if symmetry else "none",
           "block_size": block_size}  # with the grid it fixes the rows per block (the store's chunks)
    if eps:
        out["fl_options"] = {k: fl_options[k] for k in sorted(fl_options or {})}
    if converged is not None:
        out["converged"] = {k: repr(v) if isinstance(v, float) else v for k, v in converged.items()}
    return out


def _fl_settings(params) -> dict:
    """How the islands were found: periods, section, the options of find_islands."""
    return {"max_period": params["fl_max_period"], "section_radius": 0.9, "eps": [float(e) for e in params["eps"]],
            "find_islands_options": params.get("fl_options", {}),
            "total": "overlapping islands counted once (tumbler.atlas.core.union_area_sr)"}


def _variables(groups) -> dict:
    """The table's variables of ``groups`` (table order)."""
    return {n: v for n, v in ATLAS_VARIABLES.items() if v.group in groups}


def _groups(phi, eps, converged=None) -> tuple:
    """The groups of variables a run computes: the cells always, the others when asked for."""
    on = {"cells": True, "phi": phi is not None, "fl": bool(eps), "converged": converged is not None}
    return tuple(g for g in GROUPS if on[g])


def _template(tz, tx, G, eps, variables, computed, params, rows):
    """The dataset of missing values (``computed``: each group's mask of the
    points it computes directly, the group's flag)."""
    import xarray as xr

    shape = (len(tz), len(tx), len(G))
    data = {}
    for name, v in variables.items():
        if v.flag:
            data[name] = (DIMS, computed[v.group].copy(), dict(v.attrs))
            continue
        arr = np.full(shape + tuple(len(eps) for _ in v.dims), v.missing, dtype=v.dtype)
        data[name] = (DIMS + tuple(v.dims), arr, dict(v.attrs))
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
    symmetry = ("none: every grid point computed" if params["symmetry"] == "none" else
                "cells: filled points (computed == false) are conjugate to a computed protocol by the "
                "mirrors (tz, tx, G) ~ (tz, 180 - tx, 180 - G) ~ (180 - tz, tx, 180 - G) ~ "
                "(180 - tz, 180 - tx, G) and the exchange (tz, tx, G) ~ (tx, tz, G); "
                "phi: mirrors only (phi_computed); flowing-layer islands: computed at every point")
    if "converged" in params and params["symmetry"] != "none":
        symmetry += "; converged coverage: mirrors only (converged_computed)"
    ds.attrs.update({
        "title": "tumbler protocol atlas",
        "atlas_format": STORE_FORMAT,
        "sense": params["sense"], "max_period": P, "min_area_sr": A,
        "completeness": f"all cells of period <= {P} and area >= {A} sr",
        "symmetry": symmetry,
        "phi": json.dumps(params["phi"]) if params["phi"] is not None else "not computed",
        "fl": json.dumps(_fl_settings(params)) if params["eps"] else "not computed",
        "atlas_parameters": json.dumps(params, sort_keys=True),
        "references": "Zaman et al., Nat. Commun. 9, 3122 (2018)",
    })
    if "converged" in params:
        ds.attrs["converged"] = json.dumps(params["converged"])
    return ds


def _in(ds) -> dict:
    """The table's variables the dataset holds."""
    return {n: v for n, v in ATLAS_VARIABLES.items() if n in ds}


def _at(obj, path):
    """The value at ``path`` in a summary; ``_UNSET`` when an object on the way is None."""
    for part in path:
        if obj is None:
            return _UNSET
        obj = obj[part]
    return obj


def _store(arr, idx, v, x):
    if x is _UNSET:
        if v.absent is _UNSET:
            return
        x = v.absent
    elif v.put is not None:
        x = v.put(x)
    elif x is None:
        return
    arr[idx] = x


def _put(ds, i, j, k, s, variables=None):
    """Write one protocol summary (the parts it holds) into the dataset
    arrays, each variable as the table says (:class:`AtlasVariable`)."""
    variables = _in(ds) if variables is None else variables
    skips = {}
    for name, v in variables.items():
        if v.flag or v.key[0] not in s:
            continue
        if not v.dims:
            _store(ds[name].values, (i, j, k), v, _at(s, v.key))
            continue
        top = v.key[0]
        if top not in skips:  # the entries left missing as a whole
            keys = [u.key[1:] for u in ATLAS_VARIABLES.values() if u.skip_entry and u.key[0] == top]
            skips[top] = [any(_at(entry, kk) is None for kk in keys) for entry in s[top]]
        for e, entry in enumerate(s[top]):
            if not skips[top][e]:
                _store(ds[name].values, (i, j, k, e), v, _at(entry, v.key[1:]))


def _put_cells(ds, i, j, k, s):
    """Write the cells of one protocol summary."""
    _put(ds, i, j, k, s, _variables(("cells",)))


def _run_block(points, sense, max_period, min_area, phi, eps, fl_max_period, fl_options, converged=None):
    """Worker task: the summaries of a list of ``(i, j, k, tz, tx, G, groups)``
    (the groups of variables computed directly at that point; the islands
    are computed at every point)."""
    from pwi_geom import Protocol

    return [(i, j, k, protocol_summary(Protocol(tz, tx, G, sense), max_period, min_area,
                                       phi=phi if "phi" in todo else None, eps=eps, fl_max_period=fl_max_period,
                                       fl_options=fl_options, cells="cells" in todo,
                                       converged=converged if "converged" in todo else None))
            for i, j, k, tz, tx, G, todo in points]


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


def _check_converged(tolerance, max_period_limit, min_area, min_area_limit, max_iterations, eps, pixels) -> dict:
    """The keyword arguments of :func:`pwi_geom.converged_coverage` for the atlas, validated."""
    from pwi_geom.backward_coverage import check_settings
    from pwi_geom.converged import DEFAULT_START_PERIOD
    from pwi_geom import check_int, check_real

    tolerance = check_real(tolerance, "tolerance", 0.0, 1.0, hi_open=False, what="a number")
    P = check_int(max_period_limit, "max_period_limit", 1, 100000)
    A = float(min_area)
    Amin = A if min_area_limit is None else check_real(min_area_limit, "min_area_limit", 0.0, A, lo_open=False,
                                                       hi_open=False, what="a number")
    N = check_int(max_iterations, "max_iterations", 1, 10 ** 7)
    if isinstance(eps, bool) or not isinstance(eps, (int, float, np.floating, np.integer)) \
            or not math.isfinite(eps) or not 0 < eps < math.pi / 2:
        raise ValueError(f"coverage_surface_distance must be an angle in radians in (0, pi/2), got {eps!r}")
    if isinstance(pixels, bool) or not isinstance(pixels, (int, np.integer)) or not 2 <= pixels <= 20000:
        raise ValueError(f"coverage_pixels must be an integer in [2, 20000], got {pixels!r}")
    e, _, m = check_settings(eps, 1, pixels)
    return {"tolerance": tolerance, "max_period_limit": P, "min_area": A, "min_area_limit": Amin, "surface_distance": e,
            "pixels": m, "max_iterations": N, "start_period": min(DEFAULT_START_PERIOD, P)}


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
    per = sum(np.dtype(v.dtype).itemsize * (n_eps if v.dims else 1) for v in variables.values())
    return float(n_points) * (2 * per + 2 * 8 + 8 + 3 + 16)


@renamed(phi_eps="phi_surface_distance")
def atlas(theta_z, theta_x, axis_angle=(90,), *, sense: str = "paper", max_period: int = 20,
          min_area: float = 1e-4, phi: bool = False, phi_surface_distance: float = 1e-3, phi_iterations: int = 1000,
          phi_pixels: int = 400, eps=(), fl_max_period: int = 4, fl_options: dict | None = None,
          symmetry: bool = True, store=None, tolerance: float | None = None, max_period_limit: int = 40,
          min_area_limit: float | None = None, max_iterations: int = 100000, coverage_surface_distance: float = 1e-3,
          coverage_pixels: int = 400,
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
        with ``phi_surface_distance`` (radians), ``phi_iterations``, ``phi_pixels``.
    eps : sequence of float
        Flowing-layer thicknesses for the islands (:func:`flowing_layer.find_islands`,
        periods up to ``fl_max_period``, section r = 0.9; ``fl_options``: further
        keyword arguments of ``find_islands``, e.g. ``grid``, ``n_rays``).
    symmetry : bool
        Compute one protocol per conjugacy class present in the grid and fill
        the others (default): the cells by the mirrors and the exchange
        ``theta_z <-> theta_x``, Phi and the converged coverage by the mirrors;
        the islands are always computed at every point (the table
        :data:`ATLAS_VARIABLES` says which group each variable belongs to,
        :data:`~tumbler.atlas.core.SYMMETRY_GROUPS` what each group may use).
        False computes everything everywhere.
    tolerance : float, optional
        Also the converged coverage (:func:`pwi_geom.converged_coverage`, as
        ``tumbler coverage``): the period limit of the cell search (from 10,
        starting at ``min_area``) and the iterations of the sampled estimate
        (``coverage_surface_distance``, ``coverage_pixels``) are raised until the gap is at
        most ``tolerance`` or a cap is reached: ``max_period_limit``,
        ``min_area_limit`` (default ``min_area``: not lowered),
        ``max_iterations``.  Stored: the bound, the period and area limits
        reached, the sampled estimate and its iterations, the gap, the
        converged flag and the caps that stopped it.  The time is estimated
        at the caps (:func:`estimate_resources`) and refused as every run.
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

        e, n, m = check_settings(phi_surface_distance, phi_iterations, phi_pixels)
        phi_par = {"eps": e, "iterations": n, "pixels": m}
    conv = None if tolerance is None else _check_converged(tolerance, max_period_limit, min_area, min_area_limit,
                                                            max_iterations, coverage_surface_distance, coverage_pixels)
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
    groups = _groups(phi_par, eps, conv)
    variables = _variables(groups)
    grid_bytes = _grid_bytes(size, variables, len(eps))
    check_memory(grid_bytes, f"the atlas's grid of {size} protocols", "use a smaller grid")
    # each group's representatives (the symmetries it may use, SYMMETRY_GROUPS) and its computed points
    reps, computed = {}, {}
    flat = np.arange(size).reshape(len(tz), len(tx), len(G))
    for g in groups:
        reps[g] = group_representatives(g, tz, tx, G, symmetry)
        computed[g] = reps[g] == flat
    del flat
    work = np.logical_or.reduce([computed[g] for g in groups])
    per_row = work.reshape(len(tz), -1).sum(axis=1)
    mean_row = max(1.0, float(per_row[per_row > 0].mean()) if np.any(per_row) else 1.0)
    rows = max(1, min(len(tz), int(round(block_size / mean_row)) or 1))
    n_local = 1 if executor is not None or workers is None else min(workers, -(-len(tz) // rows))

    def n(g):
        return int(computed[g].sum()) if g in computed else 0

    est = estimate_resources(n("cells"), n("phi"), n("fl") * len(eps), phi_par,
                             workers=n_local if executor is None else executor_slots(executor),
                             grid_bytes=grid_bytes, n_converged=n("converged"), converged=conv)
    # the grid lives in this process whatever the executor; the workers' memory
    # is counted only for local processes (a cluster's memory is the cluster's)
    local = est["memory_bytes"] if executor is None else grid_bytes
    check_memory(local, f"the atlas of {size} protocols ({n_local} process{'es' if n_local > 1 else ''})",
                 f"use a smaller grid, fewer {name('phi_pixels')}"
                 + (f" or {name('coverage_pixels')}" if conv else "") + f" or fewer {name('workers')}")
    check_time(est["seconds"], f"the atlas of {size} protocols", confirm=confirm,
               how=f"pass {name('confirm')}" if names and "confirm" in names else "pass confirm=True")
    params = _params(tz, tx, G, sense, max_period, min_area, phi_par, eps, fl_max_period, fl_options, symmetry,
                     block_size, conv)
    template = _template(tz, tx, G, eps, variables, computed, params, rows)
    lock = StoreLock(store).acquire() if store is not None else None
    try:
        missing = {n: v.missing for n, v in variables.items()}
        checks = [(n, _flag(v.group)) for n, v in variables.items() if v.witness]
        ds = open_store(store, template, rows, missing, checks) if store is not None else template
        del template
        _compute(ds, store, (tz, tx, G), rows, work, computed, reps, variables,
                 (sense, max_period, float(min_area), phi_par, eps, fl_max_period, fl_options, conv),
                 executor, workers, progress)
    finally:
        if lock is not None:
            lock.release()
    return ds


def spread_order(n: int) -> list[int]:
    """``0 .. n-1`` coarse to fine: the van der Corput order (indices sorted by
    their bit-reversed value), so that every prefix is spread over the range.

    >>> spread_order(8)
    [0, 4, 2, 6, 1, 5, 3, 7]
    >>> spread_order(5), spread_order(1), spread_order(0)
    ([0, 4, 2, 1, 3], [0], [])
    >>> sorted(spread_order(91)) == list(range(91))
    True
    """
    bits = max(1, (n - 1).bit_length())
    return sorted(range(n), key=lambda i: int(format(i, f"0{bits}b")[::-1], 2))


def _compute(ds, path, axes, rows, work, computed, reps, variables, args, executor, workers, progress):
    """Compute the blocks not yet computed and fill each block as soon as the
    blocks its conjugates lie in are computed; write each to the store, values
    before flags.  Blocks are computed coarse to fine (:func:`spread_order`):
    the store of an interrupted run covers the grid evenly, and its time per
    block is a sample of the whole run's."""
    from diffusion import Runner

    tz, tx, G = axes
    n_blocks = ds.sizes["block"]
    per_row = len(tx) * len(G)
    # the table says which variables are filled, and from which representatives
    fill_names = [n for n, v in variables.items() if not v.flag and SYMMETRY_GROUPS[v.group] != "none"]
    srcs = {n: reps[variables[n].group].ravel() for n in fill_names}
    # which blocks each block's values come from; a block is done once they are computed
    deps = []
    for b in range(n_blocks):
        lo, hi = b * rows * per_row, min(len(tz), (b + 1) * rows) * per_row
        src = np.unique(np.concatenate([r.ravel()[lo:hi] for r in reps.values()])) // per_row // rows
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
        return [(r0 + i, j, k, tz[r0 + i], tx[j], G[k],
                 tuple(g for g, c in computed.items() if c[r0 + i, j, k])) for i, j, k in idx.tolist()]

    todo = [b for b in range(n_blocks) if not comp[b]]
    n_work = [int(work[slice(*rows_of(b))].sum()) for b in todo]
    store([c for b, n in zip(todo, n_work) if n == 0 for c in computed_block(b, [])])
    busy = [b for b, n in zip(todo, n_work) if n]
    if not busy:
        return
    size = dict(zip(todo, n_work))
    with Runner(executor, workers if executor is not None else (workers or 1), max_tasks=len(busy),
                progress=progress, total=sum(size[b] for b in busy), unit="protocol", desc="atlas") as run:
        queue = [busy[i] for i in spread_order(len(busy))]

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
                       grid_bytes: float = 0.0, n_converged: int = 0, converged: dict | None = None) -> dict:
    """Lower estimate of the wall time (s) and peak memory (bytes) of an atlas
    run computing ``n_cells`` cell searches, ``n_phi`` Phi maps (settings
    ``phi``) and ``n_islands`` island searches on ``workers`` processes,
    with ``grid_bytes`` for the grid's own arrays in the calling process,
    and ``n_converged`` converged coverages (settings ``converged``, the
    keyword arguments of :func:`pwi_geom.converged_coverage`), each
    estimated at its caps as ``tumbler coverage`` (:func:`pwi_geom.converged_cost`).

    >>> e = estimate_resources(0, 1, 0, {"eps": 1e-3, "iterations": 10 ** 7, "pixels": 20000})
    >>> e["seconds"] > 86400, e["memory_bytes"] > 40e9
    (True, True)
    """
    pix = 0 if phi is None else phi["pixels"] ** 2
    seconds = n_cells * SECONDS_PER_CELLS + n_islands * SECONDS_PER_ISLANDS
    if phi is not None:
        seconds += n_phi * pix * math.pi / 4 * phi["iterations"] / PHI_PIXEL_ITERATIONS_PER_SECOND
    conv_bytes = 0.0
    if converged is not None:
        from pwi_geom import converged_cost

        c = converged
        s1, conv_bytes = converged_cost(c["max_period_limit"], c["min_area"], c["min_area_limit"], c["pixels"],
                                        c["max_iterations"])
        seconds += n_converged * s1
    workers = max(1, int(workers))
    return {"seconds": seconds / workers,
            "memory_bytes": grid_bytes + workers * (PROCESS_BYTES + max(PHI_BYTES_PER_PIXEL * pix, conv_bytes))}


# ---------------------------------------------------------------------------
def _place(obj, path, value):
    """Set ``value`` at ``path`` in a JSON object, making the dicts (str
    parts) and lists (int parts) on the way; returns the enclosing object's
    container and key."""
    up = None
    for n, part in enumerate(path):
        last = n == len(path) - 1
        if isinstance(obj, list):
            obj.extend([None] * (part + 1 - len(obj)))
        elif part not in obj:
            obj[part] = None
        if last:
            obj[part] = value
            return up
        if obj[part] is None:
            obj[part] = [] if isinstance(path[n + 1], int) else {}
        up = (obj, part)
        obj = obj[part]
    return up


def atlas_json(ds) -> dict:
    """The ``tumbler atlas --json`` object of an atlas dataset: ``grid`` (the
    three axes, floats in degrees), ``grid_exact`` (the same angles as exact
    texts, ``"57"``, ``"115/2"``, ``"acos(1/3)"``) and ``protocols`` (one entry per grid point, grid order),
    each protocol's entries as the table :data:`ATLAS_VARIABLES` says."""
    from pwi_geom import json_value

    out = {"grid": {d: [float(x) for x in ds[d].values] for d in DIMS}, "protocols": []}
    params = json.loads(ds.attrs.get("atlas_parameters", "{}"))
    if all(d in params and len(params[d]) == ds.sizes[d] for d in DIMS):
        # the exact angles as written (degrees, or acos(1/3) and the like): the grid's floats are their values
        out["grid_exact"] = {d: params[d] for d in DIMS}
    for k in ("sense", "max_period", "min_area_sr", "completeness"):
        out[k] = json_value(ds.attrs[k])
    if "phi" in ds:
        # the store's attribute keeps the key of atlas format 2 ("eps"); JSON speaks the library's name
        out["phi_settings"] = {("surface_distance" if k == "eps" else k): v
                               for k, v in json.loads(ds.attrs["phi"]).items()}
    if "fl_island_area_sr" in ds and ds.attrs.get("fl", "not computed") != "not computed":
        out["fl_settings"] = json.loads(ds.attrs["fl"])
    if "converged" in ds and "converged" in ds.attrs:
        out["converged_settings"] = json.loads(ds.attrs["converged"])
    present = {v.group for n, v in ATLAS_VARIABLES.items() if n in ds and not v.flag}
    specs = [(n if n in ds else v.fallback, v) for n, v in ATLAS_VARIABLES.items()
             if v.group in present and (n in ds or v.fallback in ds)]
    vals = {src: ds[src].values for src, _ in specs}
    coords = {d: [float(x) for x in ds[d].values] for v in ATLAS_VARIABLES.values() for d in v.dims if d in ds}
    for i, tz in enumerate(out["grid"]["theta_z"]):
        for j, tx in enumerate(out["grid"]["theta_x"]):
            for k, G in enumerate(out["grid"]["axis_angle"]):
                p = {"theta_z": tz, "theta_x": tx, "axis_angle": G}
                nulls = []
                for src, v in specs:
                    x = vals[src][i, j, k]
                    if v.dims:  # one list level per extra dimension, entries starting with the coordinate
                        d = v.dims[0]
                        entries = p.setdefault(v.key[0], [{d: c} for c in coords[d]])
                        where = [(entries[e], v.key[1:], x[e]) for e in range(len(entries))]
                    else:
                        where = [(p, v.key, x)]
                    for obj, path, raw in where:
                        up = _place(obj, path, v.to_json(raw))
                        if v.null_if is not None and v.null_if(raw):
                            nulls.append(up)
                for obj, key in nulls:
                    obj[key] = None
                out["protocols"].append(p)
    return json_value(out)
