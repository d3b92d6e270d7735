"""The explorer's web server: Bokeh's server, every asset served by it.

:func:`serve` opens the stores, starts one :class:`~tumbler.explore.jobs.Runner`
(one worker process for the whole server), and serves a page per tab on
``http://HOST:PORT/``.  BokehJS is served by the server itself
(``resources="server"``: from the installed ``bokeh`` package, no CDN).  It
listens on 127.0.0.1 unless another host is given.  Ctrl-C (or SIGTERM) stops
it; the worker is ended with it.
"""

from __future__ import annotations

import contextlib
import functools
import os
import socket
import sys

__all__ = ["serve", "make_server", "LOCAL_HOSTS"]

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")


def _free_port(host: str) -> int:
    fam = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(fam, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def make_server(stores, *, host: str = "127.0.0.1", port: int = 5006, warm: bool = True):
    """``(server, runner, url)``: a started Bokeh server (not yet serving: run its
    ``io_loop``) for ``stores``, a list of ``(label, dataset)``."""
    os.environ["BOKEH_RESOURCES"] = "server"  # BokehJS from this server, never a CDN
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    from .app import make_document
    from .jobs import Runner

    runner = Runner(warm=warm)
    app = Application(FunctionHandler(functools.partial(make_document, stores=stores, runner=runner)))
    try:
        if port == 0:
            port = _free_port(host)
        shown = f"[{host}]" if ":" in host else host
        origins = [f"{shown}:{port}"] + ([f"localhost:{port}", f"127.0.0.1:{port}"] if host in LOCAL_HOSTS else [])
        server = Server({"/": app}, address=host, port=port, allow_websocket_origin=origins, num_procs=1,
                        check_unused_sessions_milliseconds=2000, unused_session_lifetime_milliseconds=5000)
        server.start()
    except BaseException:
        runner.shutdown()
        raise
    return server, runner, f"http://{shown}:{port}/"


def serve(stores, *, host: str = "127.0.0.1", port: int = 5006, open_browser: bool = False, out=None) -> int:
    """Serve until Ctrl-C or SIGTERM; returns 0 when stopped by Ctrl-C."""
    out = sys.stdout if out is None else out
    server, runner, url = make_server(stores, host=host, port=port)
    print(f"tumbler explore: serving {len(stores)} store(s) at {url}  (Ctrl-C stops it)", file=out, flush=True)
    if open_browser:
        import webbrowser

        server.io_loop.add_callback(webbrowser.open, url)
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        print("tumbler explore: stopped", file=out, flush=True)
        return 0
    finally:
        runner.shutdown()
        with contextlib.suppress(Exception):  # stopping an already stopped server
            server.stop()
    return 0
