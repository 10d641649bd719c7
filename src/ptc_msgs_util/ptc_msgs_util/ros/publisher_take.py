"""Taking a message together with the GID of the publisher that sent it.

rclpy 7.1 (Jazzy) hands a callback the message info's timestamps and sequence numbers but
not ``publisher_gid``, although rcl fills it in (``rmw_message_info_t``).  The robot needs
it to tell commanders apart (one commander at a time), so :class:`PublisherTake` calls
``rcl_take_serialized_message`` of the already-loaded librcl itself, on the rcl subscription
rclpy created, and returns the serialized bytes (what a ``raw=True`` subscription gets) with
the publisher's GID.  The GID is the one the graph reports for the publisher
(``Node.get_publishers_info_by_topic(...)[i].endpoint_gid``), which names the node.

The ctypes structures mirror rmw/types.h and rcutils/types/uint8_array.h of Jazzy
(``RMW_GID_STORAGE_SIZE`` 16), pinned with rclpy 7.1.x in requirements.lock; the test of the
commander lease checks the GIDs against the graph.
"""

from __future__ import annotations

import ctypes
import struct
from pathlib import Path
from typing import NamedTuple

from rclpy.subscription import Subscription

from ptc_msgs_util.errors import TakeError, TakeSetupError

RMW_GID_STORAGE_SIZE = 16
RCL_RET_OK = 0
RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401
#: First capacity of the take buffer; rmw grows it for larger messages.
INITIAL_CAPACITY = 1024


class _Allocator(ctypes.Structure):
    _fields_ = [("allocate", ctypes.c_void_p), ("deallocate", ctypes.c_void_p),
                ("reallocate", ctypes.c_void_p), ("zero_allocate", ctypes.c_void_p),
                ("state", ctypes.c_void_p)]


class _Uint8Array(ctypes.Structure):  # rcutils_uint8_array_t == rcl_serialized_message_t
    _fields_ = [("buffer", ctypes.POINTER(ctypes.c_uint8)), ("buffer_length", ctypes.c_size_t),
                ("buffer_capacity", ctypes.c_size_t), ("allocator", _Allocator)]


class _Gid(ctypes.Structure):  # rmw_gid_t
    _fields_ = [("implementation_identifier", ctypes.c_char_p),
                ("data", ctypes.c_uint8 * RMW_GID_STORAGE_SIZE)]


class _MessageInfo(ctypes.Structure):  # rmw_message_info_t
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("publication_sequence_number", ctypes.c_uint64),
                ("reception_sequence_number", ctypes.c_uint64), ("publisher_gid", _Gid),
                ("from_intra_process", ctypes.c_bool)]


def _loaded_library(name: str) -> ctypes.CDLL:
    """The copy of ``name`` this process already uses (rclpy's), by its path in the maps."""
    for line in Path("/proc/self/maps").read_text().splitlines():
        path = line.split()[-1] if line.split() else ""
        if Path(path).name == name:
            return ctypes.CDLL(path)
    return ctypes.CDLL(name)


def _rmw_function(name: str):
    """``name`` from the rmw library rcl uses (rmw_implementation, else the one it links)."""
    for line in Path("/proc/self/maps").read_text().splitlines():
        path = line.split()[-1] if line.split() else ""
        library = Path(path).name
        if library.startswith("librmw") and library.endswith(".so") and \
                "rosidl" not in library and "dds_common" not in library:
            function = getattr(ctypes.CDLL(path), name, None)
            if function is not None:
                return function
    return None


class _Libraries:
    _instance: _Libraries | None = None

    def __init__(self) -> None:
        rcl = _loaded_library("librcl.so")
        rcutils = _loaded_library("librcutils.so")
        # No argtypes: every argument is passed as a ctypes object made once per taker (the
        # conversions argtypes would do cost ~2 us a call on the loops' path).
        self.take = rcl["rcl_take_serialized_message"]
        self.take.restype = ctypes.c_int
        self.reset_error = rcutils.rcutils_reset_error
        self.reset_error.restype = None
        default_allocator = rcutils.rcutils_get_default_allocator
        default_allocator.restype = _Allocator
        self.allocator = default_allocator()
        self.init_array = rcutils.rcutils_uint8_array_init
        self.init_array.argtypes = [ctypes.POINTER(_Uint8Array), ctypes.c_size_t,
                                    ctypes.POINTER(_Allocator)]
        self.init_array.restype = ctypes.c_int
        self.fini_array = rcutils.rcutils_uint8_array_fini
        self.fini_array.argtypes = [ctypes.POINTER(_Uint8Array)]
        self.fini_array.restype = ctypes.c_int
        self.rmw_handle = rcl.rcl_publisher_get_rmw_handle
        self.rmw_handle.argtypes = [ctypes.c_void_p]
        self.rmw_handle.restype = ctypes.c_void_p
        self.get_gid = _rmw_function("rmw_get_gid_for_publisher")
        if self.get_gid is not None:
            self.get_gid.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Gid)]
            self.get_gid.restype = ctypes.c_int

    @classmethod
    def get(cls) -> _Libraries:
        if cls._instance is None:
            cls._instance = cls()
        return cls._instance


