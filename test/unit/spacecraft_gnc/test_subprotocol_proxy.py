"""spacecraft_gnc.service.subprotocol_proxy: the handshake's subprotocol name is mapped both ways and
everything after it is relayed byte for byte, against an upstream double that (as foxglove-sdk 0.30's
server) accepts ``foxglove.sdk.v1`` only and then echoes."""
from __future__ import annotations

import socket
import threading

import pytest

from spacecraft_gnc.service.subprotocol_proxy import (SubprotocolProxy, offered_protocols, rewrite_request,
                                                      rewrite_response)

ALIASES = {"foxglove.websocket.v1": "foxglove.sdk.v1"}


def request(*protocols: str) -> bytes:
    lines = [b"GET / HTTP/1.1", b"Host: 127.0.0.1:1", b"Upgrade: websocket", b"Connection: Upgrade",
             b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==", b"Sec-WebSocket-Version: 13"]
    lines += [b"Sec-WebSocket-Protocol: " + p.encode() for p in protocols]
    return b"\r\n".join(lines)


class SdkLikeUpstream:
    """Accepts a handshake that offers foxglove.sdk.v1 (101, naming it), else 400; then echoes. Keeps the
    header blocks it received."""

    def __init__(self):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.heads: list[bytes] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(conn,), daemon=True).start()

    def _serve(self, conn):
        with conn:
            data = b""
            while b"\r\n\r\n" not in data:
                chunk = conn.recv(4096)
                if not chunk:
                    return
                data += chunk
            head, rest = data.split(b"\r\n\r\n", 1)
            self.heads.append(head)
            if "foxglove.sdk.v1" not in offered_protocols(head):
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
                return
            conn.sendall(b"HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                         b"Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo=\r\n"
                         b"Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n" + rest)
            while chunk := conn.recv(65536):
                conn.sendall(chunk)

    def close(self):
        self.sock.close()


@pytest.fixture
def proxied():
    upstream = SdkLikeUpstream()
    proxy = SubprotocolProxy("127.0.0.1", 0).start("127.0.0.1", upstream.port)
    yield proxy, upstream
    proxy.stop()
    upstream.close()


def handshake(port: int, head: bytes, then: bytes = b"") -> tuple[socket.socket, bytes, bytes]:
    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
    sock.sendall(head + b"\r\n\r\n" + then)
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = sock.recv(4096)
        assert chunk, f"closed after {data!r}"
        data += chunk
    answer, rest = data.split(b"\r\n\r\n", 1)
    return sock, answer, rest


def test_offered_protocols_reads_every_header_line_in_order():
    assert offered_protocols(request("a, b", "c")) == ["a", "b", "c"]
    assert offered_protocols(request()) == []


def test_only_an_alias_only_offer_is_rewritten():
    head, undo = rewrite_request(request("foxglove.websocket.v1"), ALIASES)
    assert offered_protocols(head) == ["foxglove.sdk.v1"] and undo == {"foxglove.sdk.v1": "foxglove.websocket.v1"}
    for unchanged in (request("foxglove.sdk.v1", "foxglove.websocket.v1"), request("other.v2"), request()):
        assert rewrite_request(unchanged, ALIASES) == (unchanged, {})
    answer = b"HTTP/1.1 101 Switching Protocols\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\nUpgrade: websocket"
    assert offered_protocols(rewrite_response(answer, undo)) == ["foxglove.websocket.v1"]
    assert rewrite_response(answer, {}) == answer


def test_a_client_offering_only_the_old_name_is_answered_with_it_and_relayed(proxied):
    proxy, upstream = proxied
    sock, answer, rest = handshake(proxy.port, request("foxglove.websocket.v1"), then=b"early bytes|")
    with sock:
        assert answer.startswith(b"HTTP/1.1 101 ")
        assert offered_protocols(answer) == ["foxglove.websocket.v1"]
        assert b"Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo=" in answer     # untouched
        assert offered_protocols(upstream.heads[-1]) == ["foxglove.sdk.v1"]
        payload = bytes(range(256)) * 1024                                      # 256 KiB, every byte value
        sock.sendall(payload)
        got = rest
        while len(got) < len(b"early bytes|") + len(payload):
            chunk = sock.recv(65536)
            assert chunk
            got += chunk
        assert got == b"early bytes|" + payload
    assert proxy.connections == 1 and proxy.aliased == 1


def test_a_client_offering_the_sdk_name_goes_through_unchanged_and_others_still_get_400(proxied):
    proxy, upstream = proxied
    sock, answer, _ = handshake(proxy.port, request("foxglove.sdk.v1, foxglove.websocket.v1"))
    sock.close()
    assert b" 101 " in answer and offered_protocols(answer) == ["foxglove.sdk.v1"]
    assert offered_protocols(upstream.heads[-1]) == ["foxglove.sdk.v1", "foxglove.websocket.v1"]
    sock, answer, _ = handshake(proxy.port, request("some.other.v1"))
    sock.close()
    assert answer.startswith(b"HTTP/1.1 400 ") and proxy.aliased == 0


def test_stop_closes_the_relayed_connections_and_frees_the_port(proxied):
    proxy, _ = proxied
    sock, _, _ = handshake(proxy.port, request("foxglove.websocket.v1"))
    port = proxy.port
    proxy.stop()
    sock.settimeout(5)
    assert sock.recv(10) == b""               # the client sees the connection end
    sock.close()
    with socket.socket() as again:
        again.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        again.bind(("127.0.0.1", port))


def test_a_port_in_use_or_an_unknown_host_raises_at_construction():
    with socket.create_server(("127.0.0.1", 0)) as busy:
        with pytest.raises(OSError, match="in use"):
            SubprotocolProxy("127.0.0.1", busy.getsockname()[1])
    with pytest.raises(OSError):
        SubprotocolProxy("no.such.host.invalid", 0)
