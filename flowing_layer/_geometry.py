"""Small geometric helpers for islands (private): tangent bases, caps, gnomonic
coordinates, spherical polygon areas, planar point-in-polygon (shapely)."""

from __future__ import annotations

import math

import numpy as np


def tangent_basis(c):
    """Orthonormal (e1, e2) spanning the tangent plane at unit vector c."""
    c = np.asarray(c, float) / np.linalg.norm(c)
    ref = np.array([0.0, 1.0, 0.0]) if abs(c[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(c, ref)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c, e1)
    return e1, e2


def cap_points(c, e1, e2, d, theta):
    """Unit vectors at angular distance d (array) from c in directions theta (array)."""
    d = np.asarray(d, float)
    theta = np.asarray(theta, float)
    return (np.cos(d)[..., None] * c
            + np.sin(d)[..., None] * (np.cos(theta)[..., None] * e1 + np.sin(theta)[..., None] * e2))


def polygon_solid_angle(c, verts):
    """Solid angle of the star-shaped spherical polygon ``verts`` (unit, ordered) about ``c``.

    Sum over the fan of triangles (c, v_k, v_k+1), Van Oosterom-Strackee.
    """
    a = np.asarray(c, float)
    b = np.asarray(verts, float)
    cc = np.roll(b, -1, axis=0)
    num = np.einsum("j,ij->i", a, np.cross(b, cc))
    den = 1 + b @ a + np.einsum("ij,ij->i", b, cc) + cc @ a
    return float(np.abs(np.sum(2 * np.arctan2(num, den))))


def cap_radius_of_area(area):
    """Angular radius of the spherical cap of solid angle ``area``."""
    return math.acos(max(-1.0, min(1.0, 1 - area / (2 * math.pi))))


def gnomonic(c, e1, e2, u):
    """Gnomonic coordinates of unit vectors u about c (valid where u.c > 0)."""
    w = u @ c
    with np.errstate(divide="ignore", invalid="ignore"):
        return (u @ e1) / w, (u @ e2) / w, w


def planar_polygon(vx, vy):
    """A prepared shapely polygon with vertices (vx, vy) (for :func:`points_in_polygon`)."""
    import shapely

    poly = shapely.Polygon(np.column_stack([np.asarray(vx, float), np.asarray(vy, float)]))
    shapely.prepare(poly)
    return poly


def points_in_polygon(poly, px, py):
    """Whether the points (px, py) lie inside the planar polygon ``poly`` (:func:`planar_polygon`).

    ``shapely.contains_xy`` on the prepared polygon: measured 6-25x faster than the
    even-odd numba loop over every edge it replaced (1e5 tracers x a 192-vertex island).
    """
    import shapely

    if not shapely.is_prepared(poly):  # e.g. after unpickling
        shapely.prepare(poly)
    return np.asarray(shapely.contains_xy(poly, np.asarray(px, float), np.asarray(py, float)), dtype=bool)


def fibonacci_hemisphere(n):
    """n nearly uniform unit vectors with y < 0 (Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    y = -i / n  # uniform in (-1, 0)
    phi = i * math.pi * (3 - math.sqrt(5))
    rho = np.sqrt(1 - y * y)
    return np.stack([rho * np.cos(phi), y, rho * np.sin(phi)], axis=1)
