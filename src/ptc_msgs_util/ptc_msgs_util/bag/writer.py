"""Writing runs as rosbag2 MCAP bags in the layout of :mod:`ptc_msgs_util.bag.layout`.

One writer for the ROS recorder (already-serialised messages, as received) and the offline
loop (:mod:`ptc_msgs_util.bag.offline`: messages of :mod:`~ptc_msgs_util.bag.message_builders`,
CDR-serialised with the ``rosbags`` type store, ROS 2 Jazzy definitions), so both produce
the same bag: ``<bag>/metadata.yaml`` (rosbag2 version 9, from
:mod:`ptc_msgs_util.bag.metadata`) and ``<bag>/<bag>.mcap`` (profile ros2, ros2msg schemas,
cdr).

Crash safety: messages go into small compressed chunks (64 KiB by default); every finished
chunk is flushed to disk and ``metadata.yaml`` is rewritten at most once a second of the
writer's clock (monotonic time by default), so a SIGKILL loses at most the open chunk plus
what the last second changed in the counts (``ptc bag check --repair`` rebuilds both from
the .mcap).  ``close`` writes the MCAP summary and the final metadata.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from ptc_msgs_util.bag.layout import (
    BAXTER_GRIPPER_COMMAND_MSG,
    BAXTER_GRIPPER_COMMAND_TYPE,
    BAXTER_GRIPPER_STATE_MSG,
    BAXTER_GRIPPER_STATE_TYPE,
    BAXTER_JOINT_COMMAND_MSG,
    BAXTER_JOINT_COMMAND_TYPE,
)
from ptc_msgs_util.bag.metadata import StorageFile, build_metadata, topic_metadata, write_metadata
from ptc_msgs_util.baxter import STREAM_HISTORY_DEPTH

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
TYPESTORE.register(get_types_from_msg(BAXTER_JOINT_COMMAND_MSG, BAXTER_JOINT_COMMAND_TYPE))
TYPESTORE.register(get_types_from_msg(BAXTER_GRIPPER_COMMAND_MSG, BAXTER_GRIPPER_COMMAND_TYPE))
TYPESTORE.register(get_types_from_msg(BAXTER_GRIPPER_STATE_MSG, BAXTER_GRIPPER_STATE_TYPE))
DEFAULT_CHUNK_BYTES = 64 * 1024
METADATA_REFRESH_NS = 1_000_000_000


class _CountingStream:
    """A binary file that knows its size without asking the OS.

    ``BufferedWriter.tell`` is an ``lseek`` per call, and the writer asks after every
    message whether a chunk went out; here the answer is a counter.
    """

    def __init__(self, stream) -> None:
        self._stream = stream
        self.size = 0

    def write(self, data) -> int:
        self.size += len(data)
        return self._stream.write(data)

    def tell(self) -> int:
        return self.size

    def flush(self) -> None:
        self._stream.flush()

    def fileno(self) -> int:
        return self._stream.fileno()

    def close(self) -> None:
        self._stream.close()


def offered_qos(latched: bool, depth: int | None = None) -> dict:
    """The QoS a suite publisher offers, in rosbag2 v9 metadata form.

    Reliable, deep keep-last for streams; transient-local depth 1 (or ``depth``) for latched
    topics.
    """
    zero = {"sec": 0, "nsec": 0}
    if depth is None:
        depth = 1 if latched else STREAM_HISTORY_DEPTH
    return {
        "history": "keep_last", "depth": depth,
        "reliability": "reliable",
        "durability": "transient_local" if latched else "volatile", "deadline": zero,
        "lifespan": zero, "liveliness": "automatic", "liveliness_lease_duration": zero,
        "avoid_ros_namespace_conventions": False,
    }


class BagWriter:
    """A rosbag2 bag with MCAP storage; use as a context manager.

    Args:
        path: the bag directory to create (must not exist).
        chunk_bytes: uncompressed size at which a chunk is closed, compressed and flushed.
        compression: MCAP chunk compression ("lz4", "zstd" or "none").
        clock: monotonic time, ns, that paces the rewrites of metadata.yaml.
    """

    def __init__(self, path: str | Path, chunk_bytes: int = DEFAULT_CHUNK_BYTES,
                 compression: str = "lz4",
                 clock: Callable[[], int] = time.monotonic_ns) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=False)
        self.mcap_path = self.path / f"{self.path.name}.mcap"
        self._stream = _CountingStream(open(self.mcap_path, "xb"))
        self._writer = McapWriter(self._stream, chunk_size=chunk_bytes,
                                  compression=CompressionType[compression.upper()])
        self._writer.start(profile="ros2", library="ptc_msgs_util")
        self._channels: dict[str, int] = {}
        self._topics: dict[str, dict] = {}
        self.counts: dict[str, int] = {}
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self._flushed_size = 0
        self._clock = clock
        self._next_metadata_ns = 0
        self._closed = False

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def add_topic(self, topic: str, msgtype: str, latched: bool = False,
                  msgdef: str | None = None, rihs01: str | None = None,
                  depth: int | None = None) -> None:
        """Declare a topic (once) with its type; definitions from the type store by default.

        ``latched`` and ``depth`` give the QoS the metadata says its publisher offered.
        """
        if topic in self._channels:
            return
        if msgdef is None:
            msgdef, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)
            rihs01 = TYPESTORE.hash_rihs01(msgtype)
        schema = self._writer.register_schema(msgtype, "ros2msg", msgdef.encode())
        qos = offered_qos(latched, depth)
        self._channels[topic] = self._writer.register_channel(
            topic, "cdr", schema, {"offered_qos_profiles": yaml.safe_dump([qos])})
        self._topics[topic] = topic_metadata(topic, msgtype, [qos], rihs01 or "")
        self.counts[topic] = 0

    def write_serialized(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """Write CDR bytes as received (the recorder's path: no decoding)."""
        self._writer.add_message(self._channels[topic], log_time_ns, bytes(data), log_time_ns,
                                 self.counts[topic])
        self.counts[topic] += 1
        if self._first_ns is None or log_time_ns < self._first_ns:
            self._first_ns = log_time_ns
        if self._last_ns is None or log_time_ns > self._last_ns:
            self._last_ns = log_time_ns
        size = self._stream.size
        if size != self._flushed_size:  # a chunk was just written: push it to the disk
            self._stream.flush()
            self._flushed_size = size
            now = self._clock()
            if now >= self._next_metadata_ns:
                self._next_metadata_ns = now + METADATA_REFRESH_NS
                write_metadata(self.path, self.metadata())

    def write(self, topic: str, log_time_ns: int, message: object) -> None:
        """Serialise a type-store message and write it."""
        self.write_serialized(topic, log_time_ns,
                              TYPESTORE.serialize_cdr(message, message.__msgtype__))

    def metadata(self) -> dict:
        """The rosbag2 (version 9) description of what has been written."""
        return build_metadata(
            [(self._topics[topic], count) for topic, count in self.counts.items()],
            [StorageFile(self.mcap_path.name, sum(self.counts.values()), self._first_ns,
                         self._last_ns)])

    def close(self) -> None:
        """Finish the MCAP (summary, indexes) and write the final metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        write_metadata(self.path, self.metadata())
