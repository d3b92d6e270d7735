"""The atlas's zarr store: one writer at a time, a format version, flags that
are true at every moment, damaged blocks found and computed again.

Layout (format :data:`STORE_FORMAT`)
------------------------------------
The variables of :mod:`tumbler.atlas.atlas` chunked by blocks of whole
``theta_z`` rows, and two flags per block:

* ``block_computed``: 1 once the protocols of the block that are computed
  directly are stored (its values filled from a conjugate protocol may still
  be missing: their conjugate may lie in a block not yet computed);
* ``block_done``: 1 once every value of the block is stored, the filled ones
  included.

A block's values are written before its flags, so a reader that trusts the
flags never reads a missing value, whenever it opens the store.  The
attribute ``atlas_format`` holds the format; a store of another format is
refused in one line (format 1, before ``block_computed``, had ``block_done``
set for blocks whose filled values could still be missing).

One writer at a time
--------------------
A run holds an exclusive ``flock`` on ``STORE.lock`` (a file beside the
store, holding the writer's pid, host and start time) while it creates or
writes the store; a second run into the same store is refused at once in one
line naming the writer.  The kernel releases the lock when the process
ends, however it ends (``kill -9`` included), so a lock left by a killed run
is stale by construction: the next run simply acquires it (the file's text
is only informative).  Readers take no lock.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import os
import shutil
import socket
import warnings

import numpy as np

__all__ = ["STORE_FORMAT", "STORE_SUFFIX", "StoreLock", "AtlasStoreWarning", "open_store", "write_blocks"]

#: the layout this version writes and reads (the attribute ``atlas_format``)
STORE_FORMAT = 2
STORE_SUFFIX = ".zarr"

FLAGS = {
    "block_computed": "1 when the protocols of the block computed directly are stored (values filled "
                      "from a conjugate protocol may still be missing: see block_done)",
    "block_done": "1 when every value of the block of theta_z rows is stored (computed, or filled from "
                  "a stored conjugate protocol)",
}


class AtlasStoreWarning(UserWarning):
    """Something about a store that the run mended (a damaged block computed again)."""


class StoreLock:
    """An exclusive lock on ``STORE.lock`` for the writer of a store (see the module docstring).

    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> with StoreLock(os.path.join(d, "a.zarr")):
    ...     StoreLock(os.path.join(d, "a.zarr")).acquire()
    Traceback (most recent call last):
    ...
    ValueError: store ...a.zarr is being written by another run (pid ...); wait for it to end (a rerun then continues the store) or use another store
    >>> with StoreLock(os.path.join(d, "a.zarr")):   # released: free again
    ...     pass
    """

    def __init__(self, store: str):
        self.store = os.fspath(store)
        self.path = self.store.rstrip(os.sep) + ".lock"
        self.fd = None

    def acquire(self) -> "StoreLock":
        import fcntl

        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                try:
                    holder = os.read(fd, 200).decode("utf-8", "replace").strip() or "unknown"
                finally:
                    os.close(fd)
                raise ValueError(f"store {self.store} is being written by another run ({holder}); wait for it "
                                 "to end (a rerun then continues the store) or use another store") from None
            # the previous holder may have removed the file between our open and flock
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            os.ftruncate(fd, 0)
            now = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
            os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}, since {now}".encode())
            self.fd = fd
            return self

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(FileNotFoundError):  # while holding it: a waiting opener sees another inode
            os.unlink(self.path)
        os.close(self.fd)
        self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False


def _short(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {text[:100]}" if text else type(exc).__name__


#: values per zarr chunk (at least): a chunk holds whole blocks, enough of them
#: that a big grid has few chunks (zarr's cost is per chunk)
CHUNK_VALUES = 2 ** 16


def chunk_rows(ds, rows: int) -> int:
    """``theta_z`` rows per zarr chunk: a whole number of blocks of ``rows``
    rows holding at least :data:`CHUNK_VALUES` values (or the whole grid)."""
    per_row = max(1, ds.sizes["theta_x"] * ds.sizes["axis_angle"])
    blocks = max(1, -(-CHUNK_VALUES // (rows * per_row)))
    return min(ds.sizes["theta_z"], rows * blocks)


def _encoding(ds, rows, missing):
    """Chunks of whole blocks; the zarr fill value of each variable is its
    missing value, so that the chunks of a new store are not written at all
    (zarr skips chunks equal to the fill value) and a lost chunk reads as missing."""
    enc = {}
    for name, var in ds.data_vars.items():
        if "block" in var.dims:
            enc[name] = {"chunks": (1,)}
        else:
            enc[name] = {"chunks": tuple(chunk_rows(ds, rows) if d == "theta_z" else ds.sizes[d]
                                         for d in var.dims)}
            if name in missing and not (isinstance(missing[name], float) and np.isnan(missing[name])):
                enc[name]["fill_value"] = missing[name]
    return enc


def _create(path, template, rows, missing):
    tmp = f"{path}.tmp-{os.getpid()}"
    if os.path.exists(tmp):
        shutil.rmtree(tmp)
    try:
        template.to_zarr(tmp, mode="w", encoding=_encoding(template, rows, missing), consolidated=False)
        if os.path.isdir(path):  # an empty folder made by the user (checked by the caller)
            os.rmdir(path)
        os.replace(tmp, path)  # the store appears complete or not at all
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return template.copy(deep=True)


#: the completeness checks of :func:`open_store` by default: (variable, its group's flag)
CHECKS = (("n_cells", "computed"), ("phi", "phi_computed"))


def open_store(path: str, template, rows: int, missing: dict, checks=CHECKS):
    """Open the store ``path`` for writing (the caller holds its
    :class:`StoreLock`) or create it from ``template``; returns the dataset in
    memory, with the flags of damaged or incomplete blocks cleared (each
    damaged block named in an :class:`AtlasStoreWarning`).  ``missing``:
    the missing value of each variable; ``checks``: pairs ``(variable,
    flag)``, a block being complete when each variable the store holds is
    present (not missing) wherever its flag is true (or everywhere, once
    filled)."""
    import xarray as xr

    if os.path.isdir(path) and not os.listdir(path):
        return _create(path, template, rows, missing)
    if not os.path.exists(path):
        return _create(path, template, rows, missing)
    try:
        old = xr.open_zarr(path, consolidated=False)
    except Exception as exc:  # noqa: BLE001 - any unreadable store is refused the same way
        raise ValueError(f"store {path}: cannot be opened as a zarr store ({_short(exc)}); it is not an atlas "
                         "store or its metadata is damaged: remove it or use another store") from None
    have = old.attrs.get("atlas_parameters")
    if have is None:
        raise ValueError(f"store {path}: exists and is not an atlas store; use another store")
    fmt = old.attrs.get("atlas_format", 1)
    if fmt != STORE_FORMAT:
        raise ValueError(f"store {path} has atlas store format {fmt}, this tumbler writes format {STORE_FORMAT}; "
                         "remove it (or use another store) and rerun to recompute it")
    want = template.attrs["atlas_parameters"]
    if have != want:
        a, b = json.loads(have), json.loads(want)
        diff = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
        raise ValueError(f"store {path} was made with other parameters ({', '.join(diff)} "
                         f"differ{'s' if len(diff) == 1 else ''}); use another store or remove it")
    return _load_checked(path, old, template, rows, missing, checks)


def _load_checked(path, old, template, rows, missing, checks):
    """Load a store block by block: a block that cannot be read, or whose
    flags claim values that are missing, has its flags cleared and its values
    reset to the template's (the run computes it again)."""
    ds = template.copy(deep=True)
    n_tz = ds.sizes["theta_z"]
    flags = {}
    for name in FLAGS:
        try:
            flags[name] = np.asarray(old[name].values, dtype="i1").copy()
        except Exception as exc:  # noqa: BLE001 - a damaged flag: every block is checked below
            warnings.warn(f"store {path}: its {name} flags cannot be read ({_short(exc)}); every block is "
                          "checked again", AtlasStoreWarning, stacklevel=3)
            flags[name] = np.zeros(ds.sizes["block"], dtype="i1")
    row_vars = [n for n in ds.data_vars if "theta_z" in ds[n].dims]
    damaged = []
    for b in range(ds.sizes["block"]):
        if not flags["block_computed"][b]:
            continue
        r0, r1 = b * rows, min(n_tz, (b + 1) * rows)
        try:
            part = old[row_vars].isel(theta_z=slice(r0, r1)).load()
        except Exception as exc:  # noqa: BLE001 - a damaged chunk (truncated, corrupt)
            warnings.warn(f"store {path}: block {b} (theta_z {float(ds.theta_z[r0]):g} to "
                          f"{float(ds.theta_z[r1 - 1]):g}) cannot be read ({_short(exc)}); it is computed again",
                          AtlasStoreWarning, stacklevel=3)
            flags["block_computed"][b] = flags["block_done"][b] = 0
            damaged.append(b)
            continue
        for n in row_vars:
            ds[n].values[r0:r1] = part[n].values
        if not _complete(ds, r0, r1, True, missing, checks):
            warnings.warn(f"store {path}: block {b} (theta_z {float(ds.theta_z[r0]):g} to "
                          f"{float(ds.theta_z[r1 - 1]):g}) is marked computed but values are missing; "
                          "it is computed again", AtlasStoreWarning, stacklevel=3)
            for n in row_vars:
                ds[n].values[r0:r1] = template[n].values[r0:r1]
            flags["block_computed"][b] = flags["block_done"][b] = 0
        elif flags["block_done"][b] and not _complete(ds, r0, r1, False, missing, checks):
            flags["block_done"][b] = 0  # filled again
    for name, v in flags.items():
        ds[name].values[:] = v
    if damaged:  # overwrite the damaged chunks whole (a partial write would read them first)
        per = chunk_rows(ds, rows)
        chunks = sorted({b * rows // per for b in damaged})
        blocks = [b for b in range(ds.sizes["block"]) if any(b * rows // per == c for c in chunks)]
        write_blocks(path, ds, blocks, rows)
    return ds


def _complete(ds, r0, r1, computed_only: bool, missing: dict, checks) -> bool:
    """Whether the values of ``checks`` (the cells' and Phi's, and so on) are
    present in rows ``r0:r1``: at the points their flag marks, or everywhere."""
    for name, flag in checks:
        if name not in ds:
            continue
        v = ds[name].values[r0:r1]
        miss = missing.get(name)
        ok = ~np.isnan(v) if isinstance(miss, float) and np.isnan(miss) else v != miss
        where = ds[flag].values[r0:r1] if computed_only else np.ones_like(ok)
        if not np.all(ok[where]):
            return False
    return True


def write_blocks(path, ds, blocks, rows: int) -> None:
    """Write the rows of ``blocks`` (each contiguous run of blocks as one
    region), then their flags: a reader never sees a flag ahead of its values."""
    n_tz = ds.sizes["theta_z"]
    other = [n for n in ds.variables if "theta_z" not in ds[n].dims]
    blocks = sorted(set(int(b) for b in blocks))
    runs = []
    for b in blocks:
        if runs and runs[-1][1] == b:
            runs[-1][1] = b + 1
        else:
            runs.append([b, b + 1])
    for b0, b1 in runs:
        r0, r1 = b0 * rows, min(n_tz, b1 * rows)
        # a chunk holds several blocks: one writer at a time (StoreLock) makes the partial writes safe
        ds.isel(theta_z=slice(r0, r1)).drop_vars(other).to_zarr(
            path, region={"theta_z": slice(r0, r1)}, mode="r+", consolidated=False, safe_chunks=False)
        ds[list(FLAGS)].isel(block=slice(b0, b1)).to_zarr(path, region={"block": slice(b0, b1)}, mode="r+",
                                                          consolidated=False)
