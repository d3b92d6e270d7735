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

#: A run estimated to take longer than this (one day) needs ``--yes``.
ABSURD_SECONDS = 86400.0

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
# tumbler residence / track --compare: positions, labels and sojourn
# bookkeeping per tracer (2000 and 8000 tracers both peaked near the base),
# plus one interpreter per worker process.
RESIDENCE_TRACER_BYTES = 400.0
WORKER_BYTES = 150e6

# Speeds per worker rounded up from measurements on a 2-core machine:
# residence 1.75e6 tracer-iterations/s at eps = 0 and 5.2e4 at eps = 0.15 (one
# process), section 7.7e6 tracer-iterations/s (both colours).
RESIDENCE_TRACER_ITERATIONS_PER_S = 4e6   # eps = 0 (the piecewise isometry)
RESIDENCE_FL_TRACER_ITERATIONS_PER_S = 2e5  # eps > 0 (the flowing-layer map)
SECTION_TRACER_ITERATIONS_PER_S = 2e7
PWI_POINTS_PER_S = 2e7
ISLANDS_GRID_PERIOD2_PER_S = 1e5          # grid x max_period^2 per s (--max-period 20: 142 s, ~1.7e4)


def available_memory() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` in bytes (None where unknown)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def usable_cpus() -> int:
    """CPUs this process may run on (``diffusion.default_workers``: the affinity mask)."""
    from diffusion import default_workers

    return default_workers()


def format_bytes(n: float) -> str:
    for unit, f in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= f:
            return f"{n / f:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def format_seconds(s: float) -> str:
    if s >= 2 * 365.25 * 86400:
        return f"{s / (365.25 * 86400):.3g} years"
    if s >= 2 * 86400:
        return f"{s / 86400:.3g} days"
    if s >= 2 * 3600:
        return f"{s / 3600:.3g} hours"
    return f"{s / 60:.3g} minutes"


def check_memory(estimate: float, what: str, hint: str, *, available: int | None = None) -> None:
    """Refuse (ValueError, one line) if ``estimate`` bytes exceed the available memory.

    ``what`` names the run (``"--tracers 1000 --iterations 500"``) and
    ``hint`` what to reduce.  ``available`` defaults to :func:`available_memory`.

    >>> check_memory(1e15, "--seeds 10^9", "reduce --seeds", available=8 * 10 ** 9)
    Traceback (most recent call last):
    ...
    ValueError: not enough memory: --seeds 10^9 needs about 1e+03 TB, 8 GB available (MemAvailable); reduce --seeds
    >>> check_memory(1e6, "a small run", "", available=8 * 10 ** 9)
    """
    avail = available_memory() if available is None else available
    if avail is not None and estimate > avail:
        raise ValueError(f"not enough memory: {what} needs about {format_bytes(estimate)}, "
                         f"{format_bytes(avail)} available (MemAvailable); {hint}")


def check_time(seconds: float, what: str, yes: bool) -> None:
    """Refuse (ValueError, one line) a run estimated over :data:`ABSURD_SECONDS`, unless ``yes``.

    >>> check_time(1e9, "--iterations 10^12", False)
    Traceback (most recent call last):
    ...
    ValueError: --iterations 10^12 would take at least 31.7 years on this machine (estimated); pass --yes to run it anyway
    >>> check_time(1e9, "--iterations 10^12", True)
    """
    if seconds > ABSURD_SECONDS and not yes:
        raise ValueError(f"{what} would take at least {format_seconds(seconds)} on this machine (estimated); "
                         "pass --yes to run it anyway")
