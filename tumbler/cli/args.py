"""Argument helpers shared by every ``tumbler`` subcommand.

One parser for each kind of argument, so that every subcommand reads it the
same way and reports a bad value in one line naming the option and its range
(numbers are parsed here, never with argparse ``type=``, which would print the
whole usage message):

* the protocol: ``THETA_Z THETA_X [--axis-angle G] [--sense paper|right]``,
  angles exact (``57``, ``57.5``, ``115/2``, negative numbers too), reduced
  modulo 180 degrees with a note on stderr when that changes an angle;
* the model: ``--eps E`` and ``--interface``;
* ``--radius R``: the radius of the sphere the tracers live on, the
  library's ``radius`` (``--shell`` is a deprecated alias kept for old
  scripts);
* ``--seed S``: an integer ``0 <= S < 2**63``, default 0, in every
  subcommand that draws random numbers (:data:`SEED_RULE`; a subcommand
  with ``--workers`` adds that the numbers do not depend on it);
* ``--progress/--no-progress`` (default: a bar when stderr is a terminal);
* ``--workers N`` (``-j N``): at most the CPUs this process may use, by
  default all of them;
* ``--yes``: run although the time estimate is over a day (the estimate is
  shown and the run refused before anything is computed otherwise);
* ``--json``, ``--plot FILE``, ``--out`` (``-o``): one help phrase each;
* output paths, all checked together before any computation
  (:func:`check_outputs`).

A flag is the library's parameter name with dashes (``--radius``,
``--surface-distance``, ``--phi-surface-distance``); an old spelling stays a
hidden alias that works and says on stderr what to use instead
(:func:`add_deprecated_alias`).

The short options are the same in every subcommand that has the long one:
``-j`` (``--workers``), ``-o`` (``--out``).
"""

from __future__ import annotations

import argparse
import math
import sys

__all__ = ["add_protocol_args", "add_model_args", "add_radius_arg", "add_deprecated_alias", "add_seed_arg", "add_progress_arg",
           "add_workers_arg", "add_yes_arg", "add_json_arg", "add_plot_arg", "add_out_arg", "protocol_from_args",
           "parse_int", "parse_float", "parse_seed", "parse_workers", "progress_from_args", "check_outputs",
           "check_output_path", "SEED_RULE", "WORKERS_RULE", "YES_RULE", "PROGRESS_RULE", "JSON_RULE",
           "SHORT_OPTIONS", "INTERFACES"]

SEED_RULE = "random seed, an integer 0 <= S < 2^63 (default 0)"
#: added to SEED_RULE where the subcommand has --workers
SEED_WORKERS = "the same seed gives the same numbers whatever --workers"
WORKERS_RULE = "at most the CPUs this process may use (default: all of them)"
YES_RULE = "run even when the estimated time is over a day on this machine"
PROGRESS_RULE = "progress bar on stderr (default: when stderr is a terminal)"
JSON_RULE = "print one JSON object"
#: the short spelling of a long option, the same in every subcommand that has the long one
SHORT_OPTIONS = {"--workers": "-j", "--out": "-o", "--figure": "-f"}

#: Layer interface variants of the flowing-layer model (``flowing_layer`` checks them again).
INTERFACES = ("paper", "balanced", "conservative")


def add_protocol_args(p, angle_help: str = "angle of action U in degrees (57, 57.5, 115/2; reduced modulo 180)"
                      ) -> None:
    """``THETA_Z THETA_X [--axis-angle G] [--sense paper|right]``."""
    p.add_argument("theta_z", metavar="THETA_Z", help=angle_help)
    p.add_argument("theta_x", metavar="THETA_X", help="angle of action W in degrees")
    p.add_argument("--axis-angle", default="90", metavar="G",
                   help="angle of the second axis (sin G, 0, cos G) from z, degrees, 0 < G < 180 (default 90)")
    p.add_argument("--sense", choices=("paper", "right"), default="paper",
                   help="rotation senses: 'paper' (U by -THETA_Z about +z, W by +THETA_X about the "
                        "second axis, as Zaman et al. 2018; default) or 'right' (both right-handed)")


