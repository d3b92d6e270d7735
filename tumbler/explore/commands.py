"""The command lines that reproduce what a view of the explorer shows.

>>> cells_command({"theta_z": "57", "theta_x": "57", "axis_angle": "90", "sense": "paper",
...                "max_period": 12, "min_area": 1e-4, "iterations": 40})
'tumbler cells 57 57 --max-period 12 --min-area 0.0001 --iterations 40 --json --plot cells.png'
>>> cells_command({"theta_z": "acos(1/3)", "theta_x": "-57", "axis_angle": "60", "sense": "right",
...                "max_period": 6, "min_area": 0.0, "iterations": 10})
"tumbler cells 'acos(1/3)' -57 --axis-angle 60 --sense right --max-period 6 --min-area 0.0 --iterations 10 --json --plot cells.png"
"""

from __future__ import annotations

import shlex

__all__ = ["cells_command", "islands_command"]


def _protocol(params) -> list[str]:
    out = [shlex.quote(params["theta_z"]), shlex.quote(params["theta_x"])]
    if params.get("axis_angle", "90") != "90":
        out += ["--axis-angle", shlex.quote(params["axis_angle"])]
    if params.get("sense", "paper") != "paper":
        out += ["--sense", params["sense"]]
    return out


def cells_command(params: dict, plot: str = "cells.png") -> str:
    """``tumbler cells`` with the same protocol and limits (its ``--json`` and ``--plot``)."""
    return " ".join(["tumbler", "cells", *_protocol(params), "--max-period", str(params["max_period"]),
                     "--min-area", repr(float(params["min_area"])), "--iterations", str(params["iterations"]),
                     "--json", "--plot", shlex.quote(plot)])


def islands_command(params: dict, plot: str = "islands.png") -> str:
    """``tumbler islands`` with the same protocol, eps and limits (its ``--json`` and ``--plot``).

    >>> islands_command({"theta_z": "57", "theta_x": "57", "eps": 0.15, "fl_max_period": 3, "grid": 6000,
    ...                  "interface": "paper"})
    'tumbler islands 57 57 --eps 0.15 --max-period 3 --grid 6000 --interface paper --json --plot islands.png'
    """
    return " ".join(["tumbler", "islands", *_protocol(params), "--eps", repr(float(params["eps"])),
                     "--max-period", str(params["fl_max_period"]), "--grid", str(params["grid"]),
                     "--interface", params["interface"], "--json", "--plot", shlex.quote(plot)])
