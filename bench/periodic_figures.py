"""Figures of the periodic tilings for ``docs/periodic.md`` (bottom view, tiles coloured by orbit).

    python bench/periodic_figures.py docs/figures
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pwi_geom import Protocol, periodicity  # noqa: E402
from pwi_geom.plotting import plot_rim, project  # noqa: E402

#: (file stem, protocol arguments)
TILINGS = [("periodic_acos13_g60_right", ("acos(1/3)", "acos(1/3)", 60, "right")),
           ("periodic_90_90", (90, 90, 90, "paper")),
           # alpha = pi/5, beta = 3 pi/5: 31 tiles, level 30
           ("periodic_sqrt5_g60_right", ("acos(sqrt(5)/3)", "acos(sqrt(5)/3)", 60, "right")),
           # alpha = pi/5, beta = pi/3: 16 tiles, level 15, G = 108
           ("periodic_pi5_pi3_right", ("acos((-1/4+sqrt(5)/4)/(5/4-sqrt(5)/4))",
                                       "acos((-1/4+sqrt(5)/4)/(5/4-sqrt(5)/4))", "acos(1/4-sqrt(5)/4)", "right"))]


def draw(stem, args, folder):
    p = Protocol(*args)
    v = periodicity(p, 60)
    assert v.verdict == "periodic", (args, v.verdict)
    fig, ax = plt.subplots(figsize=(3.2, 3.2), dpi=100)
    cmap = plt.get_cmap("tab10")
    for t in v.tiles:
        xy = project(t.polygon.boundary_float(200), "bottom")
        ax.fill(xy[:, 0], xy[:, 1], color=cmap(t.orbit % 10), alpha=0.8, lw=0)
        ax.plot(xy[:, 0], xy[:, 1], color="k", lw=0.6)
        if t.center_float is not None:
            c = project(np.asarray(t.center_float)[None, :], "bottom")[0]
            ax.text(c[0], c[1], str(t.period), ha="center", va="center", fontsize=7)
    plot_rim(ax, "bottom")
    ax.set_title(f"{p!r}"[9:-1].replace("axis_angle=", "G=").replace("sense=", ""), fontsize=5, wrap=True)
    ax.set_xticks([]), ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(f"{folder}/{stem}.png")
    plt.close(fig)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "docs/figures"
    for stem, args in TILINGS:
        draw(stem, args, out)
