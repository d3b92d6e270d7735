"""Orbits of the PWI cells and of the FL islands, lettered as in the paper.

Cell labels follow the map: ``A2 = f(A1)``, ``A3 = f(A2)``; orbits are
lettered by decreasing cell area.
"""

from __future__ import annotations

import string

import numpy as np

__all__ = ["order_orbits", "island_orbits"]


def order_orbits(protocol, cells):
    """Group cells by orbit, each orbit in map order (``f`` of item i is item
    i+1), orbits sorted by decreasing area; returns ``[(letter, [cells])]``."""
    from pwi_geom import forward

    by_orbit: dict[int, list] = {}
    for c in cells:
        by_orbit.setdefault(c.orbit, []).append(c)
    ordered = []
    for orb, cs in by_orbit.items():
        seq = [cs[0]]
        rest = cs[1:]
        while rest:
            nxt = forward(seq[-1].center_float, protocol, 1)
            hit = [c for c in rest if c.contains(nxt)[0]]
            if not hit:  # float failure near a tiny cell: keep the found order
                seq.extend(rest)
                break
            seq.append(hit[0])
            rest.remove(hit[0])
        ordered.append(seq)
    ordered.sort(key=lambda s: (-s[0].area_sr, s[0].period, s[0].orbit))
    letters = string.ascii_uppercase
    return [(letters[i] if i < 26 else f"O{i}", s) for i, s in enumerate(ordered)]


def island_orbits(islands):
    """Elliptic FL island orbits with a measured area, largest first, as
    dicts; and the number of other (hyperbolic) orbits."""
    orbs: dict = {}
    for i in islands:
        if i.kind == "elliptic" and i.area_sr > 0:
            orbs.setdefault(i.orbit, []).append(i)
    out = []
    for k, members in orbs.items():
        members.sort(key=lambda i: i.member)
        out.append({"orbit": int(k), "period": int(members[0].period), "n_members": len(members),
                    "area_sr_each": float(np.mean([m.area_sr for m in members])),
                    "radius_deg_each": float(np.degrees(np.mean([m.radius_rad for m in members]))),
                    "rotation_deg": members[0].rotation_deg,
                    # bottom view (x, z) of the radial projection of each centre
                    "centers_bottom_view": [[round(float(v), 5) for v in (m.center /
                                            np.linalg.norm(m.center))[[0, 2]]] for m in members]})
    out.sort(key=lambda o: (-o["area_sr_each"], o["period"]))
    n_hyp = len({i.orbit for i in islands if i.kind != "elliptic"})
    return out, n_hyp
