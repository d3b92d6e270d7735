"""Islands (non-mixing regions) of the FL map, found automatically.

Method
------
1. **Periodic orbits.**  Start points come from a scan of ``|f^p(x) - x|``
   over a Fibonacci grid on the section sphere ``|x| = radius`` (local minima
   over the 10 nearest grid neighbours), optionally from the PWI cells
   (``pwi_geom.find_cells``) and from user seeds.  Each start is refined by a
   Gauss-Newton solve of ``f^p(x) = x`` with the extra equation
   ``|x| = radius`` (the periodic points of islands that pass through the
   layer in every action form a curve parametrised by the radius, because a
   bulk-to-bulk action preserves ``|x|``); if that fails, by an unconstrained
   Newton solve (isolated periodic points).  Jacobians by central
   differences (step ``1e-7``); convergence ``|f^p(x) - x| < 1e-10``.
   The least period is kept and orbits are de-duplicated.
2. **Classification** from the eigenvalues of ``D f^p`` (3 x 3): after
   removing the eigenvalue 1 along the family (if any), ``"elliptic"`` if the
   remaining pair is a complex pair on the unit circle (linearly stable),
   ``"hyperbolic"`` if some eigenvalue has modulus > 1.  Degenerate orbits
   (``D f^p = I``, e.g. the finite-order PWI cells at eps = 0) are dropped.
3. **Boundary.**  On the sphere through the periodic point (``|x| = |c|``),
   seeds are placed on ``n_rays`` geodesic rays from the centre at
   ``n_dist`` equally spaced angular distances up to ``d_max``.  A seed is
   *confined* if its ``f^p`` orbit stays, for ``iterations`` periods, within
   angular distance ``d_max`` of the centre and within ``radial_tol`` of the
   sphere.  Along each ray the last confined distance before the first
   escape is refined by ``refine`` bisection steps (radial resolution
   ``d_max / n_dist / 2^refine``).  The orbits of these outermost confined
   seeds trace invariant curves that go all the way round the island, also
   between the rays: in each of ``4 n_rays`` sectors about the centre the
   75% quantile over these orbits of their farthest point is a vertex.  The
   boundary is the union, sector by sector, of that envelope and the polygon
   through the ray points.
4. **Size.**  ``area`` is the solid angle (steradians) of the boundary
   polygon, seen from the centre of the ball (the area on the section sphere
   divided by its radius squared, so it compares directly with PWI cell
   areas), times the confined fraction of about ``n_area`` golden-angle
   seeds inside it; ``area_error`` combines the binomial error of that
   fraction with the band of the radial resolution along the perimeter.
   ``radius`` is the angular radius (radians) of the cap of equal solid
   angle.  ``surface`` names the sphere.

:meth:`Island.contains` treats the island as the cone through its boundary
(only the direction of a point matters), as the PWI cells do; that is exact
on the section sphere.  :func:`flowing_layer.island_tube` follows the island
through the ball (cross-sections at several radii).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .model import flow_model
from ._geometry import (cap_points, cap_radius_of_area, fibonacci_hemisphere, gnomonic, points_in_polygon,
                        polygon_solid_angle, tangent_basis)
from .validation import INTERFACES, check_eps, check_interface, check_n, check_protocol

__all__ = ["Island", "find_islands", "periodic_orbit", "island_boundary", "continue_islands",
           "barrier_orbit", "find_barrier"]

_FAMILY_TOL = 1e-6
_NEWTON_TOL = 1e-10


# ---------------------------------------------------------------------------
# maps and Jacobians (unvalidated, internal)
# ---------------------------------------------------------------------------
def _fp(pts, protocol, eps, p, iface):
    return flow_model(protocol, eps, INTERFACES[iface]).map(np.ascontiguousarray(pts, dtype=np.float64), p,
                                                            validate=False)


def _orbit_stack(pts, protocol, eps, P, iface, every=1):
    """Positions after every ``every`` iterations, ``P`` times: (P + 1, n, 3)."""
    return flow_model(protocol, eps, INTERFACES[iface]).orbit(np.ascontiguousarray(pts, dtype=np.float64), P,
                                                              every=every, validate=False)


def _jac_fp(x, protocol, eps, p, iface, h=1e-7):
    n = x.shape[0]
    E = np.eye(3)
    st = np.concatenate([x] + [x + h * E[i] for i in range(3)] + [x - h * E[i] for i in range(3)])
    img = _fp(st, protocol, eps, p, iface).reshape(7, n, 3)
    F = img[0] - x
    J = np.stack([(img[1 + i] - img[4 + i]) / (2 * h) for i in range(3)], axis=2)
    return F, J


def _inside(x, margin=1e-9):
    return (np.einsum("ij,ij->i", x, x) < (1 - margin) ** 2) & (x[:, 1] < -margin)


def _newton(x0, protocol, eps, p, iface, radius=None, iters=40, maxstep=0.05):
    """Vectorised (Gauss-)Newton on f^p(x) = x; returns (x, residual, ok)."""
    x = np.array(x0, dtype=float, copy=True)
    n = x.shape[0]
    alive = _inside(x)
    res = np.full(n, np.inf)
    I3 = np.eye(3)
    for _ in range(iters):
        idx = np.nonzero(alive & ~(res < _NEWTON_TOL * 1e-2))[0]
        if idx.size == 0:
            break
        xi = x[idx]
        F, J = _jac_fp(xi, protocol, eps, p, iface)
        res[idx] = np.linalg.norm(F, axis=1)
        A = J - I3
        b = -F
        if radius is not None:
            A = np.concatenate([A, 2 * xi[:, None, :]], axis=1)
            b = np.concatenate([b, (radius ** 2 - np.einsum("ij,ij->i", xi, xi))[:, None]], axis=1)
            res[idx] = np.hypot(res[idx], b[:, 3])
        dx = np.einsum("nij,nj->ni", np.linalg.pinv(A, rcond=1e-12), b)
        step = np.linalg.norm(dx, axis=1)
        scale = np.minimum(1.0, maxstep / np.maximum(step, 1e-300))
        xn = xi + dx * scale[:, None]
        ok = _inside(xn)
        x[idx[ok]] = xn[ok]
        alive[idx[~ok]] = False
    # final residual
    F = _fp(x, protocol, eps, p, iface) - x
    res = np.linalg.norm(F, axis=1)
    if radius is not None:
        res = np.hypot(res, np.linalg.norm(x, axis=1) - radius)
    return x, res, alive & (res < _NEWTON_TOL)


def _classify(J, family):
    """(kind, eigenvalues, rotation_deg) or (None, ...) for degenerate orbits."""
    lam = np.linalg.eigvals(J)
    pair = lam
    if family:
        real = np.abs(lam.imag) < 1e-7
        cand = np.where(real, np.abs(lam - 1), np.inf)
        k = int(np.argmin(cand))
        if np.isfinite(cand[k]):
            pair = np.delete(lam, k)
    if np.all(np.abs(pair - 1) < 1e-5):
        return None, lam, None
    rot = None
    if np.max(np.abs(lam)) > 1 + 1e-4:
        kind = "hyperbolic"
    else:
        cplx = pair[np.abs(pair.imag) > 1e-9]
        if cplx.size:
            kind = "elliptic"
            rot = math.degrees(abs(float(np.angle(cplx[0]))))
        elif np.all(np.abs(np.abs(pair) - 1) < 1e-4):
            kind = "elliptic"  # +-1 pair: finite-order rotation (by 0 or 180 degrees)
            rot = 180.0 if np.all(pair.real < 0) else 0.0
        else:
            kind = "hyperbolic"
    return kind, lam, rot


# ---------------------------------------------------------------------------
# Island
# ---------------------------------------------------------------------------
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
    area : float
        Solid angle (steradians) of the island's cross-section on
        ``surface``; 0 for hyperbolic orbits or when no boundary was computed.
    area_error : float
        Uncertainty of ``area``: sampling error and resolution band (see :func:`island_boundary`).
    below_resolution : bool
        Elliptic, but no confined seed at the boundary resolution (``area`` 0).
    radius : float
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
    area: float = 0.0
    area_error: float = 0.0
    below_resolution: bool = False
    radius: float = 0.0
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
            self._poly = (c, e1, e2, gx, gy, float(np.min(u @ c)))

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
            from .validation import check_points

            points = check_points(points)[0]
        return self._contains(points)

    # the region interface (see pwi_geom.Region)
    @property
    def center_float(self) -> np.ndarray:
        """Unit vector of the periodic point."""
        return self.center / np.linalg.norm(self.center)

    @property
    def area_sr(self) -> float:
        """:attr:`area` (steradians)."""
        return float(self.area)

    @property
    def radius_deg(self) -> float | None:
        """:attr:`radius` in degrees; ``None`` for a hyperbolic orbit (no island)."""
        return None if self.kind != "elliptic" else math.degrees(self.radius)

    def _contains(self, pts):
        if self._poly is None:
            return np.zeros(pts.shape[0], dtype=bool)
        c, e1, e2, gx, gy, cmin = self._poly
        nrm = np.linalg.norm(pts, axis=1)
        u = pts / np.where(nrm > 0, nrm, 1.0)[:, None]
        px, py, w = gnomonic(c, e1, e2, u)
        mask = (nrm > 0) & (w >= cmin - 1e-12) & (w > 0)
        px = np.where(mask, px, 0.0)
        py = np.where(mask, py, 0.0)
        return points_in_polygon(px, py, gx, gy, mask)

    def to_dict(self) -> dict:
        """Strict-JSON-able description (angles in degrees, areas in steradians;
        ``null`` where a value is not defined, e.g. ``radius_deg`` of a hyperbolic orbit)."""
        return {
            "period": int(self.period), "orbit": int(self.orbit), "member": int(self.member),
            "center": [float(v) for v in self.center], "kind": self.kind,
            "area_sr": float(self.area), "area_error_sr": float(self.area_error),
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
                f"center=({c}), area={self.area:.4g} sr, radius={self.radius:.4g} rad)")


# ---------------------------------------------------------------------------
# periodic orbits
# ---------------------------------------------------------------------------
def _scan_candidates(protocol, eps, P, iface, radius, grid):
    from scipy.spatial import cKDTree

    g = fibonacci_hemisphere(grid)
    g = g[g[:, 1] < -1e-3] * radius
    stack = _orbit_stack(g, protocol, eps, P, iface)
    tree = cKDTree(g)
    _, nb_idx = tree.query(g, k=11)
    out = {}
    for p in range(1, P + 1):
        res = np.linalg.norm(stack[p] - g, axis=1)
        locmin = np.all(res[:, None] <= res[nb_idx[:, 1:]], axis=1) & (res < 0.2 * radius)
        out[p] = g[locmin]
    return out


def _cell_candidates(protocol, P, radius):
    import pwi_geom

    finder = getattr(pwi_geom, "find_cells", None)
    if finder is None:
        return {}
    out = {}
    for c in finder(protocol, max_period=P, min_area=1e-4):
        out.setdefault(int(c.period), []).append(np.asarray(c.center_float, float) * radius)
    return {p: np.array(v) for p, v in out.items()}


def _solve(starts, protocol, eps, p, iface, radius):
    """Newton with the radius constraint, then without; returns (x, ok, family)."""
    x, res, ok = _newton(starts, protocol, eps, p, iface, radius=radius)
    family = ok.copy()
    bad = ~ok
    if np.any(bad):
        x2, res2, ok2 = _newton(starts[bad], protocol, eps, p, iface, radius=None)
        xb = x.copy()
        xb[bad] = x2
        okb = ok.copy()
        okb[bad] = ok2
        x, ok = xb, okb
    return x, ok, family


def periodic_orbit(protocol, eps, start, period, *, radius=None, interface="paper"):
    """Refine one periodic point of period ``period`` from ``start``.

    Returns ``(x, converged)``; with ``radius`` the solution is sought on the
    sphere ``|x| = radius`` first.

    Examples
    --------
    >>> import numpy as np
    >>> from pwi_geom import Protocol
    >>> from flowing_layer import fl_map
    >>> p = Protocol(90, 90)
    >>> x, ok = periodic_orbit(p, 0.1, 0.9 * np.array([1, -1, 1]) / np.sqrt(3), 2, radius=0.9)
    >>> bool(ok), bool(np.allclose(fl_map(x, p, 0.1, 2), x, atol=1e-9))
    (True, True)
    """
    check_protocol(protocol)
    eps = check_eps(eps)
    iface = check_interface(interface)
    p = check_n(period, "period")
    if p < 1:
        raise ValueError(f"period must be >= 1, got {period!r}")
    from .validation import check_points, check_real

    s, _ = check_points(start, "start")
    if s.shape[0] != 1:
        raise ValueError(f"start must be one point of shape (3,), got {s.shape[0]} points")
    if radius is not None:
        radius = check_real(radius, "radius", 0.0, 1.0)
    x, ok, _ = _solve(s, protocol, eps, p, iface, radius)
    return x[0], bool(ok[0])


def _least_period(x, protocol, eps, p, iface):
    stack = _orbit_stack(x[None, :], protocol, eps, p, iface)[:, 0]
    for q in range(1, p):
        if p % q == 0 and np.linalg.norm(stack[q] - x) < 1e-8:
            return q, stack[:q]
    return p, stack[:p]


# ---------------------------------------------------------------------------
# boundaries
# ---------------------------------------------------------------------------
def _confined(pts, c, rho, d_cap, radial_tol, protocol, eps, p, iface, iterations, orbits=False):
    """(confined flags, per seed the largest angular distance from c its orbit reached).

    With ``orbits``, also the f^p orbit points (k, m, 3) of the confined seeds.
    """
    ok = _inside(pts, 0.0)
    res = np.zeros(pts.shape[0], dtype=bool)
    reach = np.full(pts.shape[0], np.pi)
    if not np.any(ok):
        return (res, reach, np.zeros((iterations + 1, 0, 3))) if orbits else (res, reach)
    stack = _orbit_stack(pts[ok], protocol, eps, iterations, iface, every=p)
    r = np.linalg.norm(stack, axis=2)
    cosang = np.einsum("kij,j->ki", stack, c) / np.maximum(r, 1e-300)
    good = np.all((cosang >= math.cos(d_cap)) & (np.abs(r - rho) <= radial_tol), axis=0)
    idx = np.nonzero(ok)[0]
    res[idx] = good
    reach[idx] = np.arccos(np.clip(np.min(cosang, axis=0), -1, 1))
    if orbits:
        return res, reach, stack[:, good]
    return res, reach


def _ray_polygon_distance(lo, phi):
    """Angular distance from the centre, in directions ``phi``, of the edge of the star
    polygon with vertices at distances ``lo`` on equally spaced rays (exact: great-circle
    edges are straight in the gnomonic projection)."""
    n = len(lo)
    step = 2 * math.pi / n
    ph = np.mod(phi, 2 * math.pi)
    k = np.minimum((ph / step).astype(np.int64), n - 1)
    t0, t1 = k * step, (k + 1) * step
    r0, r1 = np.tan(lo[k]), np.tan(lo[(k + 1) % n])
    px, py = r0 * np.cos(t0), r0 * np.sin(t0)
    qx, qy = r1 * np.cos(t1) - px, r1 * np.sin(t1) - py
    wx, wy = np.cos(ph), np.sin(ph)
    den = wx * qy - wy * qx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(np.abs(den) > 0, (px * qy - py * qx) / den, 0.0)
    return np.arctan(np.maximum(t, 0.0))


def _sector_envelope(c, e1, e2, orb, n_bins, q=0.75):
    """Envelope of orbits ``orb`` (k, m, 3) about c: (sector indices (s,), distances (s,)).

    In each of ``n_bins`` angular sectors about c, each orbit's farthest point
    gives one distance; the sector's distance is the ``q``-quantile of those
    over the orbits that visit it.  The outermost confined orbits trace
    nearly the same curve, so the quantile follows it while ignoring the
    excursions of a few sticky orbits.  Sectors no orbit visits are left out.
    """
    u = orb / np.linalg.norm(orb, axis=2)[..., None]
    ang = np.arctan2(u @ e2, u @ e1)
    dist = np.arccos(np.clip(u @ c, -1.0, 1.0))
    b = np.minimum(((ang + math.pi) / (2 * math.pi) * n_bins).astype(np.int64), n_bins - 1)
    m = orb.shape[1]
    flat = b.ravel() * m + np.broadcast_to(np.arange(m), b.shape).ravel()
    best = np.full(n_bins * m, -1.0)
    np.maximum.at(best, flat, dist.ravel())
    far = best.reshape(n_bins, m)
    far[far < 0] = np.nan
    seen = np.nonzero(np.any(np.isfinite(far), axis=1))[0]
    return seen, np.nanquantile(far[seen], q, axis=1) if len(seen) else np.zeros(0)


def _check_boundary_params(n_rays, n_dist, iterations, refine, d_max):
    """Validated resolution parameters of the boundary search."""
    from .validation import check_int, check_real

    return (check_int(n_rays, "n_rays", 3), check_int(n_dist, "n_dist", 1),
            check_int(iterations, "iterations", 1), check_int(refine, "refine", 0),
            check_real(d_max, "d_max", 0.0, math.pi / 2, hi_open=False))


def island_boundary(protocol, eps, center, period, *, interface="paper", n_rays=48, n_dist=40,
                    d_max=1.0, iterations=300, refine=6, radial_tol=0.1, n_area=1000):
    """Boundary of the island about an elliptic periodic point (see module docstring).

    Returns a dict with

    * ``boundary`` (m, 3): one vertex per angular sector (``4 n_rays``
      sectors about the centre, at the sector's mid-angle), at the larger of
      the ray polygon's distance and the orbits' envelope (see the module
      docstring), on the sphere ``|p| = |center|``;
    * ``hull_area`` (sr): its solid angle; ``area`` (sr): ``hull_area`` times
      the confined fraction of about ``n_area`` quasi-uniform (golden-angle)
      seeds inside it; ``area_error``: the binomial standard error of that
      fraction combined (in quadrature) with ``area_band``, the area of a band
      of the radial resolution's width along the perimeter (the polygon can
      lie inside the true boundary by up to the resolution, so that part is
      a one-sided bias bound); ``radius`` (rad): the cap radius of ``area``;
      ``below_resolution``: no confined seed was found at this resolution
      (``area`` 0: the island, if any, is smaller than the resolution);
    * ``ray_distances`` and ``ray_area``: the last confined distance on each
      ray and the area of the ray polygon (0 if a ray had none), for
      comparison;
    * ``resolution`` (rad, radial, along the rays), ``capped`` (the cap
      ``d_max`` limited the result: a ray never escaped, or a confined orbit
      came within 5% of the cap -- then the island may be larger than
      reported; raise ``d_max``), ``surface`` and ``method``.
    """
    from .validation import check_int, check_points

    check_protocol(protocol)
    eps = check_eps(eps)
    iface = check_interface(interface)
    cpts, _ = check_points(center, "center")
    if cpts.shape[0] != 1:
        raise ValueError(f"center must be one point of shape (3,), got {cpts.shape[0]} points")
    center = cpts[0]
    period = check_int(period, "period", 1)
    n_rays, n_dist, iterations, refine, d_max = _check_boundary_params(n_rays, n_dist, iterations, refine, d_max)
    n_area = check_int(n_area, "n_area", 1)
    rho = float(np.linalg.norm(center))
    if not rho > 0:
        raise ValueError("center must not be the centre of the ball (no direction)")
    c = center / rho
    e1, e2 = tangent_basis(c)
    theta = 2 * math.pi * np.arange(n_rays) / n_rays
    d = d_max * (np.arange(n_dist) + 1) / n_dist
    seeds = rho * cap_points(c, e1, e2, d[None, :], theta[:, None])
    conf, reach = _confined(seeds.reshape(-1, 3), c, rho, d_max, radial_tol, protocol, eps, period, iface,
                            iterations)
    conf = conf.reshape(n_rays, n_dist)
    reach = reach.reshape(n_rays, n_dist)
    first_esc = np.where(np.any(~conf, axis=1), np.argmax(~conf, axis=1), n_dist)
    # the cap limited the result if a ray never escaped, or an orbit inside the boundary
    # (a seed before the first escape on its ray) came close to the cap
    inner = np.arange(n_dist)[None, :] < first_esc[:, None]
    capped = bool(np.any(first_esc == n_dist)) or bool(np.any(reach[inner] > 0.95 * d_max))
    lo = np.where(first_esc > 0, d[np.maximum(first_esc - 1, 0)], 0.0)
    hi = np.where(first_esc < n_dist, d[np.minimum(first_esc, n_dist - 1)], d_max)
    for _ in range(refine):
        mid = 0.5 * (lo + hi)
        act = hi - lo > 0
        pts = rho * cap_points(c, e1, e2, mid, theta)
        cm, rch = _confined(pts, c, rho, d_max, radial_tol, protocol, eps, period, iface, iterations)
        capped = capped or bool(np.any(rch[act & cm] > 0.95 * d_max))
        lo = np.where(act & cm, mid, lo)
        hi = np.where(act & ~cm, mid, hi)
    resolution = float(np.max(hi - lo)) if not capped else float(d_max / n_dist / 2 ** refine)
    # the orbits of the outermost confined seeds trace invariant curves inside the island;
    # their farthest points per sector sample the boundary between the rays too (elongated
    # islands, whose tips fall between the rays)
    seeds_lo = rho * cap_points(c, e1, e2, lo, theta)
    cm, _, orb = _confined(seeds_lo[lo > 0], c, rho, d_max, radial_tol, protocol, eps, period, iface, iterations,
                           orbits=True)
    n_bins = 4 * n_rays
    # the union of the ray polygon and the orbits' envelope, sector by sector
    mid = -math.pi + (np.arange(n_bins) + 0.5) * 2 * math.pi / n_bins
    vd = _ray_polygon_distance(lo, mid)
    if orb.shape[1]:
        kk, ed = _sector_envelope(c, e1, e2, orb, n_bins)
        vd[kk] = np.maximum(vd[kk], ed)
    keep = vd > 0
    verts, vd = cap_points(c, e1, e2, vd[keep], mid[keep]), vd[keep]
    hull_area = polygon_solid_angle(c, verts) if len(verts) >= 3 else 0.0
    # area: the hull's area times the fraction of it that is confined, from a golden-angle
    # (quasi-uniform) set of seeds in the hull's bounding cap
    area, area_err, n_in = 0.0, 0.0, 0
    if hull_area > 0:
        dc = min(float(np.max(vd)), math.pi / 2)
        # about n_area of them inside the polygon
        n_cap = int(min(20 * n_area, math.ceil(n_area * 2 * math.pi * (1 - math.cos(dc)) / hull_area)))
        k = np.arange(n_cap) + 0.5
        dq = np.arccos(1 - (1 - math.cos(dc)) * k / n_cap)
        tq = k * math.pi * (3 - math.sqrt(5))
        q = cap_points(c, e1, e2, dq, tq)
        gx, gy, _ = gnomonic(c, e1, e2, verts)
        qx, qy, _ = gnomonic(c, e1, e2, q)
        inside = points_in_polygon(qx, qy, gx, gy, np.ones(len(q), dtype=bool))
        n_in = int(inside.sum())
        if n_in:
            cq, _ = _confined(rho * q[inside], c, rho, d_max, radial_tol, protocol, eps, period, iface, iterations)
            f = float(cq.mean())
            area = hull_area * f
            area_err = hull_area * math.sqrt(max(f * (1 - f), 1.0 / n_in) / n_in)
    # the polygon may lie inside the true boundary by up to the radial resolution: a band of
    # that width along the perimeter
    band = 0.0
    if len(verts) >= 3:
        nxt = np.roll(verts, -1, axis=0)
        band = float(np.sum(np.arccos(np.clip(np.einsum("ij,ij->i", verts, nxt), -1, 1)))) * resolution
    area_err = math.hypot(area_err, band)
    ray_verts = cap_points(c, e1, e2, lo, theta)
    ray_area = polygon_solid_angle(c, ray_verts) if np.all(lo > 0) else 0.0
    return {
        "ray_distances": lo, "ray_area": ray_area, "hull_area": hull_area, "area_error": area_err,
        "area_band": band, "below_resolution": not area > 0,
        "boundary": rho * verts, "area": area, "radius": cap_radius_of_area(area), "resolution": resolution,
        "capped": capped, "surface": f"sphere |p| = {rho:.6g}",
        "method": (f"confinement of f^{period} orbits ({iterations} periods, cap {d_max:g} rad, "
                   f"radial tol {radial_tol:g}) on {n_rays} rays x {n_dist} distances + {refine} bisections; "
                   f"boundary: in each of {n_bins} sectors the 75% quantile of the farthest points of the "
                   f"orbits of the outermost confined seeds; area = boundary area x confined fraction of {n_in} "
                   f"quasi-uniform seeds inside it"),
    }


# ---------------------------------------------------------------------------
# the search
# ---------------------------------------------------------------------------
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
        from .validation import check_points

        s, _ = check_points(seeds, "seeds")
        for p in range(1, P + 1):
            cands[p] = np.concatenate([s, cands.get(p, np.zeros((0, 3)))])
    orbits = []  # (period, points (p,3), family)
    for p in range(1, P + 1):
        st = cands.get(p)
        if st is None or len(st) == 0:
            continue
        x, ok, family = _solve(st, protocol, eps, p, iface_i, float(radius))
        for xi, fam in zip(x[ok], family[ok]):
            q, pts = _least_period(xi, protocol, eps, p, iface_i)
            if q != p:
                continue
            if any(np.min(np.linalg.norm(o[1][:, None, :] - pts[None, :, :], axis=2)) < 1e-6
                   for o in orbits if o[0] == p):
                continue
            orbits.append((p, pts, bool(fam)))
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
                isl.update(area=b["area"], area_error=b["area_error"], below_resolution=b["below_resolution"],
                           radius=b["radius"], surface=b["surface"], boundary=b["boundary"],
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


# ---------------------------------------------------------------------------
# eps continuation
# ---------------------------------------------------------------------------
def continue_islands(protocol, eps_values, *, max_period=4, radius=0.9, interface="paper", grid=6000,
                     n_rays=32, n_dist=30, iterations=200, refine=5, d_max=1.0, bisect_vanishing=4,
                     progress=None):
    """Follow the elliptic orbits found at ``eps_values[0]`` through increasing eps.

    At each eps the centre is re-solved by Newton from the previous one, the
    orbit re-classified and its island (member 0) re-measured.  A branch
    *vanishes* at the first eps where Newton fails, the orbit turns
    hyperbolic, or the island's area is below the resolution; the vanishing
    eps is then bracketed by ``bisect_vanishing`` bisection steps
    (``vanish_bracket = (last eps alive, first eps gone)``).

    Returns
    -------
    list of dict
        ``{"orbit", "period", "points": [{"eps", "center", "kind", "area", "radius"}],
        "vanishes_at", "last_alive", "vanish_bracket"}``.

    Examples
    --------
    >>> from pwi_geom import Protocol
    >>> br = continue_islands(Protocol(57, 57), [0.0, 0.1, 0.2], max_period=3, grid=3000)
    >>> [(b["period"], b["last_alive"], b["vanishes_at"]) for b in br]
    [(3, 0.1, 0.2), (3, 0.1, 0.2)]
    """
    check_protocol(protocol)
    iface_i = check_interface(interface)
    eps_values = [check_eps(e) for e in eps_values]
    if len(eps_values) < 1 or any(b <= a for a, b in zip(eps_values, eps_values[1:])):
        raise ValueError("eps_values must be a non-empty increasing sequence in [0, 0.5)")
    start = [i for i in find_islands(protocol, eps_values[0], max_period=max_period, radius=radius,
                                     interface=interface, grid=grid, boundary=False)
             if i.kind == "elliptic" and i.member == 0]
    branches = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(start) * len(eps_values), desc="continuation")
    def measure(x, e, p):
        """(alive, x, kind, area, radius) at eps e, Newton from x."""
        r = _follow(x, protocol, e, p, iface_i, interface, radius, n_rays=n_rays, n_dist=n_dist, d_max=d_max,
                    iterations=iterations, refine=refine)
        if r is None:
            return False, x, None, 0.0, 0.0
        x, kind, _, _, _, b = r
        if kind != "elliptic":
            return False, x, kind, 0.0, 0.0
        return b["area"] > 0.0, x, kind, b["area"], b["radius"]

    for isl in start:
        br = {"orbit": isl.orbit, "period": isl.period, "points": [], "vanishes_at": None,
              "last_alive": None, "vanish_bracket": None}
        x = isl.center.copy()
        for e in eps_values:
            alive, xn, kind, area, rad = measure(x, e, isl.period)
            br["points"].append({"eps": e, "center": [float(v) for v in xn], "kind": kind,
                                 "area": float(area), "radius": float(rad)})
            if bar is not None:
                bar.update(1)
            if not alive:
                br["vanishes_at"] = e
                break
            x = xn
            br["last_alive"] = e
        if br["vanishes_at"] is not None and br["last_alive"] is not None and bisect_vanishing > 0:
            lo, hi, xl = br["last_alive"], br["vanishes_at"], x
            for _ in range(bisect_vanishing):
                mid = 0.5 * (lo + hi)
                alive, xm, *_ = measure(xl, mid, isl.period)
                if alive:
                    lo, xl = mid, xm
                else:
                    hi = mid
            br["vanish_bracket"] = (lo, hi)
        branches.append(br)
    if bar is not None:
        bar.close()
    return branches


# ---------------------------------------------------------------------------
# mixing barriers
# ---------------------------------------------------------------------------
def barrier_orbit(protocol, eps, seed_point, iterations=500, *, interface="paper", half=False):
    """Orbit ``f^k(seed_point)``, ``k = 0..iterations`` (the paper's grey points).

    With ``half=True`` the seed is taken at time 1/2 (it starts with W), like
    the red tracers.  Returns an array (iterations + 1, 3).
    """
    check_protocol(protocol)
    eps = check_eps(eps)
    iface = check_interface(interface)
    n = check_n(iterations, "iterations")
    from .validation import check_points

    s, _ = check_points(seed_point, "seed_point")
    if s.shape[0] != 1:
        raise ValueError(f"seed_point must be one point (3,), got shape {np.shape(seed_point)}")
    start = s
    out = [s[0]]
    if half and n >= 1:
        m = flow_model(protocol, eps, INTERFACES[iface])
        start = m.flow(s, 1, m.theta[1], validate=False)
        out.append(start[0])
        n -= 1
    stack = _orbit_stack(start, protocol, eps, n, iface)[1:, 0]
    return np.concatenate([np.array(out), stack])


def find_barrier(section, *, bins=40, min_count=5, dominance=0.65, iterations=None):
    """A seed between the blue- and red-dominated regions of a section, and its orbit.

    The bottom view is binned (``bins x bins``, bulk points of all stored
    iterations); a bin is blue (red) dominated when that colour's share of its
    ``>= min_count`` points, each colour weighted by the inverse of its total,
    is at least ``dominance``.  The seed is the centre of
    the mixed bin (neither dominated) with the most blue- and red-dominated
    neighbours, lifted to the section sphere.  Returns ``(seed, orbit)`` or
    ``(None, None)`` if the section shows no such interface.
    """
    from .plotting import _stroboscopic_split

    split = _stroboscopic_split(section, slice(1, None))
    edges = np.linspace(-1, 1, bins + 1)
    hb = np.histogram2d(split["blue"][0][:, 0], split["blue"][0][:, 2], bins=[edges, edges])[0]
    hr = np.histogram2d(split["red"][0][:, 0], split["red"][0][:, 2], bins=[edges, edges])[0]
    tot = hb + hr
    # fractions normalised by the colour totals (the colours need not be equally many in the bulk)
    nb_, nr_ = max(hb.sum(), 1.0), max(hr.sum(), 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        fb = (hb / nb_) / (hb / nb_ + hr / nr_)
    enough = tot >= min_count
    blue_dom = enough & (fb >= dominance)
    red_dom = enough & (fb <= 1 - dominance)
    mixed = enough & ~blue_dom & ~red_dom
    cand = []
    for i in range(1, bins - 1):
        for j in range(1, bins - 1):
            if not mixed[i, j]:
                continue
            nbb = blue_dom[i - 1:i + 2, j - 1:j + 2].sum()
            nbr = red_dom[i - 1:i + 2, j - 1:j + 2].sum()
            if min(nbb, nbr) > 0:
                cand.append((i, j))
    r = section.radius
    centres = np.array([[0.5 * (edges[i] + edges[i + 1]), 0.5 * (edges[j] + edges[j + 1])] for i, j in cand])
    if len(centres):
        centres = centres[np.einsum("ij,ij->i", centres, centres) < r * r]
    if len(centres) == 0:
        return None, None
    seeds = np.stack([centres[:, 0], -np.sqrt(r * r - np.einsum("ij,ij->i", centres, centres)),
                      centres[:, 1]], axis=1)
    n = section.iterations if iterations is None else iterations
    iface = check_interface(section.interface)
    # score: the fraction of an orbit's bulk points that fall in interface (mixed) bins
    stack = _orbit_stack(seeds, section.protocol, section.eps, n, iface)[1:]
    from .flow import in_layer

    flat = stack.reshape(-1, 3)
    lay = in_layer(np.clip(flat, -1, 1) / np.maximum(1, np.linalg.norm(flat, axis=1))[:, None],
                   section.protocol, "W", section.eps, interface=section.interface).reshape(stack.shape[:2])
    ix = np.clip(np.searchsorted(edges, stack[..., 0]) - 1, 0, bins - 1)
    jz = np.clip(np.searchsorted(edges, stack[..., 2]) - 1, 0, bins - 1)
    inmix = mixed[ix, jz] & ~lay
    score = inmix.sum(axis=0) / np.maximum((~lay).sum(axis=0), 1)
    k = int(np.argmax(score))
    orbit = np.concatenate([seeds[k][None, :], stack[:, k]])
    return seeds[k], orbit
