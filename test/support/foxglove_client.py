"""A small client of the Foxglove WebSocket protocol v1, stdlib only.

The subprotocol is offered under both its names by default: ``foxglove.websocket.v1`` (the ws-protocol
spec) and ``foxglove.sdk.v1``, the name the foxglove-sdk server (0.30) accepts: the same protocol renamed.
``subprotocols=`` offers others (the bridge's proxy must serve a client that offers the old name only).

Enough of RFC 6455 for a test on loopback: the opening handshake, unmasked server frames (text, binary,
continuation, ping, close) and masked client frames. Of the Foxglove protocol: the JSON ops the server
sends (``serverInfo``, ``advertise``, ``unadvertise``, ``status``), ``subscribe`` / ``unsubscribe`` from the
client, and binary Message Data frames (opcode 0x01: subscription id uint32 LE, log time uint64 LE ns,
payload), which :meth:`FoxgloveClient.run` collects on a thread of its own.
"""
from __future__ import annotations

import base64
import json
import os
import socket
import struct
import threading
import time
from dataclasses import dataclass

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")   # the same protocol v1, two names
MESSAGE_DATA = 0x01                      # Foxglove binary opcode: a message of a subscribed channel
_TEXT, _BINARY, _CONT, _CLOSE, _PING, _PONG = 0x1, 0x2, 0x0, 0x8, 0x9, 0xA


class ProtocolError(RuntimeError):
    """The server broke RFC 6455 or the Foxglove protocol (the message says how)."""


@dataclass
class Message:
    channel_id: int
    log_time: int          # [ns]
    payload: bytes


