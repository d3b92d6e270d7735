"""Experimental tracer tracks: read, validate, classify, and the same statistics.

CSV format: a header row, then one row per iteration.  Columns (names are
case-insensitive; others are ignored):

* ``iteration`` (or ``iter``): integers, consecutive and increasing; the
  first row is the initial position ``L_0``;
* positions, either 3-D ``x, y, z`` (``y`` vertical, the bed is ``y <= 0``),
  or the bottom view ``x, z`` of the X-ray images; in millimetres
  (``units="mm"``, with the tumbler radius ``radius_mm``, default 70) or in
  units of R (``units="R"``).

A bottom-view point is lifted onto the tracer's sphere of radius ``radius``
(default 0.9, where the paper's tracer rides): ``y = -sqrt(radius^2 - x^2 -
z^2)``.  Points whose horizontal radius exceeds ``radius`` are an error (they
are not silently moved); pass a larger ``radius``, 3-D positions, or
``beyond_shell="rim"`` to place them on the free surface (``y = 0``) at their
measured horizontal position -- the number so placed is reported
(``Track.n_on_rim``).

Examples
--------
>>> import io
>>> from diffusion.tracks import read_track
>>> tr = read_track(io.StringIO("iteration,x,z\\n0,0,0\\n1,10,5\\n"), units="mm")
>>> tr.iteration.tolist(), tr.n_iter, tr.positions.shape
([0, 1], 1, (2, 3))
>>> read_track(io.StringIO("iteration,x\\n0,1\\n"))
Traceback (most recent call last):
...
ValueError: track <stream>: missing position columns: need x, y, z (3-D) or x, z (bottom view); found columns ['iteration', 'x']
"""

from __future__ import annotations

import csv
import functools
import io
import math
import os
import warnings
from dataclasses import dataclass

import numpy as np
from pwi_geom import check_real, renamed

__all__ = ["Track", "read_track", "classify_track", "track_statistics", "comparison_table"]

_TOL = 1e-6


@dataclass
class Track:
    """A validated track of ``n`` rows.

    Attributes
    ----------
    iteration : ndarray (n,) of int64
        The iteration number of each row (the CSV column ``iteration``),
        consecutive and increasing.
    positions : ndarray (n, 3)
        In units of R.
    view : {"3d", "bottom"}
    source : str
        The file name.
    n_on_rim : int
        Bottom-view points placed on the rim (``beyond_shell="rim"``).
    n_iter : int
        The number of iterations the track spans, ``n - 1`` (a property).

    Notes
    -----
    The rename of 0.2 takes two releases, because the new name of the count
    is the old name of the array:

    * 0.2: the array is :attr:`iteration`; ``iterations`` (attribute, and the
      keyword of the constructor) is its deprecated alias, with a
      :class:`DeprecationWarning`; the count is :attr:`n_iter`, without a
      warning.
    * the next release: ``iterations`` is the count and ``n_iter`` its
      deprecated alias.
    """

    iteration: np.ndarray
    positions: np.ndarray
    view: str
    source: str
    n_on_rim: int = 0

    @property
    def n_iter(self) -> int:
        """The number of iterations the track spans (rows - 1).

        Not deprecated in 0.2: its new name ``iterations`` is still the
        deprecated alias of :attr:`iteration`.  In the next release the count
        is ``Track.iterations`` and ``n_iter`` its deprecated alias."""
        return int(len(self.iteration) - 1)

    @property
    def iterations(self) -> np.ndarray:
        """Deprecated alias of :attr:`iteration`, the array (renamed in tumbler 0.2).

        In the next release ``Track.iterations`` is the number of iterations,
        today :attr:`n_iter`."""
        warnings.warn(_ITERATIONS_RENAMED, DeprecationWarning, stacklevel=2)
        return self.iteration

    iterations.fget.__deprecated_alias__ = "iteration"


