"""The live viewer answers only requests that name an allowed host (DNS-rebinding guard)."""

from __future__ import annotations

import base64
import os
import socket

import pytest

from hipdyn.viz.data import ViewerError
from hipdyn.viz.server import LiveViewer, allowed_hosts, check_host, host_of


def _request(port: int, host: str, path: str = "/static/", origin: str | None = None,
             websocket: bool = False) -> str:
    lines = [f"GET {path} HTTP/1.1", f"Host: {host}"]
    if origin:
        lines.append(f"Origin: {origin}")
    if websocket:
        key = base64.b64encode(os.urandom(16)).decode()
        lines += ["Upgrade: websocket", "Connection: Upgrade", f"Sec-WebSocket-Key: {key}",
                  "Sec-WebSocket-Version: 13"]
    else:
        lines.append("Connection: close")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        return s.recv(256).decode("latin-1").split("\r\n")[0]


@pytest.fixture(scope="module")
def viewer():
    with LiveViewer() as v:
        yield v


def test_host_header_parsing():
    assert host_of("127.0.0.1:7000") == "127.0.0.1"
    assert host_of("[::1]:7000") == "::1"
    assert host_of("LOCALHOST") == "localhost"
    assert host_of("evil.example:80") == "evil.example"
    assert {"127.0.0.1", "localhost", "::1"} <= allowed_hosts("127.0.0.1")
    assert "192.0.2.7" in allowed_hosts("192.0.2.7")


@pytest.mark.parametrize("host", ["127.0.0.1:{port}", "localhost:{port}", "[::1]:{port}"])
def test_allowed_hosts_get_the_page_and_the_websocket(viewer, host):
    name = host.format(port=viewer.port)
    assert " 200 " in _request(viewer.port, name)
    origin = f"http://{name}"
    assert " 101 " in _request(viewer.port, name, "/", origin=origin, websocket=True)


@pytest.mark.parametrize("host", ["evil.example:{port}", "attacker.test", "127.0.0.2:{port}",
                                  ""])
def test_a_forged_host_is_refused_even_with_a_matching_origin(viewer, host):
    name = host.format(port=viewer.port)
    assert " 403 " in _request(viewer.port, name)
    line = _request(viewer.port, name, "/", origin=f"http://{name}", websocket=True)
    assert " 403 " in line
    assert viewer.connected_browsers == 0


def test_foreign_origin_is_still_refused(viewer):
    name = f"127.0.0.1:{viewer.port}"
    line = _request(viewer.port, name, "/", origin="http://evil.example", websocket=True)
    assert " 403 " in line


@pytest.mark.parametrize("bad", ["no such host!", "", "300.1.2.3.4.5"])
def test_invalid_host_is_one_clear_error(bad):
    with pytest.raises(ViewerError, match="--host"):
        check_host(bad)
    with pytest.raises(ViewerError, match="--host"):
        LiveViewer(host=bad)


def test_port_out_of_range_is_refused():
    with pytest.raises(ViewerError, match="65535"):
        LiveViewer(port=99999)


def test_a_vanished_browser_is_dropped_not_raised():
    """An aborted WebSocket client made meshcat's bridge raise in mid-broadcast (tracebacks
    on stderr; once the bridge stopped): the bridge drops it and serves the others."""
    from tornado.concurrent import Future
    from tornado.websocket import WebSocketClosedError

    from hipdyn.viz.server import LocalBridge

    class Gone:
        def write_message(self, data, binary=False):
            raise WebSocketClosedError()

    class Failing:
        def write_message(self, data, binary=False):
            future = Future()
            future.set_exception(OSError("stream closed"))
            return future

    class Alive:
        def __init__(self):
            self.got = []

        def write_message(self, data, binary=False):
            self.got.append(data)
            future = Future()
            future.set_result(None)
            return future

    bridge = LocalBridge.__new__(LocalBridge)  # no sockets: only the sending logic
    alive, gone = Alive(), Gone()
    bridge.websocket_pool = {gone, Failing(), alive}
    bridge.forward_to_websockets((b"set_object", b"/x", b"payload"))
    assert alive.got == [b"payload"]
    assert gone not in bridge.websocket_pool and alive in bridge.websocket_pool
