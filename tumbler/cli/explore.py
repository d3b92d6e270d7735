"""Subcommand ``tumbler explore``: the atlas and the exact cells in the browser."""

from __future__ import annotations

import sys

from .args import parse_int

EXTRA = "pip install 'tumbler[explore]' (from a checkout: pip install '.[explore]')"


def register(sub):
    p = sub.add_parser("explore", help="explore protocol space in the browser (a local web app)",
                       description="Serve a local web page: the atlas map of the stores (default: a small "
                                   "atlas shipped with the package), and on a click the exact cells, the "
                                   "certified bound and on request the flowing-layer islands of a protocol. "
                                   "Prints its address; opens a browser only with --open. Listens on "
                                   "127.0.0.1 unless --host is given. Ctrl-C stops it.")
    p.add_argument("stores", nargs="*", metavar="STORE.zarr",
                   help="atlas stores written by tumbler atlas --out (default: the shipped atlas)")
    p.add_argument("--port", default="5006", metavar="N", help="port, 0 for a free one (default 5006)")
    p.add_argument("--host", default="127.0.0.1", metavar="H",
                   help="interface to listen on (default 127.0.0.1; another one is reachable by others)")
    p.add_argument("--open", action="store_true", help="open the page in a browser")
    p.set_defaults(func=run_explore)


def _missing_extra() -> str | None:
    import importlib.util

    for mod in ("bokeh", "platformdirs"):
        if importlib.util.find_spec(mod) is None:
            return mod
    return None


def run_explore(args) -> int:
    port = parse_int(args.port, "--port", 0, 65535)
    host = str(args.host).strip()
    if not host:
        raise ValueError("--host must name an interface, got an empty value")
    missing = _missing_extra()
    if missing is not None:
        print(f"tumbler explore: error: needs the 'explore' extra ({missing} is not installed): {EXTRA}",
              file=sys.stderr)
        return 2
    from tumbler.explore.server import LOCAL_HOSTS, serve
    from tumbler.explore.store import open_store, store_label

    paths = list(args.stores) or [None]
    stores = [(store_label(p), open_store(p)) for p in paths]
    if host not in LOCAL_HOSTS:
        print(f"tumbler explore: warning: listening on {host}, not only this machine: anyone who can reach "
              "it can use the page (and its worker)", file=sys.stderr)
    try:
        return serve(stores, host=host, port=port, open_browser=args.open)
    except OSError as exc:
        if getattr(exc, "errno", None) in (98, 48):  # EADDRINUSE
            raise ValueError(f"--port {port}: already in use on {host}; choose another or 0 for a free one") \
                from None
        raise
