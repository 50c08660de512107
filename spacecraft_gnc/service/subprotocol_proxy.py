"""A TCP front for a WebSocket server that knows its subprotocol under one name only, ROS-free.

foxglove-sdk 0.30's server accepts the Foxglove WebSocket protocol v1 as ``foxglove.sdk.v1`` (and
``foxglove.sdk.v1.1``) and answers HTTP 400 to a client that offers only the spec's own name,
``foxglove.websocket.v1`` (older Lichtblick releases, ``@foxglove/ws-protocol`` 0.8's client). The protocol
is the same under both names, and the name appears in the opening handshake only (RFC 6455 section 4:
the ``Sec-WebSocket-Protocol`` header of the request and of the 101 answer; no frame carries it).

:class:`SubprotocolProxy` listens where clients connect, opens one connection to the upstream server per
client, and rewrites the handshake's subprotocol header both ways:

* a request that offers an upstream name (or none of the aliases) goes through as it came;
* a request that offers only an alias (``foxglove.websocket.v1``) is sent upstream as the upstream name
  (``foxglove.sdk.v1``), and the upstream's answer names the alias back to the client, so the client sees
  the name it asked for.

Everything after the two header blocks is relayed byte for byte, with TCP back-pressure (a slow client
slows the reads from upstream, so the upstream's own per-client backlog policy still applies). The
``Sec-WebSocket-Accept`` check is unaffected: it depends on ``Sec-WebSocket-Key`` alone.

The proxy runs an asyncio loop in one daemon thread. Its constructor binds, so an address in use or a bad
host raises there (``OSError``), before the upstream server is started; :meth:`SubprotocolProxy.start`
then names the upstream and starts relaying.
"""
from __future__ import annotations

import asyncio
import socket
import threading

FOXGLOVE_ALIASES = {"foxglove.websocket.v1": "foxglove.sdk.v1"}   # client's name -> upstream's name
HEADER_LIMIT = 64 * 1024          # [bytes] an HTTP header block longer than this is refused
CHUNK = 64 * 1024                 # [bytes] relayed per read
PROTOCOL_HEADER = b"sec-websocket-protocol"


class HandshakeError(ValueError):
    """A header block the proxy cannot pass on (too long, or the peer closed first)."""


def offered_protocols(head: bytes) -> list[str]:
    """The subprotocol names of a request's header block, in offer order (the header may repeat)."""
    names = []
    for line in head.split(b"\r\n")[1:]:
        key, _, value = line.partition(b":")
        if key.strip().lower() == PROTOCOL_HEADER:
            names += [n.strip() for n in value.decode("latin-1").split(",") if n.strip()]
    return names


def _replace_protocol_header(head: bytes, value: str) -> bytes:
    """``head`` with every Sec-WebSocket-Protocol line replaced by one line ``value`` (at the first's place)."""
    lines, out, placed = head.split(b"\r\n"), [], False
    for line in lines:
        if line.partition(b":")[0].strip().lower() == PROTOCOL_HEADER:
            if not placed:
                out.append(b"Sec-WebSocket-Protocol: " + value.encode("latin-1"))
                placed = True
            continue
        out.append(line)
    return b"\r\n".join(out)


def rewrite_request(head: bytes, aliases: dict[str, str]) -> tuple[bytes, dict[str, str]]:
    """The request header block to send upstream, and {upstream name: client's name} to undo in the answer.
    Unchanged unless the client offers an alias and none of the upstream names."""
    offered = offered_protocols(head)
    if not offered or any(n in aliases.values() for n in offered):
        return head, {}
    mapped = [aliases.get(n, n) for n in offered]
    undo = {aliases[n]: n for n in reversed(offered) if n in aliases}   # the first offered alias wins
    if not undo:
        return head, {}
    return _replace_protocol_header(head, ", ".join(dict.fromkeys(mapped))), undo


def rewrite_response(head: bytes, undo: dict[str, str]) -> bytes:
    """The upstream's answer with the subprotocol it chose named as the client offered it."""
    if not undo:
        return head
    chosen = offered_protocols(head)
    if len(chosen) == 1 and chosen[0] in undo:
        return _replace_protocol_header(head, undo[chosen[0]])
    return head