def add_model_args(p, eps_help: str = "flowing layer thickness, 0 <= E < 0.5 (0: the piecewise isometry)"
                   ) -> None:
    """``--eps E`` (required) and ``--interface``."""
    p.add_argument("--eps", required=True, metavar="E", help=eps_help)
    p.add_argument("--interface", choices=INTERFACES, default="paper",
                   help="layer interface variant of the flowing-layer model (default: the paper's)")


class _DeprecatedAlias(argparse.Action):
    """A hidden old spelling of an option: works, and says so on stderr."""

    def __init__(self, option_strings, dest, new: str = "", **kw):
        self.new = new
        super().__init__(option_strings, dest, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog}: note: {option_string} is deprecated, use {self.new}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_deprecated_alias(p, old: str, new: str, *, metavar: str | None = None):
    """``old``: a hidden spelling of the option ``new`` (same destination), kept
    for old scripts; it works and prints ``note: OLD is deprecated, use NEW``
    on stderr.  Add it after ``new``."""
    dest = new.lstrip("-").replace("-", "_")
    return p.add_argument(old, dest=dest, metavar=metavar, action=_DeprecatedAlias, new=new,
                          default=argparse.SUPPRESS, help=argparse.SUPPRESS)


def add_radius_arg(p, help: str, default: str = "0.9"):
    """``--radius R``, the library's ``radius``: the sub-shell (sphere) radius in
    units of the tumbler radius; ``--shell`` stays a hidden deprecated alias."""
    a = p.add_argument("--radius", default=default, metavar="R", help=help)
    add_deprecated_alias(p, "--shell", "--radius", metavar="R")
    return a


def add_seed_arg(p, what: str = "", *, workers: bool = False):
    """``--seed S``; ``workers``: the subcommand has ``--workers`` (the help says the
    numbers do not depend on it)."""
    extra = [x for x in (SEED_WORKERS if workers else "", what) if x]
    return p.add_argument("--seed", default="0", metavar="S", help="; ".join([SEED_RULE, *extra]))


def add_progress_arg(p):
    return p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None, help=PROGRESS_RULE)


def add_workers_arg(p, what: str = "local worker processes"):
    """``--workers N`` / ``-j N`` (``p`` may be a mutually exclusive group)."""
    return p.add_argument("--workers", SHORT_OPTIONS["--workers"], default=None, metavar="N",
                          help=f"{what}, {WORKERS_RULE}")


def add_yes_arg(p, also: str = ""):
    """``--yes``; ``also``: what else it allows (``"a grid of more than 10^6 points"``)."""
    return p.add_argument("--yes", action="store_true", help=YES_RULE + (f"; also {also}" if also else ""))


def add_json_arg(p, what: str = ""):
    return p.add_argument("--json", action="store_true", help=JSON_RULE + (f" ({what})" if what else ""))


def add_plot_arg(p, what: str, *, required: bool = False):
    """``--plot FILE``: a figure, its format from the suffix (:data:`pwi_geom.FIGURE_SUFFIXES`)."""
    return p.add_argument("--plot", metavar="FILE", default=None, required=required,
                          help=f"write a figure: {what} (.png, .pdf, .svg, .jpg, .jpeg, .gif)")


def add_out_arg(p, metavar: str, help: str, default=None):
    """``--out`` / ``-o``: where a subcommand writes its results."""
    return p.add_argument("--out", SHORT_OPTIONS["--out"], default=default, metavar=metavar, help=help)


def progress_from_args(args) -> bool:
    """``--progress``/``--no-progress``; by default a bar when stderr is a terminal."""
    v = getattr(args, "progress", None)
    return sys.stderr.isatty() if v is None else bool(v)


def _user_text(s) -> str:
    return str(s).strip()


