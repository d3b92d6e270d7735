"""Mixing barriers of a Poincare section: :func:`barrier_orbit`, :func:`find_barrier`.

A barrier is an orbit (the paper's grey points) that runs between the regions
dominated by the blue and by the red tracers of a section
(:func:`flowing_layer.poincare_section`).
"""

from __future__ import annotations

import numpy as np

from .model import flow_model
from .periodic_orbits import _orbit_stack
from .validation import INTERFACES, check_eps, check_interface, check_n, check_protocol

__all__ = ["barrier_orbit", "find_barrier"]


def barrier_orbit(protocol, eps, seed_point, iterations=500, *, interface="paper", half=False):
    """Orbit ``f^k(seed_point)``, ``k = 0..iterations`` (the paper's grey points).

    With ``half=True`` the seed is taken at time 1/2 (it starts with W), like
    the red tracers.  Returns an array (iterations + 1, 3).
    """
    check_protocol(protocol)
    eps = check_eps(eps)
    iface = check_interface(interface)
    n = check_n(iterations, "iterations")
    from .validation import check_points_in

    s = check_points_in(seed_point, "half_ball", "seed_point")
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