async def _read_head(reader: asyncio.StreamReader) -> bytes:
    """One header block, without its blank line (what follows it stays in ``reader``)."""
    try:
        data = await reader.readuntil(b"\r\n\r\n")
    except asyncio.IncompleteReadError as exc:
        raise HandshakeError("the peer closed the connection inside the header block") from exc
    except asyncio.LimitOverrunError as exc:
        raise HandshakeError(f"header block over {HEADER_LIMIT} bytes") from exc
    return data[:-4]


async def _relay(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
    try:
        while data := await reader.read(CHUNK):
            writer.write(data)
            await writer.drain()
    except (ConnectionError, OSError):
        pass
    finally:
        try:
            writer.write_eof() if writer.can_write_eof() else writer.close()
        except (ConnectionError, OSError, RuntimeError):
            pass


def _bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host``:``port`` (IPv4 or IPv6 as the host resolves); OSError if not."""
    family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM,
                                                         flags=socket.AI_PASSIVE)[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(64)
        sock.setblocking(False)
    except OSError:
        sock.close()
        raise
    return sock


class SubprotocolProxy:
    """Clients connect to ``host``:``port`` (0: any free port, see :attr:`port`; bound at construction);
    from :meth:`start` each connection is relayed to the upstream server with the handshake's subprotocol
    names mapped by ``aliases``."""

    def __init__(self, host: str, port: int, aliases: dict[str, str] | None = None):
        self.upstream: tuple[str, int] | None = None
        self.aliases = dict(FOXGLOVE_ALIASES if aliases is None else aliases)
        self._sock = _bind(host, int(port))
        self.port: int = self._sock.getsockname()[1]
        self.connections = 0              # accepted so far
        self.aliased = 0                  # of them, handshakes whose subprotocol name was mapped
        self._loop = asyncio.new_event_loop()
        self._server: asyncio.base_events.Server | None = None
        self._tasks: set[asyncio.Task] = set()
        self._thread = threading.Thread(target=self._run, name="subprotocol_proxy", daemon=True)
        self._ready = threading.Event()

    def start(self, upstream_host: str, upstream_port: int) -> "SubprotocolProxy":
        """Relay to ``upstream_host``:``upstream_port`` from now on."""
        self.upstream = (upstream_host, int(upstream_port))
        self._thread.start()
        self._ready.wait(10.0)
        return self

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        self._server = self._loop.run_until_complete(
            asyncio.start_server(self._serve, sock=self._sock, limit=HEADER_LIMIT))
        self._ready.set()
        self._loop.run_forever()
        self._loop.close()

    async def _serve(self, client_r: asyncio.StreamReader, client_w: asyncio.StreamWriter) -> None:
        self.connections += 1
        task = asyncio.current_task()
        self._tasks.add(task)
        upstream_w = None
        try:
            head = await _read_head(client_r)
            head, undo = rewrite_request(head, self.aliases)
            self.aliased += bool(undo)
            upstream_r, upstream_w = await asyncio.open_connection(*self.upstream, limit=HEADER_LIMIT)
            upstream_w.write(head + b"\r\n\r\n")
            await upstream_w.drain()
            answer = await _read_head(upstream_r)
            client_w.write(rewrite_response(answer, undo) + b"\r\n\r\n")
            await client_w.drain()
            await asyncio.gather(_relay(client_r, upstream_w), _relay(upstream_r, client_w))
        except (HandshakeError, ConnectionError, OSError):
            pass                          # that client's connection ends; the others go on
        finally:
            for writer in (client_w, upstream_w):
                if writer is not None:
                    writer.close()
            self._tasks.discard(task)

    def stop(self, timeout: float = 2.0) -> None:
        """Close the listening socket and every relayed connection; join the thread."""
        if not self._thread.is_alive():
            self._sock.close()
            return

        async def close_all():
            if self._server is not None:
                self._server.close()
            for task in list(self._tasks):
                task.cancel()
            await asyncio.sleep(0)
        asyncio.run_coroutine_threadsafe(close_all(), self._loop).result(timeout)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout)
