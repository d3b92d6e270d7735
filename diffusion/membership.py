"""Island membership: which region (island or cell) a tracer is in.

A study takes a list of *regions*: any object of the region interface
:class:`pwi_geom.Region` -- ``pwi_geom`` cells (eps = 0), ``flowing_layer``
islands and island tubes (eps > 0), the :class:`DiscRegion` of this module
or one of your own -- with ``period``, ``orbit`` (a label shared by the
members of one periodic orbit), ``member``, ``center_float``, ``area_sr``,
``radius_deg`` and a vectorised ``contains(points, *, validate=True)``.
:class:`RegionSet` turns such a list into integer tables so the eps = 0 and
eps > 0 models share all the bookkeeping:

* every region is a *member* (index ``0..M-1``); a point outside all of
  them has label ``-1``; if regions overlap, the first one listed wins;
* the members of one orbit form one *island set* (index ``0..S-1``): a
  period-``p`` island set is one region for residence times;
* ``successor[m]`` is the member that the deterministic map sends member
  ``m`` to: from the regions' ``member`` when every region has one
  (``flowing_layer`` islands), else found by mapping the member's centre
  with ``mapper``; ``-1`` when unknown (then any member of the same set
  continues the sojourn).

When every region is a disc (:func:`is_disc`: a :class:`DiscRegion` or a
disc cell) the points are classified by a compiled kernel from
``center_float`` and ``radius_deg``; otherwise by each region's
``contains``.

Examples
--------
>>> import numpy as np
>>> from diffusion import DiscRegion, RegionSet
>>> a = DiscRegion([0, -1, 0], 0.3, period=1, orbit="A")
>>> rs = RegionSet([a])
>>> rs.classify(np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])).tolist()
[0, -1]
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from pwi_geom import Region, cap_radius_deg, check_int, check_points_in, check_real, deprecated_alias, renamed

from ._kernels import make_classify_discs

__all__ = ["DiscRegion", "RegionSet", "is_disc", "region_disc", "region_diameter_rad", "region_size"]


@dataclass(frozen=True, eq=False)
class DiscRegion:
    """A spherical cap of the unit sphere seen from the centre (a disc island).

    Parameters
    ----------
    center : array_like, shape (3,)
        Direction of the centre (normalised here); must have ``y <= 0``.
    radius_rad : float
        Angular radius in radians, in ``(0, pi/2]`` (``angular_radius``:
        deprecated name, renamed in tumbler 0.2).
    period : int
        Period of the island (>= 1).
    orbit : hashable
        Label shared by the members of one orbit.

    ``contains`` takes points of shape (n, 3) anywhere in the ball (only
    their direction matters).

    Examples
    --------
    >>> d = DiscRegion([0, -1, 0], 0.1, period=3, orbit=0)
    >>> bool(d.contains([[0.0, -2.0, 0.05]])[0])
    True
    """

    center: np.ndarray
    radius_rad: float = None
    period: int = 1
    orbit: object = 0
    angular_radius: dataclasses.InitVar[float | None] = None  # deprecated (0.2): radius_rad

    def __post_init__(self, angular_radius=None):
        if angular_radius is not None:
            import warnings

            if self.radius_rad is not None:
                raise TypeError("DiscRegion() got both 'angular_radius' (deprecated) and 'radius_rad'")
            warnings.warn("DiscRegion(): the parameter 'angular_radius' is deprecated, use 'radius_rad' "
                          "(renamed in tumbler 0.2)", DeprecationWarning, stacklevel=3)
            object.__setattr__(self, "radius_rad", angular_radius)
        c = np.asarray(self.center, dtype=float).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)) or np.linalg.norm(c) == 0:
            raise ValueError(f"center must be a finite non-zero 3-vector, got {self.center!r}")
        c = c / np.linalg.norm(c)
        if c[1] > 1e-12:
            raise ValueError(f"center must lie in the lower hemisphere (y <= 0), got y = {c[1]!r}")
        r = check_real(self.radius_rad, "radius_rad", 0.0, math.pi / 2, hi_open=False, what="a number of radians",
                       shown="(0, pi/2]")
        p = self.period
        p = check_int(p, "period", 1)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius_rad", float(r))
        object.__setattr__(self, "period", p)

    @property
    def area_sr(self) -> float:
        """Solid angle of the cap (steradians)."""
        return 2 * math.pi * (1 - math.cos(self.radius_rad))

    # the region interface (see pwi_geom.Region)
    member = None

    @property
    def center_float(self) -> np.ndarray:
        return self.center

    @property
    def radius_deg(self) -> float:
        return math.degrees(self.radius_rad)

    def contains(self, points, *, validate: bool = True) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if validate and (pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts))):
            raise ValueError(f"points must be a finite array of shape (n, 3), got shape {np.shape(points)}")
        pts = pts.reshape(-1, 3)
        r = np.linalg.norm(pts, axis=1)
        return (pts @ self.center >= math.cos(self.radius_rad) * r) & (r > 0)

    def to_dict(self) -> dict:
        return {"period": self.period, "orbit": _jsonable(self.orbit), "shape": "disc",
                "center": [float(v) for v in self.center], "area_sr": self.area_sr,
                "radius_deg": self.radius_deg}


# deprecated names (renamed in tumbler 0.2); the __init__ keyword is the InitVar above
DiscRegion.angular_radius = deprecated_alias("radius_rad", "angular_radius")
DiscRegion.area = deprecated_alias("area_sr", "area")


def is_disc(region) -> bool:
    """Whether ``region`` is a spherical cap (a :class:`DiscRegion` or a disc
    cell, ``shape == "disc"``) with a defined ``radius_deg``: such regions are
    classified by a compiled kernel from ``center_float`` and ``radius_deg``."""
    return (isinstance(region, DiscRegion) or getattr(region, "shape", None) == "disc") \
        and region.radius_deg is not None


def region_disc(region):
    """``(centre unit vector, angular radius in radians)`` of a disc region
    (:func:`is_disc`), or ``None``."""
    if not is_disc(region):
        return None
    c = np.asarray(region.center_float, dtype=float).reshape(3)
    return c / np.linalg.norm(c), math.radians(float(region.radius_deg))


def region_diameter_rad(region) -> float:
    """Island size: the angular *diameter* of the region, in radians -- the
    arc length on the unit sphere, i.e. in units of the tumbler radius R on
    the shell ``r = 1`` (multiply by the shell radius for another shell: the
    ``size_R`` of the summaries).

    Twice ``radius_deg`` (converted to radians) when the region has one
    (discs; islands: the cap of the same solid angle); otherwise (polygon
    cells) the diameter of the cap of solid angle ``area_sr``.  NaN when the
    size is undefined (a region of zero area, e.g. a hyperbolic orbit).

    Examples
    --------
    >>> round(region_diameter_rad(DiscRegion([0, -1, 0], 0.1)), 12)
    0.2
    """
    r = region.radius_deg
    if r is not None:
        return 2 * math.radians(float(r))
    a = float(region.area_sr)
    if math.isfinite(a) and a > 0:
        return 2 * math.radians(cap_radius_deg(min(a, 4 * math.pi)))
    return float("nan")


class RegionSet:
    """Integer tables for a list of region objects (see module docstring).

    Parameters
    ----------
    regions : sequence of pwi_geom.Region
        Cells, islands, island tubes, discs or any object of the interface.
    mapper : callable, optional
        ``mapper(unit_vectors (n, 3)) -> unit vectors``: one iteration of the
        deterministic map, used to find each member's successor from its
        centre.  Without it successors are unknown (any member continues).
    names : sequence of str, optional
        Names of the island sets (default ``"A", "B", ...`` in order of first
        appearance of their orbit).

    Attributes
    ----------
    set_of : int64 array (M,)
        Island set of each member.
    successor : int64 array (M,)
    periods : list of int
        Period of each island set.
    """

    def __init__(self, regions, mapper=None, names=None):
        if isinstance(regions, (str, bytes)) or not hasattr(regions, "__iter__"):
            raise TypeError(f"regions must be a sequence of regions (pwi_geom.Region), got "
                            f"{type(regions).__name__}")
        regions = list(regions)
        for i, r in enumerate(regions):
            if not isinstance(r, Region):
                raise TypeError(f"regions[{i}] ({type(r).__name__}) is not a region: a region needs "
                                "period, orbit, center_float, area_sr, radius_deg, "
                                "contains(points, *, validate) and to_dict() (see pwi_geom.Region)")
        self.regions = regions
        orbit_index: dict = {}
        set_of = []
        for r in regions:
            key = r.orbit
            if key not in orbit_index:
                orbit_index[key] = len(orbit_index)
            set_of.append(orbit_index[key])
        self.orbits = list(orbit_index)
        self.set_of = np.array(set_of, dtype=np.int64)
        S = len(orbit_index)
        if names is None:
            names = [_set_name(k) for k in range(S)]
        names = [str(n) for n in names]
        if len(names) != S:
            raise ValueError(f"names must have one entry per island set ({S}), got {len(names)}")
        self.names = names
        self.periods = [int(regions[int(np.argmax(self.set_of == s))].period) for s in range(S)]
        self.members_of = [np.flatnonzero(self.set_of == s) for s in range(S)]
        self.sizes = [float(np.mean([region_diameter_rad(regions[m]) for m in self.members_of[s]]))
                      for s in range(S)]
        discs = [region_disc(r) for r in regions]
        self.disc_centers = self.disc_cos = None
        if regions and all(d is not None for d in discs):
            self.disc_centers = np.ascontiguousarray([d[0] for d in discs], dtype=float)
            self.disc_cos = np.array([math.cos(d[1]) for d in discs])
        self.successor = np.full(len(regions), -1, dtype=np.int64)
        if regions:
            by_member = self._successors_from_members()
            if by_member is not None:
                self.successor = by_member
            elif mapper is not None:
                self.successor = self._successors(mapper)

    @property
    def all_discs(self) -> bool:
        """Every region is a disc (:func:`is_disc`): :attr:`disc_centers` (M, 3)
        and :attr:`disc_cos` (cosines of the angular radii, (M,)) describe them
        for the compiled kernels; both ``None`` otherwise."""
        return self.disc_centers is not None

    @property
    def n_members(self) -> int:
        return len(self.regions)

    @property
    def n_sets(self) -> int:
        return len(self.orbits)

    def _successors_from_members(self):
        """Successors from a ``member`` attribute (member ``k + 1`` is the image
        of member ``k``, as for ``flowing_layer`` islands), if every region has one
        and each orbit's members are ``0 .. p - 1``."""
        mem = [r.member for r in self.regions]
        if any(m is None for m in mem):
            return None
        succ = np.full(len(self.regions), -1, dtype=np.int64)
        for s in range(self.n_sets):
            idx = self.members_of[s]
            ks = [int(mem[i]) for i in idx]
            if sorted(ks) != list(range(len(idx))):
                return None
            where = {k: i for k, i in zip(ks, idx)}
            for k, i in zip(ks, idx):
                succ[i] = where[(k + 1) % len(idx)]
        return succ

    def _successors(self, mapper):
        succ = np.full(len(self.regions), -1, dtype=np.int64)
        centers = [_unit(r.center_float) for r in self.regions]
        idx = [i for i, c in enumerate(centers) if c is not None]
        if not idx:
            return succ
        img = np.asarray(mapper(np.array([centers[i] for i in idx])), dtype=float)
        lab = self.classify(img)
        for i, m in zip(idx, lab):
            if m >= 0 and self.set_of[m] == self.set_of[i]:
                succ[i] = m
        return succ

    def classify(self, points) -> np.ndarray:
        """Member label (``-1`` outside) of each point of the lower half ball
        (shape (n, 3) or (3,)), int64 array (n,).  The points are checked once
        here (``ValueError`` for NaN, a wrong shape or points outside the half
        ball), then every region is asked with ``contains(..., validate=False)``."""
        pts = check_points_in(points, "half_ball")
        out = np.full(pts.shape[0], -1, dtype=np.int64)
        if not self.regions or pts.shape[0] == 0:
            return out
        if self.all_discs:
            make_classify_discs(False)(pts, self.disc_centers, self.disc_cos, out)
            return out
        for j, r in enumerate(self.regions):
            free = out < 0
            if not np.any(free):
                break
            inside = np.asarray(r.contains(pts[free], validate=False), dtype=bool)
            sub = out[free]
            sub[inside] = j
            out[free] = sub
        return out

    def set_labels(self, member_labels) -> np.ndarray:
        """Island-set labels (``-1`` outside) from member labels."""
        m = np.asarray(member_labels)
        out = np.full(m.shape, -1, dtype=np.int64)
        ok = m >= 0
        out[ok] = self.set_of[m[ok]]
        return out

    @renamed(shell="radius")
    def describe(self, radius: float = 1.0) -> list[dict]:
        """One dict per island set: ``name``, ``period``, ``orbit``, ``members``
        and ``size_R``, the mean angular diameter of its members
        (:func:`region_diameter_rad`, radians) times ``shell``: an arc length in units
        of the tumbler radius R on the shell of radius ``shell`` (``null`` in
        JSON when undefined)."""
        shell = check_real(radius, "radius (the tracers' shell, units of R)", 0.0, 1.0, hi_open=False)
        return [{"name": self.names[s], "period": self.periods[s], "orbit": _jsonable(self.orbits[s]),
                 "members": [int(m) for m in self.members_of[s]], "size_R": self.sizes[s] * float(shell)}
                for s in range(self.n_sets)]


def _set_name(k: int) -> str:
    letters = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
    return letters[k] if k < 26 else f"I{k}"


def _unit(c):
    c = np.asarray(c, dtype=float).reshape(3)
    return c / np.linalg.norm(c)


def _jsonable(x):
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    if isinstance(x, np.integer):
        return int(x)
    return str(x)


@functools.wraps(region_diameter_rad)
def region_size(region) -> float:
    """Deprecated name of :func:`region_diameter_rad` (renamed in tumbler 0.2)."""
    import warnings

    warnings.warn("region_size is deprecated, use 'region_diameter_rad' (renamed in tumbler 0.2)",
                  DeprecationWarning, stacklevel=2)
    return region_diameter_rad(region)
