"""Atomic file writing (private)."""

from __future__ import annotations

import os
import tempfile


def atomic_write(path, write, *, suffix=""):
    """Call ``write(tmp_path)`` then move the temporary file onto ``path``.

    The temporary file lives in the destination directory, so the final
    ``os.replace`` is atomic; on any error the temporary file is removed and
    ``path`` is left untouched.
    """
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise OSError(f"directory {d!r} does not exist (writing {path!r})")
    fd, tmp = tempfile.mkstemp(dir=d, prefix="." + os.path.basename(path) + ".", suffix=".tmp" + suffix)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600 files
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path