def protocol_from_args(args):
    """The protocol of ``THETA_Z THETA_X --axis-angle --sense``.

    Angles outside ``[0, 180)`` are reduced modulo 180 degrees (a rotation by
    180 degrees is the identity map) and a note on stderr says to what.  Sets
    ``args.protocol_label``: the protocol with the angles as the user wrote
    them where they were not reduced (``Protocol(57.5, 57)``).
    """
    from pwi_geom import Protocol, format_degrees, parse_degrees

    prog = f"tumbler {getattr(args, 'command', '')}".strip()
    labels = []
    for name in ("theta_z", "theta_x"):
        text = _user_text(getattr(args, name))
        value = parse_degrees(text, name)
        reduced = value - 180 * (value // 180)
        if reduced != value:
            shown = text if len(text) <= 40 else text[:37] + "..."
            print(f"{prog}: note: {name} {shown} reduced modulo 180 to {format_degrees(reduced)}",
                  file=sys.stderr)
            labels.append(format_degrees(reduced))
        else:
            labels.append(text)
    proto = Protocol(args.theta_z, args.theta_x, axis_angle=_user_text(getattr(args, "axis_angle", "90")),
                     sense=getattr(args, "sense", "paper"))
    extra = ""
    if proto.axis_angle != 90:
        extra += f", axis_angle={_user_text(args.axis_angle)}"
    if proto.sense != "paper":
        extra += f", sense={proto.sense!r}"
    args.protocol_label = f"Protocol({labels[0]}, {labels[1]}{extra})"
    return proto


def _number(s):
    """``s`` as an exact Fraction (accepts ``1e6``, ``7``, ``0.5``), or None."""
    from fractions import Fraction  # here, not at import: ``tumbler --help`` stays fast

    if isinstance(s, (int, Fraction)) and not isinstance(s, bool):
        return Fraction(s)
    try:
        return Fraction(str(s).strip())
    except (ValueError, ZeroDivisionError):
        return None


def _fmt_bound(x) -> str:
    if isinstance(x, int) and abs(x) >= 10 ** 5 and x == 10 ** round(math.log10(abs(x))):
        return f"10^{round(math.log10(x))}"
    return str(x)


def parse_int(s, name: str, lo: int, hi: int) -> int:
    """An integer in ``[lo, hi]`` (``1e6`` is read as 1000000)."""
    v = _number(s)
    rng = f"[{_fmt_bound(lo)}, {_fmt_bound(hi)}]"
    if v is None or v.denominator != 1:
        raise ValueError(f"{name} must be an integer in {rng}, got {s!r}")
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be an integer in {rng}, got {s}")
    return int(v)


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


def parse_seed(s, name: str = "--seed") -> int:
    return parse_int(s, name, 0, 2 ** 63 - 1)


def parse_workers(s, name: str = "--workers"):
    """``None`` (all usable CPUs) or an integer in ``[1, usable CPUs]``."""
    if s is None:
        return None
    from .resources import usable_cpus

    n = usable_cpus()
    v = _number(s)
    if v is not None and v.denominator == 1 and v > n:
        raise ValueError(f"{name} {s}: this machine lets this process use {n} CPU"
                         f"{'s' if n != 1 else ''}; use --workers 1 .. {n}")
    return parse_int(s, name, 1, n)


def check_outputs(args=None, *, figures=(), files=None, folders=()) -> None:
    """Check every output path of a command before it computes anything.

    ``figures``: option names (``"--plot"``) whose paths must end in one of
    :data:`pwi_geom.FIGURE_SUFFIXES`; ``files``: ``{option: suffixes}`` for
    other files; ``folders``: options naming a folder (may not exist yet if
    its parent is writable).  Paths are read from ``args`` (``--plot`` from
    ``args.plot``).  Raises ValueError naming the option: empty path, missing
    or unwritable folder, unknown format, two options naming one file.
    """
    from pwi_geom import FIGURE_SUFFIXES, check_output_path, check_output_paths

    def value(opt):
        return getattr(args, opt.lstrip("-").replace("-", "_"), None)

    paths, suffixes = {}, {}
    for opt in figures:
        paths[opt] = value(opt)
        suffixes[opt] = FIGURE_SUFFIXES
    for opt, suf in (files or {}).items():
        paths[opt] = value(opt)
        suffixes[opt] = suf
    check_output_paths(paths, suffixes)
    for opt in folders:
        check_output_path(value(opt), opt, directory=True)


def check_output_path(path, name: str = "output file"):
    """One output path (see :func:`pwi_geom.check_output_path`)."""
    from pwi_geom import check_output_path as check

    return check(path, name)
