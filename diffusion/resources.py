"""Machine resources: usable CPUs, available memory, and the one-line refusals
of runs that would not fit (one copy for the project; the ``tumbler``
application's subcommands and ``reproduce`` use these too).

>>> usable_cpus() >= 1, available_memory() is None or available_memory() > 0
(True, True)
>>> format_bytes(7.5e9), format_seconds(3 * 86400)
('7.5 GB', '3 days')
>>> check_memory(1e15, "--seeds 10^9", "reduce --seeds", available=8 * 10 ** 9)
Traceback (most recent call last):
...
ValueError: not enough memory: --seeds 10^9 needs about 1e+03 TB, 8 GB available (MemAvailable); reduce --seeds
>>> check_time(1e9, "run_study", confirm=False, how="pass confirm=True")
Traceback (most recent call last):
...
ValueError: run_study would take at least 31.7 years on this machine (estimated); pass confirm=True to run it anyway
"""

from __future__ import annotations

import os

__all__ = ["usable_cpus", "available_memory", "format_bytes", "format_seconds", "check_memory", "check_time",
           "MAX_SECONDS"]

#: Runs estimated to take longer than this (one day) are refused unless confirmed.
MAX_SECONDS = 86400.0


def usable_cpus() -> int:
    """Number of CPUs this process may run on (its affinity set)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def proc_fields(name: str, key: str | None = None) -> list[str] | None:
    """The whitespace-separated fields of the Linux file ``/proc/NAME``: of its
    line starting with ``key`` (``"MemAvailable:"``, the key left out) or, for
    a ``stat`` file, after the command name (``/proc/PID/stat``: the state,
    then the parent pid...).  ``None`` where there is no /proc or no such line;
    FileNotFoundError when /proc exists but ``NAME`` does not (a process gone)."""
    if not os.path.isdir("/proc"):  # pragma: no cover - not Linux
        return None
    try:
        with open(f"/proc/{name}", "rb") as f:
            text = f.read().decode("ascii", "replace")
    except FileNotFoundError:
        raise
    except OSError:  # pragma: no cover
        return None
    if key is None:
        return text[text.rindex(")") + 2:].split() if ")" in text else text.split()
    for line in text.splitlines():
        if line.startswith(key):
            return line[len(key):].split()
    return None


def available_memory() -> int | None:
    """Bytes available to a new computation: ``MemAvailable`` of /proc/meminfo,
    else the free pages of ``os.sysconf``; ``None`` where unknown."""
    try:
        fields = proc_fields("meminfo", "MemAvailable:")
        if fields:
            return int(fields[0]) * 1024
    except (OSError, ValueError, IndexError):
        pass  # no /proc/meminfo (not Linux): fall back to the free pages below
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):  # pragma: no cover
        return None


def format_bytes(n: float) -> str:
    """``7.5 GB``, ``300 MB``, ..."""
    for unit, f in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= f:
            return f"{n / f:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def format_seconds(s: float) -> str:
    """A duration in the largest unit that reads well (minutes .. years)."""
    if s >= 2 * 365.25 * 86400:
        return f"{s / (365.25 * 86400):.3g} years"
    if s >= 2 * 86400:
        return f"{s / 86400:.3g} days"
    if s >= 2 * 3600:
        return f"{s / 3600:.3g} hours"
    return f"{s / 60:.3g} minutes"


def check_memory(estimate: float, what: str, hint: str, *, available: int | None = None) -> None:
    """Refuse (``ValueError``, one line) if ``estimate`` bytes exceed the available
    memory; ``what`` names the run and ``hint`` says what to reduce."""
    avail = available_memory() if available is None else available
    if avail is not None and estimate > avail:
        raise ValueError(f"not enough memory: {what} needs about {format_bytes(estimate)}, "
                         f"{format_bytes(avail)} available (MemAvailable); {hint}")


def check_time(seconds: float, what: str, *, confirm: bool, how: str = "pass confirm=True") -> None:
    """Refuse (``ValueError``, one line) a run estimated over :data:`MAX_SECONDS`
    unless ``confirm``; ``how`` says how to confirm (``"pass --yes"`` on the
    command line, ``"pass confirm=True"`` from Python)."""
    if seconds > MAX_SECONDS and not confirm:
        raise ValueError(f"{what} would take at least {format_seconds(seconds)} on this machine (estimated); "
                         f"{how} to run it anyway")
