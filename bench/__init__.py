"""Benchmarks of the project: ``python -m bench`` (or ``bench/run``) runs them all.

Convention: every benchmark is a script ``bench/bench_<topic>.py`` that runs
on its own (``python bench/bench_<topic>.py``) and prints, among anything
else, one line per measured figure::

    RESULT <name> <value> <unit>

``name`` has no spaces, ``value`` is a number, ``unit`` is free text (may
contain spaces).  A unit of ``ratio`` (or ``x``) marks a ratio (a speed-up,
an error ratio); a unit ending in ``/s`` marks a throughput; anything else
(``s``, ``cells``, ``fraction``) is reported as is.  The runner collects the
lines of every script into one table, with the machine's description.
"""
