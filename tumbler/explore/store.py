"""The atlas stores the explorer shows, the one shipped with the package, and
the user's cache folder.

A store is what ``tumbler atlas --out STORE.zarr`` writes (an
:class:`xarray.Dataset` over ``theta_z x theta_x x axis_angle``, with ``eps``
when it has the flowing-layer islands).  Without a store the explorer opens
the small atlas shipped in the package (:data:`DEFAULT_ATLAS`, made by
:mod:`tumbler.explore.make_default_atlas`), saved as one compressed ``.npz``
file (:func:`save_npz`, :func:`load_npz`: every variable, coordinate and
attribute, nothing executable).  Anything the explorer computes and keeps
goes to the user's cache folder (:func:`cache_dir`), never into the package.

Examples
--------
>>> ds = open_store()            # the shipped atlas
>>> float(ds.coverage_upper.sel(theta_z=90, theta_x=90, axis_angle=90))
0.0
>>> [m.key for m in map_choices(ds)]
['coverage_upper', 'largest_period', 'largest_area_sr']
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["DEFAULT_ATLAS", "open_store", "save_npz", "load_npz", "cache_dir", "map_choices", "MapChoice",
           "store_label"]

#: the atlas shipped with the package: G = 90, theta_z and theta_x 0:90:3 (see make_default_atlas)
DEFAULT_ATLAS = Path(__file__).with_name("data") / "atlas_g90_3deg.npz"


@dataclass(frozen=True)
class MapChoice:
    """One quantity the map can show: a store variable (at one eps for the islands)."""

    key: str          # what the page sends back ("fl_island_area_sr@0.15")
    variable: str
    label: str
    eps: float | None = None
    log: bool = False


def map_choices(ds) -> list[MapChoice]:
    """The quantities of ``ds`` the map can show, in the atlas figure's order."""
    out = [MapChoice("coverage_upper", "coverage_upper", "exact mixing bound (coverage upper)"),
           MapChoice("largest_period", "largest_period", "largest cell: period"),
           MapChoice("largest_area_sr", "largest_area_sr", "largest cell: area (sr)", log=True)]
    if "phi" in ds:
        out.append(MapChoice("phi", "phi", "sampled coverage Phi"))
    if "fl_island_area_sr" in ds and "eps" in ds.coords:
        for e in ds["eps"].values:
            out.append(MapChoice(f"fl_island_area_sr@{float(e)!r}", "fl_island_area_sr",
                                 f"flowing-layer island area (sr), eps = {float(e):g}", eps=float(e), log=True))
    return out


def save_npz(ds, path) -> None:
    """Write ``ds`` to one compressed ``.npz`` (arrays, dims, attributes as JSON text)."""
    from pwi_geom import atomic_write

    arrays, meta = {}, {"attrs": dict(ds.attrs), "coords": {}, "data_vars": {}}
    for kind, items in (("coords", ds.coords.items()), ("data_vars", ds.data_vars.items())):
        for name, da in items:
            arrays[f"{kind}/{name}"] = np.asarray(da.values)
            meta[kind][name] = {"dims": list(da.dims), "attrs": _jsonable(da.attrs)}
    meta["attrs"] = _jsonable(meta["attrs"])
    arrays["__meta__"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    atomic_write(path, lambda tmp: np.savez_compressed(tmp, **arrays))


def _jsonable(attrs):
    out = {}
    for k, v in attrs.items():
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out


def load_npz(path):
    """The dataset :func:`save_npz` wrote (no pickles: ``allow_pickle=False``)."""
    import xarray as xr

    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(bytes(z["__meta__"]).decode())
        coords = {n: (m["dims"], z[f"coords/{n}"], m["attrs"]) for n, m in meta["coords"].items()}
        data = {n: (m["dims"], z[f"data_vars/{n}"], m["attrs"]) for n, m in meta["data_vars"].items()}
    return xr.Dataset(data, coords=coords, attrs=meta["attrs"])


def open_store(path=None):
    """An atlas store as a dataset in memory: ``None`` the shipped atlas, a
    ``.npz`` of :func:`save_npz`, or a zarr store of ``tumbler atlas --out``.

    Raises ValueError (one line naming the store) for anything else.
    """
    if path is None:
        return load_npz(DEFAULT_ATLAS)
    p = Path(os.fspath(path))
    if not p.exists():
        raise ValueError(f"store {p}: no such file or folder")
    if p.suffix == ".npz" and p.is_file():
        try:
            ds = load_npz(p)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is refused the same way
            raise ValueError(f"store {p}: not an atlas .npz ({type(exc).__name__})") from None
    else:
        import xarray as xr

        try:
            ds = xr.open_zarr(p, consolidated=False).load()
        except Exception as exc:  # noqa: BLE001
            raise ValueError(f"store {p}: not a zarr atlas store ({type(exc).__name__}); make one with "
                             "tumbler atlas --out STORE.zarr") from None
        from tumbler.atlas import STORE_FORMAT

        fmt = ds.attrs.get("atlas_format", 1)
        if "atlas_parameters" in ds.attrs and fmt != STORE_FORMAT:
            raise ValueError(f"store {p} has atlas store format {fmt}, this tumbler reads format {STORE_FORMAT}; "
                             "rerun its tumbler atlas command into a new store")
    missing = [v for v in ("coverage_upper", "largest_period", "largest_area_sr") if v not in ds]
    if missing or not {"theta_z", "theta_x", "axis_angle"} <= set(ds.dims):
        raise ValueError(f"store {p}: not an atlas store (missing {', '.join(missing) or 'its dimensions'})")
    if "block_done" in ds and not bool(np.all(ds["block_done"].values == 1)):
        done = int(np.sum(ds["block_done"].values == 1))
        raise ValueError(f"store {p}: unfinished ({done} of {ds.sizes['block']} blocks); rerun its tumbler "
                         "atlas command to finish it")
    return ds


def store_label(path) -> str:
    return "the shipped atlas (G = 90, 3-degree grid)" if path is None else os.fspath(path)


def cache_dir() -> Path:
    """The user's cache folder for the explorer (platformdirs), created on first use."""
    import platformdirs

    d = Path(platformdirs.user_cache_dir("tumbler", appauthor=False)) / "explore"
    d.mkdir(parents=True, exist_ok=True)
    return d
