"""The ``tumbler`` command line: one entry point, a subcommand per job.

Each package registers its subcommands through a private ``_cli`` module
exposing ``register(subparsers)``; heavy imports happen only when a
subcommand runs, so ``tumbler --help`` is fast.  User errors (bad angles,
files, ranges) print one readable line and exit with status 2; Ctrl-C exits
with status 130 and SIGTERM with 143, and neither leaves a partial result file.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

__all__ = ["main", "build_parser"]

_PACKAGES = ("tumbler.cli.pwi", "tumbler.cli.flowing_layer", "tumbler.cli.diffusion", "tumbler.cli.reproduce",
             "tumbler.cli.atlas", "tumbler.cli.explore", "tumbler.cli.periodic")


class UserError(Exception):
    """An error caused by the input, reported as one line without traceback."""


class _UsageError(Exception):
    """An argparse error (unknown option, missing or malformed argument)."""

    def __init__(self, prog: str, message: str):
        super().__init__(message)
        self.prog = prog


# Negative numbers are arguments, not options: "-57", "-1e300", "-115/2", "-inf",
# "-acos(1/3)" (argparse alone reads only "-57" and "-5.7" so).  No tumbler option
# has a single dash followed by a digit, "." or "inf"/"nan"/"acos(".  argparse has
# no public way to say so (a value cannot be pasted to a positional argument as
# "--opt=-115/2" can to an option), so this is the one place that sets its private
# ``_negative_number_matcher``; tests/test_cli_uniform.py fails if argparse stops
# reading it.
_NEGATIVE_NUMBER = re.compile(r"^-(\d|\.\d|inf|nan|acos\(|asin\(|atan\()", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and negative numbers read as values."""

    #: called before the help is formatted: a subcommand fills in values it reads
    #: from the library (its defaults and ranges) only when they are shown
    help_hook = None

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def format_help(self):
        if self.help_hook is not None:
            self.help_hook()
        return super().format_help()

    def error(self, message):
        raise _UsageError(self.prog, message)


class _Terminated(BaseException):
    """SIGTERM (a scheduler or ``timeout`` stopping the job), raised so that every
    atomic writer removes its temporary file, as for Ctrl-C."""


def _on_sigterm(signum, frame):
    raise _Terminated()


def _error_text(exc) -> str:
    """One line for an error (an OSError that names no file, such as the failed
    writes of :func:`pwi_geom.atomic_write`, by its text alone)."""
    if isinstance(exc, OSError) and exc.strerror and exc.filename is None:
        return exc.strerror.strip().splitlines()[0]
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = _Parser(
        prog="tumbler",
        description="Mixing in a half-filled spherical tumbler rotated about two axes: "
                    "exact piecewise-isometry cells, flowing-layer model, collisional diffusion.",
    )
    parser.add_argument("--version", action="version", version=f"tumbler {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for modname in _PACKAGES:
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:  # a package not built yet
            if exc.name != modname:
                raise
            continue
        mod.register(sub)
    return parser


def _left(args) -> str:
    """What an interrupted run left: a resumable store keeps its finished blocks."""
    if getattr(args, "command", None) == "atlas" and getattr(args, "out", None):
        import os

        if os.path.isdir(args.out) and os.listdir(args.out):
            return f"the store {args.out} keeps the finished blocks; rerun the same command to continue"
        return f"no store was written to {args.out} yet"
    if getattr(args, "checkpoint", None):
        return f"no partial result file was left; rerun the same command to resume from {args.checkpoint}"
    return "no partial result file was left"


def main(argv=None) -> int:
    import signal
    import threading

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"{exc.prog}: error: {exc} (see {exc.prog} --help)", file=sys.stderr)
        return 2
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        rc = args.func(args)
    except KeyboardInterrupt:
        print(f"tumbler: interrupted ({_left(args)})", file=sys.stderr)
        return 130
    except _Terminated:
        print(f"tumbler: terminated ({_left(args)})", file=sys.stderr)
        return 143
    except BrokenPipeError:  # output piped into e.g. `head`
        import os
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except MemoryError:
        print(f"tumbler {args.command}: error: not enough memory for these sizes; "
              "reduce the tracers, iterations or grid", file=sys.stderr)
        return 2
    except (UserError, ValueError, TypeError, OSError) as exc:
        msg = _error_text(exc)
        print(f"tumbler {args.command}: error: {msg}", file=sys.stderr)
        return 2
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    return int(rc or 0)


