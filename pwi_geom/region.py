"""The region interface shared by every model of the project.

A *region* is a part of the half-filled ball that a tracer can be in: an
exact PWI cell (:class:`pwi_geom.Cell`), a flowing-layer island or island
tube (``flowing_layer.Island``, ``flowing_layer.IslandTube``) or a plain
spherical cap (``diffusion.DiscRegion``).  All of them expose the same
attributes, so that residence-time studies, track classification and the
command line treat them alike without knowing which model made them:

``period`` : int
    Least period of the region's orbit (iterations of ``f = W o U``).
``orbit`` : hashable
    Label shared by the regions of one periodic orbit.
``member`` : int or None
    Index along the orbit (``member + 1`` is the image of ``member``), or
    ``None`` when the model does not order the orbit.
``center_float`` : ndarray, shape (3,)
    Unit vector of the region's centre (its periodic point's direction).
``area_sr`` : float
    Solid angle of the region seen from the centre of the ball, steradians
    (cells: the midpoint of the certified area interval; islands: the area of
    the cross-section they were measured on).
``radius_deg`` : float or None
    Angular radius in degrees: of the disc for a disc-shaped region, of the
    cap of the same solid angle for an island; ``None`` for a polygonal cell.
``contains(points, *, validate=True)`` : bool array
    Whether each point of an ``(n, 3)`` array in the lower half ball lies in
    the region.  ``validate=False`` skips the input check for callers that
    have checked the points already.
``to_dict()`` : dict
    Strict-JSON-able description, with at least ``period``, ``orbit``,
    ``area_sr`` and ``radius_deg``.

Examples
--------
>>> from pwi_geom import Protocol, find_cells
>>> c = find_cells(Protocol(90, 90), max_period=2)[0]
>>> isinstance(c, Region), round(c.area_sr, 6), round(cap_radius_deg(c.area_sr), 3)
(True, 1.570796, 41.41)
>>> cap_radius_deg(0.0), math.isclose(cap_area_sr(90.0), 2 * math.pi)
(0.0, True)
"""

from __future__ import annotations

import math
from typing import Protocol as _Protocol
from typing import runtime_checkable

import numpy as np

__all__ = ["Region", "cap_radius_deg", "cap_area_sr"]


@runtime_checkable
class Region(_Protocol):
    """Structural type of a region (see the module docstring)."""

    period: int
    orbit: object

    @property
    def center_float(self) -> np.ndarray: ...

    @property
    def area_sr(self) -> float: ...

    @property
    def radius_deg(self) -> float | None: ...

    def contains(self, points, *, validate: bool = True) -> np.ndarray: ...

    def to_dict(self) -> dict: ...


def cap_radius_deg(area_sr: float) -> float:
    """Angular radius (degrees) of the spherical cap of solid angle ``area_sr``
    (``0 <= area_sr <= 4 pi``): ``acos(1 - a / 2 pi)``."""
    a = float(area_sr)
    if not (math.isfinite(a) and 0.0 <= a <= 4 * math.pi):
        raise ValueError(f"area_sr must be a solid angle in [0, 4 pi] steradians, got {area_sr!r}")
    return math.degrees(math.acos(max(-1.0, 1.0 - a / (2 * math.pi))))


def cap_area_sr(radius_deg: float) -> float:
    """Solid angle (steradians) of the cap of angular radius ``radius_deg`` in [0, 180]."""
    r = float(radius_deg)
    if not (math.isfinite(r) and 0.0 <= r <= 180.0):
        raise ValueError(f"radius_deg must be an angle in [0, 180] degrees, got {radius_deg!r}")
    return 2 * math.pi * (1 - math.cos(math.radians(r)))
