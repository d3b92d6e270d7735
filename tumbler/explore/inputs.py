"""What the page may send, checked before anything runs.

Nothing the browser sends is a path, code or a pickle: only angle texts,
parsed by the command line's own parser (:func:`tumbler.cli.args.protocol_from_args`,
so every form ``tumbler cells`` accepts is accepted here, and nothing else),
numbers within the command line's bounds, and choices among fixed values.
Each function raises ``ValueError`` with one line naming the field, which the
page shows as a message.

The page also has its own, tighter caps on what a click may ask of the
server's single worker (:data:`PAGE_LIMITS`), stated in the message.

Examples
--------
>>> p = cells_request("57", "57", "90", "paper", "12", "1e-4", "40")
>>> p["theta_z"], p["max_period"], p["min_area"], p["iterations"]
('57', 12, 0.0001, 40)
>>> cells_request("57", "fifty", "90", "paper", "12", "1e-4", "40")
Traceback (most recent call last):
...
ValueError: theta_x must be a finite number of degrees (an integer, decimal or fraction such as 57, '57.5' or '115/2'), got 'fifty'
>>> cells_request("57", "57", "90", "paper", "500", "1e-4", "40")
Traceback (most recent call last):
...
ValueError: max period must be at most 30 in the explorer (the command line goes to 100000: tumbler cells --max-period 500)
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math

__all__ = ["protocol_from_text", "cells_request", "islands_request", "SENSES", "PAGE_LIMITS", "MAX_TEXT"]

SENSES = ("paper", "right")
#: longest angle text accepted from the page
MAX_TEXT = 200
#: the page's own caps (the command line's bounds are checked first)
PAGE_LIMITS = {"max period": 30, "iterations": 2000, "fl max period": 6, "fl grid": 60000}


def _text(value, name: str) -> str:
    s = "" if value is None else str(value).strip()
    if not s:
        raise ValueError(f"{name} is empty; give an angle in degrees (57, 57.5, 115/2)")
    if len(s) > MAX_TEXT:
        raise ValueError(f"{name} is longer than {MAX_TEXT} characters")
    return s


def protocol_from_text(theta_z, theta_x, axis_angle="90", sense="paper"):
    """``(protocol, label, notes)`` from the page's texts, read exactly as the
    command line reads ``THETA_Z THETA_X --axis-angle G --sense S``.

    ``notes``: what the command line would say on stderr (angles reduced
    modulo 180), one per line.

    >>> proto, label, notes = protocol_from_text("237", "57")
    >>> label, notes
    ('Protocol(57, 57)', ['theta_z 237 reduced modulo 180 to 57'])
    """
    from tumbler.cli.args import protocol_from_args

    if sense not in SENSES:
        raise ValueError(f"sense must be one of {', '.join(SENSES)}, got {str(sense)[:20]!r}")
    args = argparse.Namespace(command="explore", theta_z=_text(theta_z, "theta_z"),
                              theta_x=_text(theta_x, "theta_x"), axis_angle=_text(axis_angle, "axis angle G"),
                              sense=sense)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            proto = protocol_from_args(args)
        except (ValueError, TypeError) as exc:
            text = str(exc).strip().splitlines()
            raise ValueError(text[0] if text else "bad angle") from None
    notes = [line.split("note: ", 1)[-1] for line in err.getvalue().splitlines() if line.strip()]
    return proto, args.protocol_label, notes


def _int(value, name: str, cli_name: str, lo: int, hi: int, cap: int | None = None) -> int:
    from tumbler.cli.args import parse_int

    try:
        v = parse_int(value, cli_name, lo, hi)
    except ValueError as exc:
        raise ValueError(str(exc).replace(cli_name, name, 1)) from None
    if cap is not None and v > cap:
        raise ValueError(f"{name} must be at most {cap} in the explorer (the command line goes to {hi}: "
                         f"{_CLI_HINT[name]} {value})")
    return v


def _float(value, name: str, cli_name: str, lo: float, hi: float, **kw) -> float:
    from tumbler.cli.args import parse_float

    try:
        return parse_float(value, cli_name, lo, hi, **kw)
    except ValueError as exc:
        raise ValueError(str(exc).replace(cli_name, name, 1)) from None


_CLI_HINT = {"max period": "tumbler cells --max-period", "iterations": "tumbler cells --iterations",
             "fl max period": "tumbler islands --max-period", "fl grid": "tumbler islands --grid"}


def _angles(theta_z, theta_x, axis_angle, sense) -> dict:
    proto, label, notes = protocol_from_text(theta_z, theta_x, axis_angle, sense)
    return {"theta_z": str(theta_z).strip(), "theta_x": str(theta_x).strip(),
            "axis_angle": str(axis_angle).strip(), "sense": sense, "label": label, "notes": notes}


def cells_request(theta_z, theta_x, axis_angle, sense, max_period, min_area, iterations) -> dict:
    """Checked parameters of an exact-cells computation (``tumbler cells``'s bounds)."""
    out = _angles(theta_z, theta_x, axis_angle, sense)
    out["max_period"] = _int(max_period, "max period", "--max-period", 1, 100000, PAGE_LIMITS["max period"])
    out["min_area"] = _float(min_area, "min area", "--min-area", 0.0, 2 * math.pi)
    out["iterations"] = _int(iterations, "iterations", "--iterations", 0, 100000, PAGE_LIMITS["iterations"])
    return out


def islands_request(theta_z, theta_x, axis_angle, sense, eps, max_period="3", grid="6000",
                    interface="paper") -> dict:
    """Checked parameters of a flowing-layer computation (``tumbler islands``'s
    bounds, its memory and time estimates and refusals)."""
    from tumbler.cli.args import INTERFACES
    from tumbler.cli.resources import (BASE_BYTES, ISLANDS_GRID_BYTES, ISLANDS_GRID_PERIOD2_PER_S, check_memory,
                                       check_time)

    out = _angles(theta_z, theta_x, axis_angle, sense)
    out["eps"] = _float(eps, "eps", "--eps", 0.0, 0.5)
    out["fl_max_period"] = _int(max_period, "fl max period", "--max-period", 1, 50, PAGE_LIMITS["fl max period"])
    out["grid"] = _int(grid, "fl grid", "--grid", 100, 10 ** 7, PAGE_LIMITS["fl grid"])
    if interface not in INTERFACES:
        raise ValueError(f"interface must be one of {', '.join(INTERFACES)}, got {str(interface)[:20]!r}")
    out["interface"] = interface
    g, P = out["grid"], out["fl_max_period"]
    what = f"grid {g}, max period {P}"
    check_memory(BASE_BYTES + ISLANDS_GRID_BYTES * g, what, "reduce the grid")
    check_time(g * P * P / ISLANDS_GRID_PERIOD2_PER_S, what, False)
    return out
