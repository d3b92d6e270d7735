"""Islands through the ball: cross-sections at several radii (:class:`IslandTube`).

An :class:`~flowing_layer.Island` is measured on one sphere, ``|p| = |center|``
(0.9 in the paper's sections), and its :meth:`~flowing_layer.Island.contains`
is the cone through that cross-section.  The island itself is a tube through
the ball: the periodic points of an island that passes through the layer in
every action form a curve parametrised by the radius (a bulk-to-bulk action
preserves ``|p|``), and the cross-section about that curve changes with depth.
For (57, 57) at eps = 0.15 the A island covers 0.155 sr at ``|p| = 0.95``,
0.128 sr at 0.9, 0.054 sr at 0.7 and 0.0065 sr at 0.5, and the family ends
just below 0.5, so the cone overstates the island deep in the ball.

:func:`island_tube` follows the family by Newton continuation in the radius
(outwards and inwards from the island's sphere), computes the island's
boundary on each sphere (:func:`~flowing_layer.island_boundary`), and stops in
a direction where Newton fails, the orbit leaves the family or turns
hyperbolic, or the area vanishes.  :meth:`IslandTube.contains` tests a point
against the cross-section of the nearest radius: each section owns the shell
``[r - h/2, r + h/2)`` (``h`` the radius spacing; the outermost one up to the
wall).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pwi_geom import deprecated_alias

from .validation import check_eps, check_interface, check_points_in, check_protocol
from .boundaries import _check_boundary_params
from .islands import Island, _follow

__all__ = ["IslandTube", "island_tube"]


@dataclass(eq=False)
class IslandTube:
    """Cross-sections of one island on spheres of several radii.

    Attributes
    ----------
    island : Island
        The island it was built from (its section sphere included).
    radii : ndarray (k,)
        Radii of the sections, increasing.
    sections : list of Island
        The island on each sphere (centre: the family's periodic point there).
    spacing : float
        Radius spacing ``h``; section ``j`` owns ``|p|`` in ``[r_j - h/2, r_j + h/2)``.
    to_wall, to_centre : bool
        The outermost (innermost) section is the last (first) radius of a grid that
        reaches to within one spacing of the wall (the centre), so it also owns the
        shell out to the wall (in to the centre).
    """

    island: Island
    radii: np.ndarray
    sections: list
    spacing: float
    to_wall: bool = False
    to_centre: bool = False

    @property
    def period(self) -> int:
        return self.island.period

    @property
    def orbit(self) -> int:
        return self.island.orbit

    @property
    def member(self) -> int:
        return self.island.member

    @property
    def center(self) -> np.ndarray:
        return self.island.center

    area = deprecated_alias("area_sr", "area")

    @property
    def kind(self) -> str:
        return self.island.kind

    # the region interface (see pwi_geom.Region): the island's own section
    @property
    def center_float(self) -> np.ndarray:
        return self.island.center_float

    @property
    def area_sr(self) -> float:
        """Area of the island's own cross-section (steradians, on ``island.surface``)."""
        return self.island.area_sr

    @property
    def radius_deg(self) -> float | None:
        return self.island.radius_deg

    def contains(self, points, *, validate: bool = True) -> np.ndarray:
        """Whether points (n, 3) of the lower half ball are in the island (section of the nearest radius).

        Points outside the half ball, NaN or a wrong shape raise ``ValueError``
        (``validate=False``: the caller has checked them).

        Examples
        --------
        >>> from pwi_geom import Protocol
        >>> from flowing_layer import find_islands
        >>> p = Protocol(57, 57)
        >>> a = [i for i in find_islands(p, 0.15, max_period=3, grid=3000) if i.kind == "elliptic"][0]
        >>> t = island_tube(p, 0.15, a, radii=[0.5, 0.7, 0.9])
        >>> deep = 0.5 * a.center / 0.9      # on the centre's ray, at |p| = 0.5
        >>> bool(a.contains(deep[None])[0]), bool(t.contains(deep[None])[0])
        (True, False)
        """
        return self._contains(check_points_in(points, "half_ball") if validate else points)

    def _contains(self, pts):
        out = np.zeros(pts.shape[0], dtype=bool)
        if not len(self.sections):
            return out
        r = np.linalg.norm(pts, axis=1)
        h = self.spacing
        top = len(self.radii) - 1
        j = np.floor((r - self.radii[0]) / h + 0.5).astype(np.int64)
        ok = ((j >= 0) | self.to_centre) & ((j <= top) | self.to_wall)
        j = np.clip(j, 0, top)
        for k in range(len(self.sections)):
            m = ok & (j == k)
            if np.any(m):
                out[m] = self.sections[k]._contains(pts[m])
        return out

    def to_dict(self) -> dict:
        """Strict-JSON-able description: the island, then one cross-section per sphere radius."""
        d = self.island.to_dict()
        return {"period": d["period"], "orbit": d["orbit"], "area_sr": d["area_sr"], "radius_deg": d["radius_deg"],
                "island": d, "spacing": float(self.spacing),
                "sections": [{"radius": float(r), "center": [float(v) for v in s.center], "area_sr": float(s.area_sr),
                              "area_error_sr": float(s.area_error_sr), "radius_deg": s.radius_deg,
                              "capped": bool(s.capped)}
                             for r, s in zip(self.radii, self.sections)]}

    def __repr__(self):
        rng = f"{self.radii[0]:.3g}..{self.radii[-1]:.3g}" if len(self.radii) else "empty"
        return f"IslandTube(period={self.period}, orbit={self.orbit}, member={self.member}, radii {rng})"


def island_tube(protocol, eps, island, *, radii=None, interface=None, n_rays=32, n_dist=30, iterations=200,
                refine=5, d_max=1.0, progress=None) -> IslandTube:
    """Follow an elliptic island through the ball (see the module docstring).

    Parameters
    ----------
    protocol, eps
        As for :func:`~flowing_layer.find_islands`.
    island : Island
        An elliptic island (for example from ``find_islands``).
    radii : array_like, optional
        Equally spaced increasing radii in ``(0, 1)``; default ``0.05, 0.10, ..., 0.95``.
    interface : str, optional
        Defaults to the island's.
    n_rays, n_dist, iterations, refine, d_max
        Boundary resolution on each sphere (:func:`~flowing_layer.island_boundary`).

    Returns
    -------
    IslandTube
        Its sections are the radii the continuation reached (a contiguous run);
        if it reaches none, the island's own section, owning the shell of
        width ``h`` about its sphere (``h`` = the spacing of ``radii``, 0.1
        for a single radius).
    """
    check_protocol(protocol)
    eps = check_eps(eps)
    if not isinstance(island, Island):
        raise TypeError(f"island must be a flowing_layer.Island, got {type(island).__name__}")
    if island.kind != "elliptic":
        raise ValueError(f"island must be elliptic, got a {island.kind} orbit")
    interface = island.interface if interface is None else interface
    iface = check_interface(interface)
    n_rays, n_dist, iterations, refine, d_max = _check_boundary_params(n_rays, n_dist, iterations, refine, d_max)
    if radii is None:
        radii = np.round(np.arange(1, 20) * 0.05, 10)
    radii = np.asarray(radii, dtype=float).ravel()
    if radii.size < 1 or not np.all(np.isfinite(radii)) or np.any(radii <= 0) or np.any(radii >= 1):
        raise ValueError("radii must be finite numbers in (0, 1)")
    if np.any(np.diff(radii) <= 0):
        raise ValueError("radii must be increasing")
    h = float(radii[1] - radii[0]) if radii.size > 1 else 0.1
    if radii.size > 2 and np.max(np.abs(np.diff(radii) - h)) > 1e-9 * max(h, 1.0):
        raise ValueError("radii must be equally spaced")
    p = island.period
    rho0 = float(np.linalg.norm(island.center))
    start = int(np.argmin(np.abs(radii - rho0)))
    found = {}
    todo = [range(start, radii.size), range(start - 1, -1, -1)]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=radii.size, desc="island tube", unit="sphere")
    for direction in todo:
        x = island.center.copy()
        for k in direction:
            r = float(radii[k])
            res = _follow(x, protocol, eps, p, iface, interface, r, n_rays=n_rays, n_dist=n_dist, d_max=d_max,
                          iterations=iterations, refine=refine)
            if bar is not None:
                bar.update(1)
            if res is None or abs(float(np.linalg.norm(res[0])) - r) > 1e-8:
                break
            xk, kind, lam, rot, _, b = res
            if kind != "elliptic" or not b["area"] > 0:
                break
            found[k] = Island(period=p, orbit=island.orbit, member=island.member, center=xk, kind=kind, eps=eps,
                              area_sr=b["area"], area_error_sr=b["area_error"], radius_rad=b["radius"],
                              surface=b["surface"], boundary=b["boundary"], eigenvalues=lam, rotation_deg=rot,
                              resolution=b["resolution"], method=b["method"], capped=b["capped"],
                              interface=interface)
            x = xk
    if bar is not None:
        bar.close()
    ks = sorted(found)
    if not ks:
        # the family does not reach the nearest requested radius: the island's own section,
        # owning the shell |p - |center|| < h/2
        return IslandTube(island=island, radii=np.array([rho0]), sections=[island], spacing=h)
    return IslandTube(island=island, radii=radii[ks] if ks else np.zeros(0), sections=[found[k] for k in ks],
                      spacing=h,
                      # the end sections own the rest of the ball only where the grid itself ends there
                      to_wall=radii.size > 1 and ks[-1] == radii.size - 1 and radii[-1] + h >= 1 - 1e-9,
                      to_centre=radii.size > 1 and ks[0] == 0 and radii[0] - h <= 1e-9)
