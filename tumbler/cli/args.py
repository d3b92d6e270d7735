"""Argument helpers shared by every ``tumbler`` subcommand: the protocol
arguments and range-checked numbers (errors name the option and its range)."""

from __future__ import annotations

import math

__all__ = ["add_protocol_args", "protocol_from_args", "parse_int", "parse_float", "check_output_path"]


def add_protocol_args(p, angle_help: str = "U angle in degrees (57, 57.5, 115/2)") -> None:
    """``THETA_Z THETA_X [--axis-angle G] [--sense paper|right]``."""
    p.add_argument("theta_z", metavar="THETA_Z", help=angle_help)
    p.add_argument("theta_x", metavar="THETA_X", help="W angle in degrees")
    p.add_argument("--axis-angle", default="90", metavar="G",
                   help="angle of the second axis (sin G, 0, cos G) from z, degrees, 0 < G < 180 (default 90)")
    p.add_argument("--sense", choices=("paper", "right"), default="paper",
                   help="rotation senses: 'paper' (MODEL.md) or 'right' (both right-handed)")


def protocol_from_args(args):
    from pwi_geom import Protocol

    return Protocol(args.theta_z, args.theta_x, axis_angle=getattr(args, "axis_angle", 90),
                    sense=getattr(args, "sense", "paper"))


def parse_int(s, name: str, lo: int, hi: int) -> int:
    """An integer in ``[lo, hi]``."""
    try:
        v = int(s)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {s!r}") from None
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {v}")
    return v


def parse_float(s, name: str, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = True) -> float:
    """A finite number in the range ``[lo, hi)`` (bounds open or closed as asked)."""
    try:
        v = float(s)
    except (TypeError, ValueError):
        v = float("nan")
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must be a number in {lb}{lo}, {hi}{rb}, got {s!r}")
    return v


def check_output_path(path, name: str = "output file"):
    """Fail before a long computation if ``path`` cannot be written."""
    import os

    if path is None:
        return None
    d = os.path.dirname(os.path.abspath(os.fspath(path)))
    if not os.path.isdir(d):
        raise ValueError(f"{name} {path!r}: directory {d!r} does not exist")
    if not os.access(d, os.W_OK):
        raise ValueError(f"{name} {path!r}: directory {d!r} is not writable")
    return path
