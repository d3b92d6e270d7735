"""Checkpoints: a directory of finished chunks, resumable, written atomically.

A run is split into chunks of tracers, each run as a chain of blocks of
iterations; after every block the chunk's whole state (positions, random
stream counters, bookkeeping) is saved as ``chunk-<start>-<stop>.npz``
(temporary file then ``os.replace``), next to ``manifest.json`` describing
the run.  Re-running with the same directory loads every chunk's latest
state and continues from there, so an interruption (Ctrl-C, a killed
worker) loses at most the blocks in flight (one per worker), and the result
is identical to an uninterrupted run (each tracer's numbers depend only on
the seed, its index and its counter).  A directory written for different
parameters is refused; one whose manifest names a parameter by its old name
(``old_keys``) is read under the new name, so a checkpoint written before a
rename resumes.

Examples
--------
>>> import tempfile, numpy as np
>>> from diffusion import Checkpoint
>>> d = tempfile.mkdtemp()
>>> ck = Checkpoint(d, {"seed": 1})
>>> ck.save(0, 10, {"x": np.arange(3)})
>>> ck.load(0, 10)["x"].tolist()
[0, 1, 2]
>>> Checkpoint(d, {"seed": 2})
Traceback (most recent call last):
...
ValueError: checkpoint directory ... was written for different parameters (seed: 1 != 2); use another directory or delete it
"""

from __future__ import annotations

import json
import os
import zipfile

import numpy as np
from pwi_geom import atomic_write_bytes, atomic_write_text, dumps_json, json_value

__all__ = ["Checkpoint"]


def _canon(x):
    """``x`` as parsed back from strict JSON (non-finite floats: ``null``)."""
    return json.loads(dumps_json(json_value(x), sort_keys=True))


class Checkpoint:
    """A checkpoint directory for one run.

    Parameters
    ----------
    directory : str or path
        Created if missing.
    manifest : dict
        JSON-able description of the run; must equal the stored one.
    old_keys : dict, optional
        ``{old: new}``: keys of the manifest renamed since a checkpoint may
        have been written; a stored manifest with an old key (and not the new
        one) is compared under the new key and, when it matches, rewritten
        with the new keys.
    compare_as : callable, optional
        Maps a manifest (a dict as read from JSON) to the form in which the
        stored and the new manifests are compared, for values equal by
        meaning although written differently (:func:`diffusion.run_study`
        compares the protocol by exact value: a run of ``acos(1/2)`` resumes
        as the run of ``60``).  Default: the manifest itself.
    """

    def __init__(self, directory, manifest: dict, *, old_keys: dict | None = None, compare_as=None):
        self.directory = os.fspath(directory)
        if os.path.exists(self.directory) and not os.path.isdir(self.directory):
            raise ValueError(f"checkpoint path {self.directory!r} exists and is not a directory")
        os.makedirs(self.directory, exist_ok=True)
        self.manifest = _canon(manifest)
        mpath = os.path.join(self.directory, "manifest.json")
        if os.path.exists(mpath):
            try:
                with open(mpath, encoding="utf-8") as f:
                    old = json.load(f)
            except (OSError, json.JSONDecodeError) as exc:
                raise ValueError(f"checkpoint manifest {mpath!r} is unreadable: {exc}") from exc
            renamed = False
            if isinstance(old, dict):
                for k_old, k_new in (old_keys or {}).items():
                    if k_old in old and k_new not in old:
                        old[k_new] = old.pop(k_old)
                        renamed = True
            a, b = old, self.manifest
            if compare_as is not None and isinstance(old, dict):
                a, b = compare_as(old), compare_as(self.manifest)
            if renamed and a == b:  # written before the rename: the same run, in the new names
                atomic_write_text(mpath, dumps_json(self.manifest, sort_keys=True, indent=1))
            elif a != b:
                a = a if isinstance(a, dict) else {}
                derived = ("chunk_size", "iter_block", "positions_sum")  # follow from the others
                diff = sorted((k for k in set(a) | set(b) if a.get(k) != b.get(k)),
                              key=lambda k: (k in derived, k))
                k = diff[0] if diff else "?"
                raise ValueError(f"checkpoint directory {self.directory!r} was written for different "
                                 f"parameters ({k}: {a.get(k)} != {b.get(k)}); use another "
                                 "directory or delete it")
        else:
            atomic_write_text(mpath, dumps_json(self.manifest, sort_keys=True, indent=1))

    @staticmethod
    def stored_manifest(directory):
        """The manifest of an existing checkpoint directory, or None."""
        mpath = os.path.join(os.fspath(directory), "manifest.json")
        try:
            with open(mpath, encoding="utf-8") as f:
                m = json.load(f)
        except (OSError, ValueError):
            return None
        return m if isinstance(m, dict) else None

    def _path(self, start, stop):
        return os.path.join(self.directory, f"chunk-{start:010d}-{stop:010d}.npz")

    def has(self, start: int, stop: int) -> bool:
        return os.path.exists(self._path(start, stop))

    def save(self, start: int, stop: int, arrays: dict) -> None:
        import io

        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write_bytes(self._path(start, stop), buf.getvalue(), fsync=True)

    def load(self, start: int, stop: int) -> dict:
        path = self._path(start, stop)
        try:
            with np.load(path, allow_pickle=False) as z:
                return {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
            raise ValueError(f"checkpoint chunk {path!r} is unreadable ({type(exc).__name__}: {exc}); "
                             "delete it to recompute") from exc

    def done(self) -> list[tuple[int, int]]:
        out = []
        for name in os.listdir(self.directory):
            if name.startswith("chunk-") and name.endswith(".npz"):
                a, b = name[6:-4].split("-")
                out.append((int(a), int(b)))
        return sorted(out)
