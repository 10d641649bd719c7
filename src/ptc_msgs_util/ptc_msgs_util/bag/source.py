"""Opening a recorded bag of any of the three formats into raw per-topic messages.

Reads a rosbag2 bag (MCAP or sqlite3 storage; its directory, or one storage file when
metadata.yaml is missing) or a ROS 1 ``.bag`` file with ``rosbags.highlevel.AnyReader``; the
message definitions come from the bag itself (the default type store fills in for bags that
carry none: ROS 2 Jazzy, or ROS 1 Noetic for ``.bag``).  Only the topics of
:data:`ptc_msgs_util.bag.layout.ACCEPTED_TYPES` are kept, as undecoded bytes in log-time order.

Every problem raises :class:`BagReadError`, whose message names the bag and says what is
wrong with it (truncated, not indexed, empty, metadata.yaml unusable or missing) and how to
recover.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag1 import ReaderError as Rosbag1ReaderError
from rosbags.rosbag2 import ReaderError as Rosbag2ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore

from ptc_msgs_util.bag.layout import ACCEPTED_TYPES
from ptc_msgs_util.bag.metadata import METADATA_FILE
from ptc_msgs_util.errors import MsgsUtilError

#: The advice given whenever a rosbag2 bag needs repairing first.
REPAIR_HINT = "`ptc bag check --repair {bag}` recovers what was written"
#: What a command's BAG argument may name, for the message when it names none of them.
BAG_EXPECTED = ("a bag directory with metadata.yaml, an .mcap/.db3 file (or a ROS 1 .bag), or "
                "a run directory holding bag/")
#: A run directory's bag (``ptc demo --output DIR`` writes ``DIR/bag/``).
RUN_BAG = "bag"
#: The files a bag may be given as (``.bag.active``: a ROS 1 recording never closed).
BAG_SUFFIXES = (".mcap", ".db3", ".bag", ".bag.active")


class BagReadError(MsgsUtilError, ValueError):
    """A bag that cannot be analysed; the message names the bag and what is missing."""


@dataclass
class RawTopic:
    """The raw messages of one topic, in log-time order."""

    msgtype: str
    log_time_ns: list[int] = field(default_factory=list)
    raw: list[bytes] = field(default_factory=list)


@dataclass
class RawBag:
    """Every message of the topics in :data:`ACCEPTED_TYPES`, undecoded.

    Attributes:
        name: the bag, for messages.
        topics: topic -> its messages (only topics the bag has).
        fielddefs: the message definitions the bag carries (rosbags' ``fielddefs`` form).
        deserialize: bytes, type -> a rosbags message (CDR or ROS 1, as the bag is).
        cdr: the messages are CDR (rosbag2), not ROS 1.
        notes: what opening it assumed, for people.
    """

    name: str
    topics: dict[str, RawTopic]
    fielddefs: dict
    deserialize: Callable[[bytes, str], object]
    cdr: bool
    notes: list[str]

    def messages(self, topic: str) -> RawTopic | None:
        """The topic's messages, or None if the bag has none."""
        found = self.topics.get(topic)
        return found if found is not None and found.raw else None


def _holds_bag(directory: Path) -> bool:
    """A rosbag2 bag's directory: its metadata.yaml, or a storage file, is right in it."""
    return ((directory / METADATA_FILE).exists() or any(directory.glob("*.mcap"))
            or any(directory.glob("*.db3")))


def find_bag(path: Path | str) -> Path:
    """The bag ``path`` names: itself (a bag's directory or file), or a run directory's bag.

    A run directory (``ptc demo --output DIR``: ``DIR/bag/``, ``DIR/logs/``,
    ``DIR/summary.json``) names ``DIR/bag``; a directory holding exactly one bag directory
    names that one.  Every command that takes a bag resolves it here.

    Raises:
        BagReadError: nothing there, or neither a bag nor a directory with one bag (the
            message says what was expected, or which bags there are to choose from).
    """
    path = Path(path)
    if not path.exists():
        raise BagReadError(f"{path}: no such bag (file or directory)")
    if path.is_file():
        if not path.name.endswith(BAG_SUFFIXES):
            raise BagReadError(f"{path}: not a bag: expected {BAG_EXPECTED}")
        return path
    if _holds_bag(path):
        return path
    if (path / RUN_BAG).is_dir():
        return path / RUN_BAG
    bags = sorted(child for child in path.iterdir() if child.is_dir() and _holds_bag(child))
    if len(bags) == 1:
        return bags[0]
    if bags:
        shown = ", ".join(bag.name for bag in bags[:5]) + (", ..." if len(bags) > 5 else "")
        raise BagReadError(f"{path}: holds {len(bags)} bags ({shown}), not one run's: give "
                           "one of them")
    raise BagReadError(f"{path}: not a bag: expected {BAG_EXPECTED}")


def _reader_paths(path: Path) -> tuple[list[Path], list[str]]:
    """What to hand to AnyReader for ``path``, and notes about it."""
    if not path.exists():
        raise BagReadError(f"{path}: no such bag (file or directory)")
    if path.is_file():
        if path.stat().st_size == 0:
            raise BagReadError(f"{path}: the file is empty (0 bytes)")
        return [path], []
    if (path / METADATA_FILE).exists():
        return [path], []
    storage = sorted(path.glob("*.mcap")) + sorted(path.glob("*.db3"))
    if len(storage) == 1:
        return storage, [f"metadata.yaml is missing; read {storage[0].name} directly "
                         f"(`ptc bag check --repair {path}` rebuilds it)"]
    if not storage:
        raise BagReadError(f"{path}: not a bag: no metadata.yaml and no .mcap or .db3 file "
                           f"(expected {BAG_EXPECTED})")
    raise BagReadError(f"{path}: metadata.yaml is missing and there are {len(storage)} storage "
                       f"files; {REPAIR_HINT.format(bag=path)}")


def _explain(path: Path, error: Exception) -> str:
    """A reader's error as a message that says what is wrong with the bag."""
    text = " ".join(str(arg) for arg in error.args) or type(error).__name__
    if any(sign in text for sign in ("end magic", "Invalid MCAP footer", "Truncated record",
                                     "summary offset")):
        return (f"{path}: the .mcap file is truncated (no footer/summary: the recording was "
                f"not closed, e.g. killed); {REPAIR_HINT.format(bag=path)}")
    if "not indexed" in text:
        return (f"{path}: the ROS 1 bag is not indexed (the recording was not closed); "
                "run `rosbag reindex` on it")
    if "seems to be empty" in text:
        return f"{path}: a storage file of the bag is empty (0 bytes)"
    if "database files are missing" in text:
        return f"{path}: {text} (metadata.yaml lists files that are not there)"
    if "metadata" in text.lower():
        return f"{path}: metadata.yaml is unusable ({text}); {REPAIR_HINT.format(bag=path)}"
    return f"{path}: cannot read the bag: {text}"


def open_bag(path: Path) -> RawBag:
    """Open ``path`` and collect the raw messages of the topics in :data:`ACCEPTED_TYPES`.

    Args:
        path: a rosbag2 directory, its .mcap or .db3 file, or a ROS 1 .bag file.

    Raises:
        BagReadError: the bag cannot be opened, is empty, or records a topic with another type.
    """
    paths, notes = _reader_paths(path)
    is_ros1 = paths[0].suffix == ".bag"
    default = get_typestore(Stores.ROS1_NOETIC if is_ros1 else Stores.ROS2_JAZZY)
    reader_errors = (AnyReaderError, Rosbag1ReaderError, Rosbag2ReaderError, SerdeError,
                     struct.error, ValueError, OSError)
    try:
        with AnyReader(paths, default_typestore=default) as reader:
            wanted = [c for c in reader.connections if c.topic in ACCEPTED_TYPES]
            types = {topic: sorted({c.msgtype for c in wanted if c.topic == topic})
                     for topic in {c.topic for c in wanted}}
            topics = {topic: RawTopic(msgtypes[0]) for topic, msgtypes in types.items()}
            sinks = {id(c): (topics[c.topic].log_time_ns.append, topics[c.topic].raw.append)
                     for c in wanted}
            for connection, log_time_ns, raw in reader.messages(connections=wanted):
                add_time, add_raw = sinks[id(connection)]
                add_time(log_time_ns)
                add_raw(raw)
            typestore = reader.typestore
            total = reader.message_count
    except reader_errors as error:
        raise BagReadError(_explain(path, error)) from None
    if total == 0:
        raise BagReadError(f"{path}: the bag is empty (no messages)")
    for topic, msgtypes in types.items():
        if len(msgtypes) > 1:
            raise BagReadError(f"{path}: {topic} is recorded with several types {msgtypes}")
        if msgtypes[0] not in ACCEPTED_TYPES[topic]:
            raise BagReadError(f"{path}: {topic} has type {msgtypes[0]}, expected "
                               f"{' or '.join(ACCEPTED_TYPES[topic])}")

    def deserialize(raw: bytes, msgtype: str) -> object:
        if is_ros1:
            return typestore.deserialize_ros1(raw, msgtype)
        return typestore.deserialize_cdr(raw, msgtype)

    return RawBag(name=str(path), topics=topics, fielddefs=typestore.fielddefs,
                   deserialize=deserialize, cdr=not is_ros1, notes=notes)