_ITERATIONS_RENAMED = ("Track.iterations (the array of iteration numbers) is renamed Track.iteration; in the next "
                       "release Track.iterations will be the number of iterations, today Track.n_iter")


def _accept_iterations_keyword(init):
    """The constructor's keyword ``iterations`` (the array, 0.2: ``iteration``)
    with a DeprecationWarning; the signature shown is the new one."""
    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        if "iterations" in kwargs:
            if args or "iteration" in kwargs:
                raise TypeError("Track() got both 'iterations' (deprecated) and 'iteration'")
            warnings.warn("Track(): the parameter 'iterations' is deprecated, use 'iteration' (the array of "
                          "iteration numbers; renamed in tumbler 0.2)", DeprecationWarning, stacklevel=2)
            kwargs["iteration"] = kwargs.pop("iterations")
        init(self, *args, **kwargs)

    __init__.__renamed__ = {"iterations": "iteration"}
    return __init__


Track.__init__ = _accept_iterations_keyword(Track.__init__)


def _num(x, name):
    return check_real(x, name, what="a finite number")


def _decode(data, where: str) -> str:
    """Text of a track file: UTF-8 (a byte-order mark is dropped); binary
    data and UTF-16/32 (NUL bytes) are refused with the file's name."""
    if isinstance(data, str):
        if "\x00" in data:
            raise ValueError(f"{where}: contains NUL characters; not a text CSV file (binary, or "
                             "UTF-16: save it as UTF-8)")
        return data[1:] if data.startswith("\ufeff") else data
    if not isinstance(data, (bytes, bytearray)):
        raise TypeError(f"{where}: the stream returned {type(data).__name__}, not text")
    if b"\x00" in data or data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ValueError(f"{where}: not a UTF-8 text file (binary, or UTF-16: save it as UTF-8)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{where}: not a UTF-8 text file (byte {exc.start} cannot be decoded); "
                         "save it as UTF-8 CSV") from None


