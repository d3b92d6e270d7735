"""Eps continuation of islands: :func:`continue_islands`.

The elliptic orbits found at the first eps are followed through increasing
eps by Newton from the previous centre (:mod:`flowing_layer.periodic_orbits`),
re-classified and re-measured (:func:`flowing_layer.island_boundary`) at each
eps; the eps where a branch vanishes is bracketed by bisection.
"""

from __future__ import annotations

from .islands import _follow, find_islands
from .validation import check_eps, check_interface, check_protocol

__all__ = ["continue_islands"]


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
