"""Islands (non-mixing regions) of the FL map, found automatically: :class:`Island`, :func:`find_islands`.

:func:`find_islands` finds the periodic orbits of ``f = W o U`` up to a
period (:mod:`flowing_layer.periodic_orbits`: Newton on ``f^p(x) = x`` from a
scan of the section sphere, and classification from the eigenvalues of
``D f^p``), de-duplicates them, and measures the island about every member of
each elliptic orbit (:func:`flowing_layer.island_boundary`, in
:mod:`flowing_layer.boundaries`).  Related: :func:`flowing_layer.continue_islands`
(:mod:`flowing_layer.continuation`, following islands through eps),
:func:`flowing_layer.island_tube` (an island through the ball) and the mixing
barriers of :mod:`flowing_layer.barriers`.

:meth:`Island.contains` treats the island as the cone through its boundary
(only the direction of a point matters), as the PWI cells do; that is exact
on the section sphere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pwi_geom import deprecated_alias

from ._geometry import gnomonic, planar_polygon, points_in_polygon, tangent_basis
from .boundaries import _check_boundary_params, island_boundary
from .periodic_orbits import _classify, _fp, _jac_fp, _least_period, _cell_candidates, _scan_candidates, _solve
from .validation import check_eps, check_interface, check_n, check_protocol

__all__ = ["Island", "find_islands"]


@dataclass(eq=False)
class Island:
    """One member of a periodic orbit of the FL map and its island.

    Attributes
    ----------
    period : int
        Least period of the orbit (iterations of ``f = W o U``).
    orbit : int
        Label shared by the members of one periodic orbit.
    member : int
        Index along the orbit (member ``k + 1`` is the image of member ``k``).
    center : ndarray (3,)
        The periodic point.
    kind : {"elliptic", "hyperbolic"}
    area_sr : float
        Solid angle (steradians) of the island's cross-section on
        ``surface``; 0 for hyperbolic orbits or when no boundary was computed.
    area_error_sr : float
        Uncertainty (steradians) of ``area_sr``: sampling error and resolution band (see :func:`island_boundary`).
    below_resolution : bool
        Elliptic, but no confined seed at the boundary resolution (``area_sr`` 0).
    radius_rad : float
        Angular radius (radians) of the cap of the same solid angle.
    surface : str
        The surface the size is measured on.
    boundary : ndarray (m, 3) or None
        Boundary polygon (points on ``surface``), bottom-view ordered.
    eigenvalues : ndarray (3,) complex
        Eigenvalues of ``D f^p`` at the centre.
    rotation_deg : float or None
        Rotation angle of ``f^p`` about an elliptic centre.
    residual : float
        ``|f^p(center) - center|``.
    resolution : float
        Radial resolution (radians) of the boundary.
    method : str
        How the boundary was found.
    """

    period: int
    orbit: int
    member: int
    center: np.ndarray
    kind: str
    eps: float
    area_sr: float = 0.0
    area_error_sr: float = 0.0
    below_resolution: bool = False
    radius_rad: float = 0.0
    surface: str = ""
    boundary: np.ndarray | None = None
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(3, complex))
    rotation_deg: float | None = None
    residual: float = 0.0
    resolution: float = float("nan")
    method: str = ""
    capped: bool = False
    interface: str = "paper"

    def __post_init__(self):
        self._poly = None
        if self.boundary is not None and len(self.boundary) >= 3:
            c = self.center / np.linalg.norm(self.center)
            e1, e2 = tangent_basis(c)
            u = self.boundary / np.linalg.norm(self.boundary, axis=1)[:, None]
            gx, gy, _ = gnomonic(c, e1, e2, u)
            self._poly = (c, e1, e2, planar_polygon(gx, gy), float(np.min(u @ c)))

    def contains(self, points, *, validate: bool = True) -> np.ndarray:
        """Whether points (n, 3) of the lower half ball are in the island's cone.

        Points outside the half ball, NaN or a wrong shape raise ``ValueError``
        (``validate=False``: the caller has checked them).

        Examples
        --------
        >>> from pwi_geom import Protocol
        >>> isl = [i for i in find_islands(Protocol(57, 57), 0.0, max_period=3, grid=3000)
        ...        if i.kind == "elliptic"]
        >>> bool(isl[0].contains(isl[0].center[None, :])[0])
        True
        """
        if validate:
            from .validation import check_points_in

            points = check_points_in(points, "half_ball")
        return self._contains(points)

    # the region interface (see pwi_geom.Region)
    @property
    def center_float(self) -> np.ndarray:
        """Unit vector of the periodic point."""
        return self.center / np.linalg.norm(self.center)

    area = deprecated_alias("area_sr", "area")
    radius = deprecated_alias("radius_rad", "radius")
    area_error = deprecated_alias("area_error_sr", "area_error")

    @property
    def radius_deg(self) -> float | None:
        """:attr:`radius_rad` in degrees; ``None`` for a hyperbolic orbit (no island)."""
        return None if self.kind != "elliptic" else math.degrees(self.radius_rad)

    def _contains(self, pts):
        if self._poly is None:
            return np.zeros(pts.shape[0], dtype=bool)
        c, e1, e2, poly, cmin = self._poly
        nrm = np.linalg.norm(pts, axis=1)
        u = pts / np.where(nrm > 0, nrm, 1.0)[:, None]
        px, py, w = gnomonic(c, e1, e2, u)
        # only directions within the polygon's bounding cap (w = cos of the angle to the centre)
        idx = np.nonzero((nrm > 0) & (w >= cmin - 1e-12) & (w > 0))[0]
        out = np.zeros(pts.shape[0], dtype=bool)
        if idx.size:
            out[idx] = points_in_polygon(poly, px[idx], py[idx])
        return out

    def to_dict(self) -> dict:
        """Strict-JSON-able description (angles in degrees, areas in steradians;
        ``null`` where a value is not defined, e.g. ``radius_deg`` of a hyperbolic orbit)."""
        return {
            "period": int(self.period), "orbit": int(self.orbit), "member": int(self.member),
            "center": [float(v) for v in self.center], "kind": self.kind,
            "area_sr": float(self.area_sr), "area_error_sr": float(self.area_error_sr),
            "below_resolution": bool(self.below_resolution), "radius_deg": self.radius_deg,
            "surface": self.surface,
            "rotation_deg": None if self.rotation_deg is None else float(self.rotation_deg),
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
            "residual": float(self.residual),
            "resolution_deg": math.degrees(self.resolution) if math.isfinite(self.resolution) else None,
            "method": self.method, "capped": bool(self.capped),
            "boundary_points": 0 if self.boundary is None else int(len(self.boundary)),
        }

    def __repr__(self):
        c = ", ".join(f"{v:+.4f}" for v in self.center)
        return (f"Island(period={self.period}, orbit={self.orbit}, member={self.member}, {self.kind}, "
                f"center=({c}), area_sr={self.area_sr:.4g}, radius_deg={math.degrees(self.radius_rad):.4g})")


def find_islands(protocol, eps, *, max_period=4, radius=0.9, interface="paper", grid=6000, seeds=None,
                 use_cells=False, boundary=True, n_rays=48, n_dist=40, iterations=300, refine=6,
                 d_max=1.0, progress=None):
    """Find the periodic orbits (island centres) of the FL map and their islands.

    Parameters
    ----------
    protocol : pwi_geom.Protocol
    eps : float
        Layer thickness in ``[0, 0.5)``.
    max_period : int
        Largest period searched.
    radius : float
        Radius of the section sphere on which starts are scanned and the
        family of periodic points is cut (default 0.9, the paper's).
    interface : {"paper", "balanced", "conservative"}
    grid : int
        Number of scan points on the lower hemisphere.
    seeds : array (m, 3), optional
        Extra start points (tried for every period).
    use_cells : bool
        Also start from the PWI cell centres (``pwi_geom.find_cells``).
    boundary : bool
        Compute island boundaries and sizes (elliptic orbits).
    n_rays, n_dist, iterations, refine, d_max
        Boundary resolution (see :func:`island_boundary`).
    progress : bool, optional
        Progress bars on stderr: the Newton search for periodic orbits
        (its cost is about the period times the number of starts), then the
        classification and boundaries of the orbits found.

    Returns
    -------
    list of Island
        Sorted by period, orbit, member.  Hyperbolic orbits have zero area.

    Examples
    --------
    >>> from pwi_geom import Protocol
    >>> isl = find_islands(Protocol(57, 57), 0.15, max_period=3, grid=3000, boundary=False)
    >>> sorted({(i.period, i.orbit) for i in isl if i.kind == "elliptic"})
    [(3, 3), (3, 4)]
    """
    check_protocol(protocol)
    eps = check_eps(eps)
    iface_i = check_interface(interface)
    P = check_n(max_period, "max_period")
    if P < 1:
        raise ValueError(f"max_period must be >= 1, got {max_period!r}")
    from .validation import check_int, check_real

    radius = check_real(radius, "radius", 0.0, 1.0)
    grid = check_int(grid, "grid", 50)
    n_rays, n_dist, iterations, refine, d_max = _check_boundary_params(n_rays, n_dist, iterations, refine, d_max)
    cands = _scan_candidates(protocol, eps, P, iface_i, float(radius), int(grid))
    if use_cells:
        for p, v in _cell_candidates(protocol, P, float(radius)).items():
            if p <= P:
                cands[p] = np.concatenate([v, cands.get(p, np.zeros((0, 3)))])
    if seeds is not None:
        from .validation import check_points_in

        s = check_points_in(seeds, "half_ball", "seeds")
        for p in range(1, P + 1):
            cands[p] = np.concatenate([s, cands.get(p, np.zeros((0, 3)))])
    orbits = []  # (period, points (p,3), family)
    search_bar = None
    if progress:  # the Newton search costs about p x (number of starts) per period
        from tqdm.auto import tqdm

        work = sum(p * len(cands.get(p, ())) for p in range(1, P + 1))
        search_bar = tqdm(total=work, desc="periodic orbits", unit="start-period")
    for p in range(1, P + 1):
        st = cands.get(p)
        if st is None or len(st) == 0:
            continue
        x, ok, family = _solve(st, protocol, eps, p, iface_i, float(radius))
        if search_bar is not None:
            search_bar.update(p * len(st))
        for xi, fam in zip(x[ok], family[ok]):
            q, pts = _least_period(xi, protocol, eps, p, iface_i)
            if q != p:
                continue
            if any(np.min(np.linalg.norm(o[1][:, None, :] - pts[None, :, :], axis=2)) < 1e-6
                   for o in orbits if o[0] == p):
                continue
            orbits.append((p, pts, bool(fam)))
    if search_bar is not None:
        search_bar.close()
    out = []
    label = 0
    it = orbits
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(orbits, desc="islands", unit="orbit")
    for p, pts, fam in it:
        _, J = _jac_fp(pts, protocol, eps, p, iface_i, h=1e-6)
        kinds = [_classify(J[k], fam) for k in range(p)]
        if kinds[0][0] is None:
            continue  # degenerate (D f^p = I): not an isolated orbit
        F = _fp(pts, protocol, eps, p, iface_i) - pts
        for k in range(p):
            kind, lam, rot = kinds[k]
            kind = kind or kinds[0][0]
            isl = dict(period=p, orbit=label, member=k, center=pts[k].copy(), kind=kind, eps=eps,
                       eigenvalues=lam, rotation_deg=rot, residual=float(np.linalg.norm(F[k])),
                       interface=interface,
                       surface=f"sphere |p| = {np.linalg.norm(pts[k]):.6g}")
            if boundary and kind == "elliptic":
                dm = _member_cap(pts[k], np.delete(pts, k, axis=0), d_max)
                b = island_boundary(protocol, eps, pts[k], p, interface=interface, n_rays=n_rays,
                                    n_dist=n_dist, d_max=dm, iterations=iterations, refine=refine)
                isl.update(area_sr=b["area"], area_error_sr=b["area_error"], below_resolution=b["below_resolution"],
                           radius_rad=b["radius"], surface=b["surface"], boundary=b["boundary"],
                           resolution=b["resolution"], method=b["method"], capped=b["capped"])
            out.append(Island(**isl))
        label += 1
    return out


def _member_cap(x, others, d_max):
    """Confinement cap about periodic point x: ``d_max``, or 0.9 of the angular distance to
    the nearest other member of its orbit if that is smaller."""
    if len(others) == 0:
        return d_max
    u = x / np.linalg.norm(x)
    v = others / np.linalg.norm(others, axis=1)[:, None]
    return min(d_max, 0.9 * float(np.min(np.arccos(np.clip(v @ u, -1, 1)))))


def _follow(x, protocol, eps, p, iface, interface, radius, **boundary_kw):
    """Newton from x (on ``|x| = radius`` for a family), classify, and measure the island.

    Returns ``None`` if Newton fails, else ``(x, kind, eigenvalues, rotation_deg, on_family,
    boundary)`` with ``boundary`` the :func:`island_boundary` dict (``None`` unless elliptic).
    """
    xs, ok, fam = _solve(x[None, :], protocol, eps, p, iface, float(radius))
    if not ok[0]:
        return None
    x = xs[0]
    _, J = _jac_fp(x[None, :], protocol, eps, p, iface, h=1e-6)
    kind, lam, rot = _classify(J[0], bool(fam[0]))
    b = None
    if kind == "elliptic":
        _, pts = _least_period(x, protocol, eps, p, iface)
        dm = _member_cap(x, pts[1:], boundary_kw.pop("d_max"))
        b = island_boundary(protocol, eps, x, p, interface=interface, d_max=dm, **boundary_kw)
    return x, kind, lam, rot, bool(fam[0]), b