@renamed(shell="radius")
def read_track(source, *, units: str = "mm", radius_mm: float = 70.0, radius: float = 0.9,
               beyond_shell: str = "error") -> Track:
    """Read and validate a track CSV (file name, path or text stream).

    Parameters
    ----------
    source : str, path or file-like
    units : {"mm", "R"}
    radius_mm : float
        Tumbler radius in mm (``units="mm"``), > 0.
    radius : float
        Radius (units of R) of the sphere a bottom-view point is lifted onto, in (0, 1]
        (``shell``: its deprecated name).
    beyond_shell : {"error", "rim"}
        Bottom view: what to do with a point whose horizontal radius exceeds
        ``radius`` (but not 1): raise, or place it on the rim ``y = 0``.

    Raises
    ------
    OSError
        The file cannot be opened (e.g. ``FileNotFoundError``).
    TypeError
        ``source`` is neither a path nor a stream.
    ValueError
        An unreadable, binary or non-UTF-8 file (named in the message), missing columns, non-numeric values, NaN, positions outside the
        tumbler (or the shell, for the bottom view), iterations not
        consecutive increasing integers, fewer than one row.
    """
    if beyond_shell not in ("error", "rim"):
        raise ValueError(f"beyond_shell must be 'error' or 'rim', got {beyond_shell!r}")
    if units not in ("mm", "R"):
        raise ValueError(f"units must be 'mm' or 'R', got {units!r}")
    radius_mm = _num(radius_mm, "radius_mm")
    if radius_mm <= 0:
        raise ValueError(f"radius_mm must be > 0, got {radius_mm!r}")
    radius = _num(radius, "radius")
    if not 0 < radius <= 1:
        raise ValueError(f"radius must be in (0, 1] (units of R), got {radius!r}")
    if isinstance(source, (str, os.PathLike)):
        name = os.fspath(source)
        if not name:
            raise ValueError("source must name a track file, got an empty path")
        with open(name, "rb") as f:  # a missing file raises FileNotFoundError (with its name)
            text = f.read()
    elif callable(getattr(source, "read", None)):
        name = str(getattr(source, "name", "<stream>"))
        text = source.read()
    else:
        raise TypeError(f"source must be a file name, a path or a text stream, got {type(source).__name__}")
    where = f"track {name}"
    text = _decode(text, where)
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        numbered = [(reader.line_num, r) for r in reader if any(c.strip() for c in r)]
    except csv.Error as exc:
        raise ValueError(f"{where}: not a CSV file ({exc})") from None
    rows = [r for _, r in numbered]
    lines = [n for n, _ in numbered[1:]]  # physical line number of each data row (blank lines skipped)
    if not rows:
        raise ValueError(f"{where}: the file is empty (need a header row and at least one data row)")
    header = [h.strip().lower() for h in rows[0]]
    col = {}
    for i, h in enumerate(header):
        key = {"iter": "iteration"}.get(h, h)
        if key in col:
            raise ValueError(f"{where}: column {h!r} appears twice")
        col[key] = i
    if "iteration" not in col:
        raise ValueError(f"{where}: missing column 'iteration'; found columns {header}")
    if all(k in col for k in "xyz"):
        view, names = "3d", ["x", "y", "z"]
    elif "x" in col and "z" in col:
        view, names = "bottom", ["x", "z"]
    else:
        raise ValueError(f"{where}: missing position columns: need x, y, z (3-D) or x, z (bottom view); "
                         f"found columns {header}")
    data = rows[1:]
    if not data:
        raise ValueError(f"{where}: no data rows after the header")
    its, vals = [], []
    for ln, r in zip(lines, data):
        if len(r) < len(header):
            raise ValueError(f"{where}, line {ln}: expected {len(header)} fields, got {len(r)}")
        s = r[col["iteration"]].strip()
        try:
            itv = float(s)
        except ValueError:
            raise ValueError(f"{where}, line {ln}: iteration {s!r} is not a number") from None
        if not math.isfinite(itv) or itv != int(itv):
            raise ValueError(f"{where}, line {ln}: iteration must be an integer, got {s!r}")
        its.append(int(itv))
        v = []
        for c in names:
            s = r[col[c]].strip()
            try:
                x = float(s)
            except ValueError:
                raise ValueError(f"{where}, line {ln}: {c} = {s!r} is not a number") from None
            if not math.isfinite(x):
                raise ValueError(f"{where}, line {ln}: {c} is NaN or infinite")
            v.append(x)
        vals.append(v)
    it = np.array(its, dtype=np.int64)
    d = np.diff(it)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        raise ValueError(f"{where}, line {lines[i + 1]}: iterations must increase (got {it[i + 1]} after {it[i]})")
    if np.any(d != 1):
        i = int(np.argmax(d != 1))
        raise ValueError(f"{where}, line {lines[i + 1]}: iterations must be consecutive (got {it[i + 1]} after "
                         f"{it[i]}; missing frames are not supported)")
    a = np.array(vals, dtype=float)
    if units == "mm":
        if np.max(np.abs(a)) <= 1.0:
            raise ValueError(f"{where}: every position is within 1 mm of the centre of a {radius_mm:g} mm "
                             "tumbler; are they in units of R? then read them with units='R'")
        a = a / radius_mm
    if view == "3d":
        pos = a
        r = np.linalg.norm(pos, axis=1)
        bad = (r > 1 + _TOL) | (pos[:, 1] > _TOL)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ValueError(f"{where}, line {lines[i]}: position outside the bed (|p| = {r[i]:.4g} R, "
                             f"y = {pos[i, 1]:.4g} R; need |p| <= 1 and y <= 0)")
        if np.any(r == 0):
            raise ValueError(f"{where}, line {lines[int(np.argmax(r == 0))]}: position at the centre "
                             "(no direction)")
    else:
        rho = np.hypot(a[:, 0], a[:, 1])
        if np.any(rho > 1 + _TOL):
            i = int(np.argmax(rho > 1 + _TOL))
            raise ValueError(f"{where}, line {lines[i]}: position outside the tumbler (horizontal radius "
                             f"{rho[i]:.4g} R > 1)")
        beyond = rho > radius + _TOL
        if np.any(beyond) and beyond_shell == "error":
            i = int(np.argmax(beyond))
            raise ValueError(f"{where}, line {lines[i]}: horizontal radius {rho[i]:.4g} R exceeds the "
                             f"tracer shell of radius {radius} R; pass a larger radius, 3-D positions or "
                             "beyond_shell='rim'")
        y = -np.sqrt(np.maximum(radius * radius - rho * rho, 0.0))
        y[beyond] = 0.0
        pos = np.column_stack([a[:, 0], y, a[:, 1]])
        if np.any(np.linalg.norm(pos, axis=1) == 0):
            raise ValueError(f"{where}, line {lines[int(np.argmax(np.linalg.norm(pos, axis=1) == 0))]}: "
                             "position at the centre (no direction)")
        return Track(it, pos, view, name, int(beyond.sum()))
    return Track(it, pos, view, name)


