"""Small geometric kernels for islands (private)."""

from __future__ import annotations

import math

import numba as nb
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


@nb.njit(cache=True)
def _pip_kernel(px, py, vx, vy, out):
    m = vx.shape[0]
    for i in range(px.shape[0]):
        x = px[i]
        y = py[i]
        inside = False
        j = m - 1
        for k in range(m):
            yk = vy[k]
            yj = vy[j]
            if (yk > y) != (yj > y):
                xi = vx[k] + (y - yk) * (vx[j] - vx[k]) / (yj - yk)
                if x < xi:
                    inside = not inside
            j = k
        out[i] = out[i] and inside


def gnomonic(c, e1, e2, u):
    """Gnomonic coordinates of unit vectors u about c (valid where u.c > 0)."""
    w = u @ c
    with np.errstate(divide="ignore", invalid="ignore"):
        return (u @ e1) / w, (u @ e2) / w, w


def points_in_polygon(px, py, vx, vy, mask):
    """Even-odd test of (px, py) in polygon (vx, vy); ``mask`` pre-filters (modified)."""
    out = np.ascontiguousarray(mask, dtype=np.bool_).copy()
    _pip_kernel(np.ascontiguousarray(px, float), np.ascontiguousarray(py, float),
                np.ascontiguousarray(vx, float), np.ascontiguousarray(vy, float), out)
    return out


def fibonacci_hemisphere(n):
    """n nearly uniform unit vectors with y < 0 (Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    y = -i / n  # uniform in (-1, 0)
    phi = i * math.pi * (3 - math.sqrt(5))
    rho = np.sqrt(1 - y * y)
    return np.stack([rho * np.cos(phi), y, rho * np.sin(phi)], axis=1)