class FoxgloveClient:
    """Connect to ``ws://host:port``; :attr:`channels` (id -> the advertised channel dict) fills as
    ``advertise`` ops arrive, :attr:`messages` (channel id -> [Message]) once subscribed."""

    def __init__(self, host: str, port: int, timeout: float = 10.0, subprotocols: tuple = SUBPROTOCOLS):
        self.offered = tuple(subprotocols)
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.lock = threading.Lock()
        self.channels: dict[int, dict] = {}
        self.server_info: dict = {}
        self.statuses: list[dict] = []
        self.messages: dict[int, list[Message]] = {}
        self._subscriptions: dict[int, int] = {}   # subscription id -> channel id
        self._next_sub = 1
        self._buffer = b""
        self._thread: threading.Thread | None = None
        self._closing = False
        self.error: BaseException | None = None
        self._handshake(host, port)

    # -- RFC 6455 -----------------------------------------------------------------------------------------
    def _handshake(self, host: str, port: int) -> None:
        key = base64.b64encode(os.urandom(16)).decode()
        request = (f"GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                   f"Sec-WebSocket-Protocol: {', '.join(self.offered)}\r\n\r\n")
        self.sock.sendall(request.encode())
        while b"\r\n\r\n" not in self._buffer:
            self._fill()
        head, self._buffer = self._buffer.split(b"\r\n\r\n", 1)
        lines = head.decode("latin-1").split("\r\n")
        if " 101 " not in lines[0] + " ":
            raise ProtocolError(f"handshake refused: {lines[0]}")
        headers = {k.strip().lower(): v.strip() for k, _, v in (line.partition(":") for line in lines[1:])}
        self.subprotocol = headers.get("sec-websocket-protocol")
        if self.subprotocol not in self.offered:
            raise ProtocolError(f"server chose subprotocol {self.subprotocol!r}")

    def _fill(self) -> None:
        chunk = self.sock.recv(1 << 16)
        if not chunk:
            raise ConnectionError("the server closed the connection")
        self._buffer += chunk

    def _take(self, n: int) -> bytes:
        while len(self._buffer) < n:
            self._fill()
        data, self._buffer = self._buffer[:n], self._buffer[n:]
        return data

    def _frame(self) -> tuple[bool, int, bytes]:
        b0, b1 = self._take(2)
        length = b1 & 0x7F
        if length == 126:
            length = struct.unpack("!H", self._take(2))[0]
        elif length == 127:
            length = struct.unpack("!Q", self._take(8))[0]
        mask = self._take(4) if b1 & 0x80 else None
        payload = self._take(length)
        if mask:
            payload = bytes(c ^ mask[i % 4] for i, c in enumerate(payload))
        return bool(b0 & 0x80), b0 & 0x0F, payload

    def _send(self, opcode: int, payload: bytes) -> None:
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack("!H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack("!Q", n)
        mask = os.urandom(4)
        masked = bytes(c ^ mask[i % 4] for i, c in enumerate(payload))
        with self.lock:
            self.sock.sendall(head + mask + masked)

    def receive(self) -> tuple[int, bytes] | None:
        """One whole WebSocket message (opcode, data); answers pings; None after a close frame."""
        opcode, parts = None, []
        while True:
            fin, op, payload = self._frame()
            if op == _PING:
                self._send(_PONG, payload)
                continue
            if op == _PONG:
                continue
            if op == _CLOSE:
                return None
            if op != _CONT:
                opcode, parts = op, []
            parts.append(payload)
            if fin:
                return opcode, b"".join(parts)

    # -- the Foxglove protocol ----------------------------------------------------------------------------
    def handle(self, opcode: int, data: bytes) -> None:
        if opcode == _TEXT:
            op = json.loads(data)
            kind = op.get("op")
            with self.lock:
                if kind == "serverInfo":
                    self.server_info = op
                elif kind == "advertise":
                    self.channels.update({c["id"]: c for c in op["channels"]})
                elif kind == "unadvertise":
                    for cid in op["channelIds"]:
                        self.channels.pop(cid, None)
                elif kind == "status":
                    self.statuses.append(op)
        elif opcode == _BINARY:
            if not data or data[0] != MESSAGE_DATA:
                return                                      # time, service responses, ...: not used here
            if len(data) < 13:
                raise ProtocolError(f"Message Data frame of {len(data)} bytes (at least 13 expected)")
            sub_id, log_time = struct.unpack_from("<IQ", data, 1)
            with self.lock:
                channel = self._subscriptions.get(sub_id)
                if channel is None:
                    raise ProtocolError(f"message for unknown subscription {sub_id}")
                self.messages.setdefault(channel, []).append(Message(channel, log_time, data[13:]))

    def wait_for_channel(self, topic: str, timeout: float = 10.0) -> dict:
        """The advertised channel of ``topic`` (ops are read here until it comes, unless run() reads)."""
        deadline = time.monotonic() + timeout
        while True:
            with self.lock:
                found = [c for c in self.channels.values() if c["topic"] == topic]
            if found:
                return found[0]
            if time.monotonic() > deadline:
                raise TimeoutError(f"no channel {topic} advertised in {timeout} s "
                                   f"(have {sorted(c['topic'] for c in self.channels.values())})")
            if self._thread is None:
                frame = self.receive()
                if frame is None:
                    raise ConnectionError("the server closed the connection")
                self.handle(*frame)
            else:
                time.sleep(0.02)

    def subscribe(self, channel_id: int) -> int:
        with self.lock:
            sub_id, self._next_sub = self._next_sub, self._next_sub + 1
            self._subscriptions[sub_id] = channel_id
        self._send(_TEXT, json.dumps({"op": "subscribe",
                                      "subscriptions": [{"id": sub_id, "channelId": channel_id}]}).encode())
        return sub_id

    def unsubscribe(self, sub_id: int) -> None:
        self._send(_TEXT, json.dumps({"op": "unsubscribe", "subscriptionIds": [sub_id]}).encode())

    def received(self, channel_id: int) -> list[Message]:
        with self.lock:
            return list(self.messages.get(channel_id, ()))

    def run(self) -> "FoxgloveClient":
        """Read and handle frames on a daemon thread until :meth:`close` (an error is kept in ``error``)."""
        def loop():
            try:
                self.sock.settimeout(None)
                while True:
                    frame = self.receive()
                    if frame is None:
                        return
                    self.handle(*frame)
            except BaseException as exc:   # noqa: BLE001  (reported to the test through self.error)
                if not self._closing:
                    self.error = exc
        self._thread = threading.Thread(target=loop, name="foxglove-client", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._closing = True
        try:
            self._send(_CLOSE, struct.pack("!H", 1000))
        except OSError:
            pass
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.sock.close()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def __enter__(self) -> "FoxgloveClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
