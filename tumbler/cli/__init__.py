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
import sys

__all__ = ["main", "build_parser"]

_PACKAGES = ("tumbler.cli.pwi", "tumbler.cli.flowing_layer", "tumbler.cli.diffusion", "tumbler.cli.reproduce",
             "tumbler.cli.atlas")


class UserError(Exception):
    """An error caused by the input, reported as one line without traceback."""


class _Terminated(BaseException):
    """SIGTERM (a scheduler or ``timeout`` stopping the job), raised so that every
    atomic writer removes its temporary file, as for Ctrl-C."""


def _on_sigterm(signum, frame):
    raise _Terminated()


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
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


def main(argv=None) -> int:
    import signal
    import threading

    parser = build_parser()
    args = parser.parse_args(argv)
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        rc = args.func(args)
    except KeyboardInterrupt:
        print("tumbler: interrupted (no partial result file was left)", file=sys.stderr)
        return 130
    except _Terminated:
        print("tumbler: terminated (no partial result file was left)", file=sys.stderr)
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
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"tumbler {args.command}: error: {msg}", file=sys.stderr)
        return 2
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    return int(rc or 0)


