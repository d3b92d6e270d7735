"""Result files: atomic writes, strict JSON, figures, output-path checks.

One copy of these helpers serves every package of the project (``pwi_geom``
is the lowest layer, so ``flowing_layer``, ``diffusion`` and the ``tumbler``
application import them from here).

* Every file is written to a temporary file in the destination folder and
  moved onto its name with ``os.replace``: a failed or interrupted write
  (an exception, Ctrl-C, SIGTERM turned into an exception) leaves the old
  file, or no file, never a partial one.  The file gets the usual mode
  (``0666`` less the umask), not ``mkstemp``'s ``0600``.
* JSON is strict (RFC 8259: no ``NaN`` or ``Infinity`` tokens).  The one rule
  for non-finite numbers: **a non-finite float is written as ``null``**; the
  field's documentation says what ``null`` means there (not defined, e.g.
  the radius of a hyperbolic orbit; or unbounded, e.g. a residence time with
  no exit seen).  numpy scalars and arrays become numbers and lists.
* :func:`check_output_path` and :func:`check_output_paths` run *before* a
  computation: the folder exists and is writable, the suffix is a format
  that will be written, the path is not empty, not a folder, and no two
  outputs of one command are the same file.  Errors name the option.

Examples
--------
>>> import json, math, os, tempfile
>>> import numpy as np
>>> dumps_json({"a": math.nan, "b": [1.5, math.inf], "c": np.int64(3)})
'{"a": null, "b": [1.5, null], "c": 3}'
>>> d = tempfile.mkdtemp()
>>> p = write_json(os.path.join(d, "r.json"), {"x": np.float64(2.0)})
>>> json.load(open(p))
{'x': 2.0}
>>> check_output_path("", "--plot")
Traceback (most recent call last):
...
ValueError: --plot: empty path
>>> check_output_path(os.path.join(d, "r.nope"), "--plot", suffixes=FIGURE_SUFFIXES)
Traceback (most recent call last):
...
ValueError: --plot ...r.nope: unknown format '.nope'; accepted: .png, .pdf, .svg, .jpg, .jpeg, .gif
>>> a = os.path.join(d, "same.png")
>>> check_output_paths({"--plot": a, "--npz": a})
Traceback (most recent call last):
...
ValueError: --plot and --npz name the same file ...same.png
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Mapping

import numpy as np

__all__ = ["atomic_write", "atomic_write_bytes", "atomic_write_text", "json_value", "dumps_json",
           "write_json", "save_figure", "check_output_path", "check_output_paths", "FIGURE_SUFFIXES"]

#: Figure formats the project writes (``--plot`` and friends).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".gif")


def _umask() -> int:
    m = os.umask(0o22)
    os.umask(m)
    return m


def atomic_write(path, write: Callable[[str], object], *, suffix: str | None = None) -> str:
    """Call ``write(tmp_path)``, then move the temporary file onto ``path``.

    The temporary file lives in the destination folder (so the final
    ``os.replace`` is atomic) and keeps the destination's suffix unless
    ``suffix`` is given (writers such as ``savefig`` read the format from
    it).  On any error, including ``KeyboardInterrupt``, it is removed and
    ``path`` is left untouched; an ``OSError`` about the temporary file (a
    full disk, a folder made read-only meanwhile) is raised again naming
    ``path``: ``[Errno 28] cannot write out/fig.png: No space left on device``,
    the error's ``strerror`` being that text.  Returns ``path``.
    """
    path = os.fspath(path)
    if not path:
        raise ValueError("empty output path")
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise OSError(f"directory {d!r} does not exist (writing {path!r})")
    if suffix is None:
        suffix = os.path.splitext(path)[1]
    fd, tmp = tempfile.mkstemp(dir=d, prefix="." + os.path.basename(path) + ".", suffix=".tmp" + suffix)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600 files
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):  # the writer may have removed it
            os.unlink(tmp)
        if isinstance(exc, OSError) and tmp in (exc.filename, exc.filename2):
            raise OSError(exc.errno, f"cannot write {path}: {exc.strerror or type(exc).__name__}") from exc
        raise
    return path


def atomic_write_bytes(path, data: bytes, *, fsync: bool = False) -> str:
    """Write ``data`` to ``path`` atomically (``fsync`` first if asked, for checkpoints)."""

    def write(tmp):
        with open(tmp, "wb") as f:
            f.write(data)
            if fsync:
                f.flush()
                os.fsync(f.fileno())

    return atomic_write(path, write)


def atomic_write_text(path, text: str) -> str:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def json_value(x):
    """``x`` as strict-JSON data: non-finite floats become ``None`` (``null``),
    numpy scalars and arrays numbers and lists, tuples lists, keys strings.

    >>> json_value({1: (np.float32(0.5), float("nan"), np.arange(2))})
    {'1': [0.5, None, [0, 1]]}
    """
    if isinstance(x, Mapping):
        return {str(k): json_value(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_value(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_value(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def dumps_json(obj, **kw) -> str:
    """``json.dumps`` of :func:`json_value` ``(obj)`` with ``allow_nan=False``."""
    return json.dumps(json_value(obj), allow_nan=False, **kw)


def write_json(path, obj, *, indent: int | None = 2) -> str:
    """Write ``obj`` as strict JSON to ``path`` atomically; returns ``path``."""
    return atomic_write_text(path, dumps_json(obj, indent=indent) + "\n")


def save_figure(fig, path, *, dpi: float | None = 150, close: bool = False, **kw) -> str:
    """``fig.savefig`` through a temporary file (atomic); the format is the
    suffix of ``path`` (``.png`` when it has none).  ``close=True`` closes the
    figure afterwards.  Keyword arguments go to ``savefig``."""
    ext = os.path.splitext(os.fspath(path))[1]
    fmt = ext[1:].lower() if ext else "png"
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt, **kw), suffix=ext)
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)


def check_output_path(path, option: str = "output file", *, suffixes=None, directory: bool = False):
    """Check, before computing, that ``path`` can be written; returns it.

    ``None`` (the output was not asked for) passes.  Raises ``ValueError``
    naming ``option`` for an empty path, a missing or unwritable folder, a
    folder where a file is expected (or a file where a folder is, with
    ``directory=True``), or a suffix outside ``suffixes`` (case-insensitive).
    A folder asked for with ``directory=True`` may not exist yet if its
    parent is writable.
    """
    if path is None:
        return None
    p = os.fspath(path)
    if not p.strip():
        raise ValueError(f"{option}: empty path")
    full = os.path.abspath(p)
    if suffixes is not None:
        ext = os.path.splitext(p.rstrip(os.sep))[1].lower()
        if ext not in tuple(x.lower() for x in suffixes):
            raise ValueError(f"{option} {p}: unknown format {ext or '(none)'!r}; accepted: {', '.join(suffixes)}")
    if directory:
        if os.path.exists(full) and not os.path.isdir(full):
            raise ValueError(f"{option} {p}: exists and is not a folder")
        target = full if os.path.isdir(full) else os.path.dirname(full)
        if not os.path.isdir(target):
            raise ValueError(f"{option} {p}: folder {target} does not exist")
        if not os.access(target, os.W_OK | os.X_OK):
            raise ValueError(f"{option} {p}: folder {target} is not writable")
        _probe_write(target, option, p)
        return path
    if os.path.isdir(full):
        raise ValueError(f"{option} {p}: is a folder, expected a file name")
    d = os.path.dirname(full)
    if not os.path.isdir(d):
        raise ValueError(f"{option} {p}: folder {d} does not exist")
    if not os.access(d, os.W_OK | os.X_OK):
        raise ValueError(f"{option} {p}: folder {d} is not writable")
    if os.path.exists(full) and not os.access(full, os.W_OK):
        raise ValueError(f"{option} {p}: file exists and is not writable")
    _probe_write(d, option, p)
    return path


def _probe_write(folder: str, option: str, shown: str) -> None:
    """Create and remove a file in ``folder``: ``os.access`` says yes to root
    for folders where nothing can be created (``/proc``, read-only mounts)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".tumbler-probe-")
    except OSError as e:
        raise ValueError(f"{option} {shown}: cannot create a file in folder {folder} ({e.strerror})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


def check_output_paths(paths: Mapping[str, object], suffixes: Mapping[str, tuple] | None = None) -> None:
    """:func:`check_output_path` for each ``{option: path}`` (``None`` skipped),
    ``suffixes[option]`` giving each option's formats; then refuse two options
    naming the same file."""
    seen: dict[str, str] = {}
    for opt, path in paths.items():
        if path is None:
            continue
        check_output_path(path, opt, suffixes=(suffixes or {}).get(opt))
        key = os.path.realpath(os.path.abspath(os.fspath(path)))
        if key in seen:
            raise ValueError(f"{seen[key]} and {opt} name the same file {os.fspath(path)}")
        seen[key] = opt