def classify_track(track: Track, regions) -> np.ndarray:
    """Member labels (``-1`` outside) of each row of a track."""
    from .membership import RegionSet

    rs = regions if isinstance(regions, RegionSet) else RegionSet(regions)
    return rs.classify(track.positions)


def track_statistics(track: Track, protocol, eps: float = 0.0, regions=None, *, max_period: int = 4,
                     min_area: float = 0.01):
    """Classify a track into the islands of a protocol and compute the sojourn
    statistics (the same :class:`~diffusion.SojournStats` as the simulations).

    Returns ``(stats, labels, regions)``.
    """
    from flowing_layer import check_eps

    from .langevin import StochasticModel
    from .membership import RegionSet
    from .sojourns import sojourns_from_labels
    from .study import default_regions

    eps = check_eps(eps)
    if regions is None:
        regions = default_regions(protocol, eps, max_period=max_period, min_area=min_area)
    if not isinstance(regions, RegionSet):
        regions = RegionSet(regions, mapper=StochasticModel(protocol, eps, 0.0).map_deterministic)
    labels = regions.classify(track.positions)
    return sojourns_from_labels(labels, regions), labels, regions


def comparison_table(experiment, model) -> list[dict]:
    """One row per quantity: experiment value against the model's distribution.

    Parameters
    ----------
    experiment : SojournStats
        Of one track (one tracer).
    model : dict
        Output of :func:`~diffusion.virtual_experiment` (same regions).

    Returns
    -------
    list of dict
        ``quantity``, ``experiment``, ``model_median``, ``model_p5``,
        ``model_p95``, ``percentile`` (share of repeats below the experiment).
    """
    names = list(experiment.names)
    if list(model["names"]) != names:
        raise ValueError(f"experiment and model have different island sets: {names} vs {model['names']}")
    rows = []

    def row(q, e, dist):
        dist = np.asarray(dist, float)
        dist = dist[np.isfinite(dist)]
        if dist.size == 0:
            rows.append({"quantity": q, "experiment": e, "model_median": None, "model_p5": None,
                         "model_p95": None, "percentile": None})
            return
        p5, p50, p95 = np.percentile(dist, [5, 50, 95])
        rows.append({"quantity": q, "experiment": e, "model_median": float(p50), "model_p5": float(p5),
                     "model_p95": float(p95),
                     "percentile": None if not math.isfinite(e) else float(np.mean(dist < e) + 0.5 * np.mean(dist == e))})

    for s, n in enumerate(names):
        row(f"iterations in {n}", float(experiment.time_in[0, s]), model["time_in"][:, s])
        v = experiment.visits[0, s]
        row(f"mean per visit in {n}", float(experiment.time_in[0, s] / v) if v else float("nan"),
            model["mean_per_visit"][:, s])
    row("iterations outside", float(experiment.outside_time()[0]), model["outside"])
    return rows