class TakenMessage(NamedTuple):
    """A serialized message and where it came from (a tuple: built once per message).

    Attributes:
        data: the CDR bytes (with the encapsulation header), as a raw subscription gets them.
        publisher_gid: the sending publisher's GID (16 bytes).
        sequence_number: the publisher's own number of the message (1, 2, 3, ...).
        source_timestamp_ns: when the publisher wrote it (system clock).
        received_timestamp_ns: when this process's middleware received it (system clock).
    """

    data: bytes
    publisher_gid: bytes
    sequence_number: int
    source_timestamp_ns: int
    received_timestamp_ns: int = 0


#: Where rmw_message_info_t's fields lie: its timestamps and sequence number, then the GID.
_INFO_NUMBERS = struct.Struct("<qqQ")
_GID_START = _MessageInfo.publisher_gid.offset + _Gid.data.offset
_GID_END = _GID_START + RMW_GID_STORAGE_SIZE
#: rcutils_uint8_array_t's first fields: the buffer's address and the length used.
_BUFFER = struct.Struct("<QQ")


class PublisherTake:
    """Takes the messages of one subscription with their publisher's GID (see module).

    The loops take every message through this: the call's arguments are made once, the
    info and the buffer's address are read through views of their bytes, the message is a
    tuple (a 17-joint state: ~13 us a take here, rclpy's own raw take without the GID ~8.5).

    Raises:
        OSError: librcl or librcutils cannot be found (the take is then unavailable).
    """

    def __init__(self, subscription: Subscription) -> None:
        self._subscription = subscription
        self._lib = _Libraries.get()
        self._array = _Uint8Array()
        if self._lib.init_array(ctypes.byref(self._array), INITIAL_CAPACITY,
                                ctypes.byref(self._lib.allocator)) != RCL_RET_OK:
            raise TakeSetupError("could not allocate the take buffer")
        self._info = _MessageInfo()
        self._array_ref = ctypes.byref(self._array)
        self._info_ref = ctypes.byref(self._info)
        self._info_bytes = memoryview(self._info).cast("B")
        self._array_bytes = memoryview(self._array).cast("B")
        self._take = self._lib.take
        # The rcl subscription's address (it never moves while the subscription lives).
        self._pointer = ctypes.c_void_p(subscription.handle.pointer)

    def __del__(self) -> None:
        if getattr(self, "_array", None) is not None and self._array.buffer:
            self._lib.fini_array(ctypes.byref(self._array))

    def take(self) -> TakenMessage | None:
        """The next message, or None when the subscription holds none.

        Raises:
            TakeError: rcl failed for another reason than an empty queue.
        """
        with self._subscription.handle:  # keeps the rcl subscription alive during the call
            ret = self._take(self._pointer, self._array_ref, self._info_ref, None)
        if ret:
            self._lib.reset_error()
            if ret == RCL_RET_SUBSCRIPTION_TAKE_FAILED:
                return None
            raise TakeError(f"rcl_take_serialized_message failed with code {ret}")
        info = self._info_bytes
        source, received, sequence = _INFO_NUMBERS.unpack_from(info, 0)
        buffer, length = _BUFFER.unpack_from(self._array_bytes, 0)  # rmw may have grown it
        return TakenMessage(ctypes.string_at(buffer, length),
                            info[_GID_START:_GID_END].tobytes(), sequence, source, received)


def publisher_gid(publisher) -> bytes | None:
    """The GID of an rclpy publisher, as the graph and a taken message's info give it.

    None if the rmw library cannot be asked (the middleware's own ``rmw_get_gid_for_publisher``
    through rcl's handle of the publisher; rclpy 7.1 has no accessor for it).
    """
    lib = _Libraries.get()
    if lib.get_gid is None:
        return None
    gid = _Gid()
    with publisher.handle:
        rmw_publisher = lib.rmw_handle(publisher.handle.pointer)
        if not rmw_publisher or lib.get_gid(rmw_publisher, ctypes.byref(gid)) != RCL_RET_OK:
            lib.reset_error()
            return None
    return bytes(gid.data)


#: The graph's node name of an endpoint whose participant's node list has not arrived yet.
UNKNOWN_NODE_NAME = "_NODE_NAME_UNKNOWN_"


def node_name(text: str) -> str | None:
    """A node name as the graph gives it, e.g. ``/pt_controller`` (None for an empty text)."""
    text = text.strip()
    if not text:
        return None
    return text if text.startswith("/") else "/" + text


def publisher_names(node, topic: str) -> dict[bytes, str]:
    """GID -> fully qualified node name of every publisher on ``topic`` (from the graph).

    Publishers whose node is not known yet are left out.
    """
    names = {}
    for endpoint in node.get_publishers_info_by_topic(topic):
        if endpoint.node_name == UNKNOWN_NODE_NAME:
            continue
        namespace = endpoint.node_namespace.rstrip("/")
        names[bytes(endpoint.endpoint_gid)] = f"{namespace}/{endpoint.node_name}"
    return names
