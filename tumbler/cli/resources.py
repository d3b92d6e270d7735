"""Resource checks of the ``tumbler`` subcommands, made before anything runs.

Commands whose memory grows with their arguments estimate their peak first
(:func:`check_memory`, against ``MemAvailable`` of ``/proc/meminfo``) and
refuse, in one line with the estimate and the available memory, what would
not fit.  Runs whose estimated time is over a day on this machine are refused
unless ``--yes`` (:func:`check_time`).  ``--workers`` is capped at the CPUs
this process may use (:func:`usable_cpus`).

The coefficients below are measured peaks (``ru_maxrss`` of the whole
command, figure included) divided by the size of the run, rounded up; the
speeds are rounded *up* from measured ones, so the time estimate is a lower
bound and a refused run is certainly too long.
"""

from __future__ import annotations

__all__ = ["available_memory", "usable_cpus", "format_bytes", "format_seconds", "check_memory", "check_time",
           "ABSURD_SECONDS", "BASE_BYTES"]

from diffusion.resources import MAX_SECONDS as ABSURD_SECONDS
from diffusion.resources import available_memory, check_memory, format_bytes, format_seconds, usable_cpus
from diffusion.resources import check_time as _check_time

#: Interpreter, numpy, numba kernels and matplotlib: the peak of a tiny run.
BASE_BYTES = 300e6

# tumbler pwi --method points: float32 trajectories (12 B per tracer-iteration
# and colour), float64 copies and projections for the figure; measured 225 and
# 286 B per (iteration x seed) at 4000 x 1000 and 2000 x 1000 with both colours.
PWI_POINTS_BYTES = 180.0
# tumbler section: float32 blue/red (24 B per tracer-iteration), plus the figure
# (scatter of every point: measured ~485 B per tracer-iteration with --plot).
SECTION_BYTES = 32.0
SECTION_PLOT_BYTES = 500.0
# tumbler islands: the scan grid and its Newton starts, per grid point (a few
# float64 (n, 3) arrays; 6000 and 60000 points both peaked near the base).
ISLANDS_GRID_BYTES = 500.0
# tumbler residence / track --compare: diffusion.estimate_resources (the library's estimate).

# Speeds per worker rounded up from measurements on a 2-core machine:
# section 7.7e6 tracer-iterations/s (both colours).
SECTION_TRACER_ITERATIONS_PER_S = 2e7
PWI_POINTS_PER_S = 2e7
ISLANDS_GRID_PERIOD2_PER_S = 1e5          # grid x max_period^2 per s (--max-period 20: 142 s, ~1.7e4)


def check_time(seconds: float, what: str, yes: bool) -> None:
    """Refuse (ValueError, one line) a run estimated over :data:`ABSURD_SECONDS`, unless ``yes``.

    >>> check_time(1e9, "--iterations 10^12", False)
    Traceback (most recent call last):
    ...
    ValueError: --iterations 10^12 would take at least 31.7 years on this machine (estimated); pass --yes to run it anyway
    >>> check_time(1e9, "--iterations 10^12", True)
    """
    _check_time(seconds, what, confirm=yes, how="pass --yes")
