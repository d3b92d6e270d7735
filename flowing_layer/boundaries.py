"""Island boundaries and area estimation about an elliptic periodic point.

Method (:func:`island_boundary`)
--------------------------------
1. **Confinement.**  On the sphere through the periodic point
   (``|x| = |c|``), seeds are placed on ``n_rays`` geodesic rays from the
   centre at ``n_dist`` equally spaced angular distances up to ``d_max``.  A
   seed is *confined* if its ``f^p`` orbit stays, for ``iterations`` periods,
   within angular distance ``d_max`` of the centre and within ``radial_tol``
   of the sphere.  Along each ray the last confined distance before the first
   escape is refined by ``refine`` bisection steps (radial resolution
   ``d_max / n_dist / 2^refine``).
2. **Boundary.**  The orbits of these outermost confined seeds trace
   invariant curves that go all the way round the island, also between the
   rays: in each of ``4 n_rays`` sectors about the centre the 75% quantile
   over these orbits of their farthest point is a vertex.  The boundary is
   the union, sector by sector, of that envelope and the polygon through the
   ray points: both are star-shaped about the centre, so their union has, in
   each sector, the larger of the two distances.
3. **Size.**  ``area`` is the solid angle (steradians) of the boundary
   polygon, seen from the centre of the ball (the area on the section sphere
   divided by its radius squared, so it compares directly with PWI cell
   areas), times the confined fraction of about ``n_area`` golden-angle
   seeds inside it; ``area_error`` combines the binomial error of that
   fraction with the band of the radial resolution along the perimeter.
   ``radius`` is the angular radius (radians) of the cap of equal solid
   angle.  ``surface`` names the sphere.
"""

from __future__ import annotations

import math

import numpy as np

from ._geometry import (cap_points, cap_radius_of_area, gnomonic, planar_polygon, points_in_polygon,
                        polygon_solid_angle, tangent_basis)
from .periodic_orbits import _inside, _orbit_stack
from .validation import check_eps, check_interface, check_protocol

__all__ = ["island_boundary"]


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
    from .validation import check_int, check_points_in

    check_protocol(protocol)
    eps = check_eps(eps)
    iface = check_interface(interface)
    cpts = check_points_in(center, "half_ball", "center")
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
        inside = points_in_polygon(planar_polygon(gx, gy), qx, qy)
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
