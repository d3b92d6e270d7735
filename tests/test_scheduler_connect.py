"""Connecting to a dask scheduler: a port where another kind of server answers
(HTTP, junk) or nothing listens is refused in one line within the connect
timeout, never a hang and never a wrong diagnosis (such as "not enough
memory")."""

import http.server
import os
import socket
import socketserver
import subprocess
import sys
import threading
import time

import pytest

pytest.importorskip("distributed")

from diffusion import connect, connect_timeout  # noqa: E402

#: the connect timeout the tests set (s), and the bound they check: timeout plus
#: the import of dask and the interpreter's start, with room for a loaded machine
TIMEOUT = 3.0
BOUND = 60.0


@pytest.fixture
def http_server():
    """``python -m http.server`` on a loopback port, in a thread."""
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"tcp://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


class _Junk(socketserver.BaseRequestHandler):
    def handle(self):
        try:
            self.request.sendall(b"\xff" * 8 + b"garbage" * 64)
            time.sleep(TIMEOUT * 3)
        except OSError:
            pass


@pytest.fixture
def junk_server():
    """A server that answers every connection with junk bytes (a huge dask frame length)."""
    srv = socketserver.ThreadingTCPServer(("127.0.0.1", 0), _Junk)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"tcp://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


def test_http_server_is_refused_within_the_timeout(http_server):
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=r"^scheduler 'tcp://127\.0\.0\.1:\d+': no dask scheduler answered "
                                         r"within 3 s"):
        connect(http_server, timeout=TIMEOUT)
    assert time.monotonic() - t0 < TIMEOUT + 10  # bounded: the probe gives up at the timeout


def test_junk_server_is_not_reported_as_memory(junk_server):
    with pytest.raises(ValueError, match="not a dask scheduler|no dask scheduler answered") as e:
        connect(junk_server, timeout=TIMEOUT, name="--scheduler")
    assert not isinstance(e.value, MemoryError)
    assert str(e.value).startswith("--scheduler 'tcp://127.0.0.1:")


def test_bad_addresses_and_timeouts():
    with pytest.raises(ValueError, match="scheduler must be a dask scheduler address"):
        connect("  ")
    with pytest.raises(ValueError, match="timeout must be a number of seconds"):
        connect("tcp://127.0.0.1:1", timeout=0)
    with pytest.raises(ValueError, match="^scheduler 'nonsense://x': cannot connect"):
        connect("nonsense://x", timeout=TIMEOUT)


def test_connect_timeout_is_dasks_setting():
    import dask.config

    with dask.config.set({"distributed.comm.timeouts.connect": "7s"}):
        assert connect_timeout() == 7.0


def test_a_real_scheduler_still_connects():
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        client = connect(cluster.scheduler_address, timeout=20)
        try:
            assert client.submit(pow, 2, 5).result() == 32
        finally:
            client.close()


@pytest.mark.parametrize("argv", [
    ["atlas", "--theta-z", "57", "--theta-x", "57", "--max-period", "3"],
    ["residence", "57", "57", "--eps", "0", "--tracers", "10", "--iterations", "10"],
])
def test_cli_one_line_and_exit_2_against_an_http_server(http_server, argv):
    """The whole command, in its own process, with dask's connect timeout set by
    its environment variable: exit 2 and one line naming --scheduler, well within BOUND."""
    env = dict(os.environ, DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=f"{TIMEOUT:g}s")
    r = subprocess.run([sys.executable, "-m", "tumbler", *argv, "--scheduler", http_server],
                       capture_output=True, text=True, timeout=BOUND, env=env)
    assert r.returncode == 2, r.stderr
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(err) == 1, r.stderr
    assert "--scheduler" in err[0] and "no dask scheduler answered within 3 s" in err[0]
    assert "memory" not in r.stderr


def test_free_port_has_nothing_listening():
    # sanity for the message when nothing listens: a closed loopback port
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(ValueError, match="no dask scheduler answered|cannot connect"):
        connect(f"tcp://127.0.0.1:{port}", timeout=TIMEOUT)
