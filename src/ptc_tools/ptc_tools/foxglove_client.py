"""A minimal client of Foxglove's WebSocket protocol (``foxglove.sdk.v1``): tests, benchmarks.

What Foxglove does when it connects: read ``serverInfo`` and ``advertise`` (JSON text), send
``subscribe``, then read message data (binary: opcode 1, subscription id u32, log time u64,
payload; here the payload is JSON).
"""

from __future__ import annotations

import json
import socket
import struct
import time
from dataclasses import dataclass, field

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 1
_HEADER = struct.Struct("<BIQ")


def free_port() -> int:
    """A TCP port nobody listens on now (the kernel's pick)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@dataclass
class Received:
    topic: str
    log_time_ns: int
    message: dict


@dataclass
class FoxgloveClient:
    """One connection: the advertised channels, the subscriptions, what arrived."""

    connection: ClientConnection
    channels: dict[str, dict] = field(default_factory=dict)  # topic -> advertised channel
    subscriptions: dict[int, str] = field(default_factory=dict)  # subscription id -> topic
    server_info: dict = field(default_factory=dict)

    @classmethod
    def connect(cls, port: int, timeout_s: float = 60.0, wanted: int = 1,
                max_queue: int = 16) -> FoxgloveClient:
        """Connect (retrying until the server listens) and read its channels.

        Waits until at least ``wanted`` channels are advertised.  ``max_queue``: frames the
        connection buffers unread (1 and no reads: a stalled client, the server's queue
        for it fills).
        """
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                connection = connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                     open_timeout=5, max_size=None, max_queue=max_queue,
                                     legacy=True)
                break
            except (OSError, TimeoutError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        client = cls(connection)
        while len(client.channels) < wanted:
            client.receive(max(0.1, deadline - time.monotonic()))
        return client

    def receive(self, timeout_s: float) -> Received | None:
        """The next message data (None: a text op, handled, or the time ran out)."""
        try:
            frame = self.connection.recv(timeout=timeout_s)
        except TimeoutError:
            return None
        if isinstance(frame, str):
            op = json.loads(frame)
            if op["op"] == "serverInfo":
                self.server_info = op
            elif op["op"] == "advertise":
                self.channels.update({c["topic"]: c for c in op["channels"]})
            return None
        opcode, subscription, log_time = _HEADER.unpack_from(frame)
        if opcode != MESSAGE_DATA:
            return None
        return Received(self.subscriptions[subscription], log_time,
                        json.loads(frame[_HEADER.size:]))

    def subscribe(self, topics) -> None:
        requests = []
        for topic in topics:
            subscription = len(self.subscriptions) + 1
            self.subscriptions[subscription] = topic
            requests.append({"id": subscription, "channelId": self.channels[topic]["id"]})
        self.connection.send(json.dumps({"op": "subscribe", "subscriptions": requests}))

    def collect(self, seconds: float, until=None) -> list[Received]:
        """What arrives within ``seconds`` (or until ``until(received)`` is true)."""
        received: list[Received] = []
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                message = self.receive(min(left, 1.0))
            except ConnectionClosed:
                break
            if message is not None:
                received.append(message)
                if until is not None and until(received):
                    break
        return received

    def subscribe_all(self) -> None:
        self.subscribe(sorted(self.channels))

    def close(self) -> None:
        self.connection.close()

    def abort(self) -> None:
        """Drop the connection without a closing handshake (a client that vanished)."""
        self.connection.socket.close()
