"""Make the atlas shipped with the package (``python -m tumbler.explore.make_default_atlas``).

The explorer opens it when no store is given: the G = 90 domain
``theta_z, theta_x = 0:90:3`` (it holds the paper's (57, 57) and (90, 90)),
cells complete to period 12 and area 1e-3 sr, the same as::

    tumbler atlas --theta-z 0:90:3 --theta-x 0:90:3 --max-period 12 --min-area 1e-3 --out atlas.zarr

(about a minute and a half of one core).  A test checks that the shipped file equals
a fresh computation on a subset of its grid.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["DEFAULT_PARAMS", "make_default_atlas", "main"]

#: the arguments of tumbler.atlas.atlas for the shipped atlas
DEFAULT_PARAMS = {"theta_z": "0:90:3", "theta_x": "0:90:3", "axis_angle": [90], "max_period": 12,
                  "min_area": 1e-3, "sense": "paper"}


def _grid(text):
    a, b, s = (int(v) for v in text.split(":"))
    return list(range(a, b + 1, s))


def make_default_atlas(path=None, *, workers: int = 1, progress: bool = False):
    """Compute the shipped atlas and write it to ``path`` (default: the package's file)."""
    from tumbler.atlas import atlas

    from .store import DEFAULT_ATLAS, save_npz

    p = DEFAULT_PARAMS
    ds = atlas(_grid(p["theta_z"]), _grid(p["theta_x"]), p["axis_angle"], sense=p["sense"],
               max_period=p["max_period"], min_area=p["min_area"], workers=workers, progress=progress)
    save_npz(ds, DEFAULT_ATLAS if path is None else path)
    return ds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tumbler.explore.make_default_atlas", description=__doc__)
    ap.add_argument("--out", default=None, help="output .npz (default: the package's data file)")
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    ds = make_default_atlas(a.out, workers=a.workers, progress=sys.stderr.isatty())
    print(f"{ds.sizes['theta_z']} x {ds.sizes['theta_x']} protocols written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
