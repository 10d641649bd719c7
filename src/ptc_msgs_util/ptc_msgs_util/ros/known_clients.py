"""Service responses of a loop node go only to clients the graph knows: never a 100 ms stall.

rmw_fastrtps (Jazzy) sends a service response only once the service's response writer has
matched the client's response reader, and waits up to 100 ms for that inside
``rcl_send_response``, which rclpy 7.1 calls with the GIL held.  The loop nodes serve their
services (parameters, ``~/start``...) from the loop thread, so a request from a client whose
response reader this participant has not discovered stopped the loop for 100 ms: measured
with a participant joining every second and reading a parameter (a user's script, ``ros2
param get``), bursts of exactly 100 states in a row left unanswered, 1 to 4 per 14 s run,
98.5 % fresh instead of 99.9 %; the graph showed no endpoint of those clients, and they got
no answer anyway (rmw gives up after the 100 ms).

:class:`ResponsesToKnownClients` takes over ``send_response`` of the node's services.  The
request's id carries the client's response reader GUID (rmw_fastrtps clients put it there:
entity kind "reader"); rclpy does not expose it, so it is read from the C struct behind
rclpy's ``rmw_service_info_t`` (checked against the sequence number rclpy does expose;
on a mismatch the response goes out as before).  A response to a reader the graph lists
(``rr<service>Reply``) goes at once; one to a reader it does not list waits, checked at each
turn of the node's executor, and is dropped after :data:`UNKNOWN_CLIENT_TIMEOUT_S` with a
warning: such a client could not have received it.  The service's callback always runs at
once (a ``~/stop`` stops at once).
"""

from __future__ import annotations

import ctypes
import time
from collections import deque
from collections.abc import Callable

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node

#: How long a response waits for the graph to list its client's reader, s.
UNKNOWN_CLIENT_TIMEOUT_S = 3.0
#: The type of rclpy's request header (its pybind11 binding of ``rmw_service_info_t``).
_RCLPY_SERVICE_INFO = _rclpy.rmw_service_info_t
#: rmw_fastrtps marks an entity id as a reader by this bit of its kind byte.
_READER_KIND_BIT = 0x04


class _ServiceInfo(ctypes.Structure):  # rmw_service_info_t of rmw/types.h (Jazzy)
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("writer_guid", ctypes.c_uint8 * 16), ("sequence_number", ctypes.c_int64)]


def client_reader_gid(header) -> bytes | None:
    """The GUID of the client's response reader in rclpy's request header (None: unknown).

    pybind11 keeps a bound C++ value's pointer right after the Python object's header; the
    struct is ``rmw_service_info_t``.  None for any other object (its memory is never read:
    what lies after another object's header is no pointer, and reading through it could end
    the process), when the sequence number read there is not the one rclpy reports
    (another layout), or when the GUID is not a reader's.
    """
    if type(header) is not _RCLPY_SERVICE_INFO:
        return None
    try:
        pointer = ctypes.c_void_p.from_address(id(header) + object.__basicsize__).value
        if not pointer:
            return None
        info = _ServiceInfo.from_address(pointer)
        if info.sequence_number != header.request_id.sequence_number:
            return None
    except (AttributeError, ValueError, OSError):
        return None
    gid = bytes(info.writer_guid)
    return gid if gid[15] & _READER_KIND_BIT else None


class ResponsesToKnownClients:
    """Holds a response until the graph lists its client's reader (module docstring).

    One per node (:meth:`of`); it takes over the services the node has when asked.

    Args:
        node: the node whose services answer through this.
        clock: monotonic time, s.
    """

    def __init__(self, node: Node, clock: Callable[[], float] = time.monotonic) -> None:
        self._node = node
        self._clock = clock
        self._pending: deque[tuple[Callable, object, object, bytes, str, float]] = deque()
        self._taken: set[int] = set()
        self.held = 0  # responses that waited for their client's reader
        self.dropped = 0  # responses to a reader the graph never listed
        self.unread_headers = 0  # headers whose GUID could not be read (sent as before)
        self.take_over_services()

    @classmethod
    def of(cls, node: Node) -> ResponsesToKnownClients:
        """The node's instance (made on first use), with every service it has now."""
        responses = getattr(node, "_ptc_responses_to_known_clients", None)
        if responses is None:
            responses = cls(node)
            node._ptc_responses_to_known_clients = responses
        responses.take_over_services()
        return responses

    def take_over_services(self) -> None:
        """Send the responses of every service the node has now through this."""
        for service in self._node.services:
            if id(service) not in self._taken:
                self._taken.add(id(service))
                self._take_over(service)

    def _take_over(self, service) -> None:
        send = service.send_response
        topic = f"rr{self._node.resolve_service_name(service.srv_name)}Reply"

        def send_to_known_client(response, header) -> None:
            gid = client_reader_gid(header)
            if gid is None:
                self.unread_headers += 1
                send(response, header)
            elif self._known(topic, gid):
                send(response, header)
            else:
                self.held += 1
                self._pending.append((send, response, header, gid, topic, self._clock()))

        service.send_response = send_to_known_client

    def _known(self, topic: str, gid: bytes) -> bool:
        readers = self._node.get_subscriptions_info_by_topic(topic, no_mangle=True)
        return any(bytes(reader.endpoint_gid)[:16] == gid for reader in readers)

    @property
    def pending(self) -> int:
        return len(self._pending)

    def flush(self) -> None:
        """Send the held responses whose client the graph now lists; drop the overdue."""
        for _ in range(len(self._pending)):
            send, response, header, gid, topic, queued = self._pending.popleft()
            if self._known(topic, gid):
                send(response, header)
            elif self._clock() - queued >= UNKNOWN_CLIENT_TIMEOUT_S:
                self.dropped += 1
                self._node.get_logger().warning(
                    f"no response on {topic}: the graph never listed the client's reader "
                    f"{gid.hex()} in {UNKNOWN_CLIENT_TIMEOUT_S:g} s (sending would stop this "
                    "node for 100 ms and not reach it)")
            else:
                self._pending.append((send, response, header, gid, topic, queued))
