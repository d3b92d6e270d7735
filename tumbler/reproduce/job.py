"""The ``tumbler reproduce`` job: check, compute every panel asked for, write the summary."""

from __future__ import annotations

import sys
import time
import traceback
from pathlib import Path

from pwi_geom.io import atomic_write_text, check_output_path, dumps_json

from .common import Context
from .memory import check_memory
from .registry import PANELS, resolve_names
from .settings import Settings
from .summary import machine, summary_md

__all__ = ["reproduce"]


def reproduce(names=None, out_dir="paper-figures", quick=False, progress=True,
              settings: Settings | None = None) -> dict:
    """Regenerate the requested panels into ``out_dir``; write ``summary.md``
    and ``summary.json`` there; return the summary as a dict.

    Before computing anything the names, the output folder (writable, or
    creatable in a writable folder) and the estimated peak memory
    (:func:`tumbler.reproduce.memory.check_memory`) are checked; each raises
    ``ValueError`` with one line.  A panel that fails while computing is
    reported as ``failed: ...`` in the summary and does not stop the others.
    ``summary.json`` is strict JSON: a non-finite number is written as ``null``.

    Parameters
    ----------
    names : list of str, optional
        Panels or groups (see :func:`resolve_names`); all by default.
    out_dir : str or Path
        Output directory (created; its parent must exist).
    quick : bool
        Reduced tracer counts (a few minutes in total).
    progress : bool
        Print progress lines to standard error.
    settings : Settings, optional
        Overrides the parameters chosen by ``quick``.
    """
    from tumbler import __version__

    panels = resolve_names(names)
    s = settings if settings is not None else Settings.for_mode(bool(quick))
    if not isinstance(s, Settings):
        raise TypeError(f"settings must be a Settings, got {type(s).__name__}")
    check_output_path(out_dir, "out_dir", directory=True)
    check_memory(s, panels)
    out = Path(out_dir)
    out.mkdir(exist_ok=True)
    t_start = time.perf_counter()

    def say(msg):
        if progress:
            el = time.perf_counter() - t_start
            print(f"[reproduce {el:7.1f}s] {msg}", file=sys.stderr, flush=True)

    ctx = Context(s, say)
    result = {"version": __version__, "settings": s.to_dict(), "machine": machine(),
              "panels": {}, "claims": [], "cells": {}}
    for i, name in enumerate(panels, 1):
        panel = PANELS[name]
        say(f"({i}/{len(panels)}) {name}: {panel.title}")
        t0 = time.perf_counter()
        try:
            r = panel.make(ctx, out)
        except Exception as exc:  # a failed panel must not hide the others
            result["panels"][name] = {"status": f"failed: {type(exc).__name__}: {exc}",
                                      "traceback": traceback.format_exc(), "caption": panel.caption}
            say(f"    FAILED: {type(exc).__name__}: {exc}")
            continue
        dt = time.perf_counter() - t0
        result["panels"][name] = {"status": "done", "files": r["files"], "seconds": dt,
                                  "caption": panel.caption, "numbers": r.get("numbers", {})}
        result["claims"].extend(r.get("claims", []))
        nums = r.get("numbers", {})
        if "orbits" in nums:
            result["cells"][f"{panel.protocol[0]}, {panel.protocol[1]}"] = nums
        say(f"    done in {dt:.1f} s: {', '.join(r['files'])}")
    result["islands"] = ctx.summary.get("islands") or \
        "not computed in this run (needs the FL section panels fig1c, fig2b, fig3b, fig4c)"
    result["vanishing_eps"] = ctx.summary.get("vanishing_eps") or \
        "not computed in this run (needs the eps-series panels fig5a-c, ed1c)"
    result["residence"] = ctx.summary.get("residence") or \
        "not computed in this run (needs the panel 'residence')"
    result["seconds"] = time.perf_counter() - t_start
    atomic_write_text(out / "summary.json", dumps_json(result, indent=1, default=str) + "\n")
    atomic_write_text(out / "summary.md", summary_md(result))
    say(f"summary: {out / 'summary.md'}")
    return result
