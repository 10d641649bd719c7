"""Bulk decoding of one topic's raw messages, layout by layout, with numpy.

Decoding every message into a Python object costs a fixed amount per message, whatever its
size.  Instead the messages of a topic that share a layout (the same length and the same
structure bytes: encapsulation, every length and count, every string, so the same names and
array sizes) are decoded at once: the first of them is walked field by field
(:func:`ptc_msgs_util.cdr.walk`) to find where each number lies, the group's messages are
stacked into one (n, length) byte array, and each numeric field is read out of its columns as
a numpy view of its dtype.  Padding bytes may differ inside a group; they are never read.
The first message of each group is also deserialised (rosbags) for its strings.

A topic with more distinct layouts per message length than :data:`MAX_LAYOUTS_PER_LENGTH`
(names changing all the time) has the rest decoded one by one.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

import numpy as np
from rosbags.serde import SerdeError

from ptc_msgs_util.bag.source import BagReadError, RawBag
from ptc_msgs_util.cdr import Layout, walk

#: Distinct layouts decoded in bulk per message length; beyond, messages go one by one.
MAX_LAYOUTS_PER_LENGTH = 16


@dataclass
class Group:
    """Messages of one topic sharing a layout.

    Attributes:
        rows: their indices in the topic's log-time order.
        message: the first of them, deserialized; its strings (names) hold for all.
        fields: numeric field path -> values, (n,) for scalars, (n, count) for arrays.
    """

    rows: np.ndarray
    message: object
    fields: dict[str, np.ndarray]


@dataclass
class Skipped:
    """Messages an analysis left out, per topic and kind, with the first reason of each.

    Analysis skips what the nodes would reject (undecodable bytes, wrong lengths, unknown or
    duplicate names, non-finite values) instead of stopping, and says so in its notes.
    """

    counts: dict[str, dict[str, int]] = field(default_factory=dict)
    examples: dict[tuple[str, str], str] = field(default_factory=dict)

    def add(self, topic: str, kind: str, count: int, reason: str) -> None:
        if count <= 0:
            return
        by_kind = self.counts.setdefault(topic, {})
        by_kind[kind] = by_kind.get(kind, 0) + int(count)
        self.examples.setdefault((topic, kind), reason)

    def add_error(self, topic: str, kind: str, count: int, error: BagReadError) -> None:
        """As :meth:`add`, the reason taken from ``error`` (without its "bag: topic: ")."""
        self.add(topic, kind, count, str(error).split(": ", 2)[-1])

    def notes(self) -> list[str]:
        """One sentence per topic and kind."""
        return [f"skipped {count} messages on {topic}: {kind} (e.g. {self.examples[topic, kind]})"
                for topic, by_kind in self.counts.items() for kind, count in by_kind.items()]


def _group(rows: np.ndarray, block: np.ndarray, layout: Layout, message: object) -> Group:
    fields = {}
    for path, leaf in layout.leaves.items():
        values = np.ascontiguousarray(block[:, leaf.offset:leaf.end]).view(leaf.dtype)
        fields[path] = values[:, 0] if leaf.scalar else values
    return Group(rows, message, fields)


def _first_or_skip(bag: RawBag, topic: str, row: int,
                   skipped: Skipped | None) -> tuple[Layout, object] | None:
    """:func:`_first_of`; an undecodable message counted in ``skipped`` (None), if given."""
    try:
        return _first_of(bag, topic, row)
    except BagReadError as error:
        if skipped is None:
            raise
        skipped.add_error(topic, "undecodable", 1, error)
        return None


def _first_of(bag: RawBag, topic: str, row: int) -> tuple[Layout, object]:
    """Layout and decoded message of message ``row`` of ``topic``."""
    recorded = bag.topics[topic]
    raw = recorded.raw[row]
    try:
        return (walk(bag.fielddefs, recorded.msgtype, raw, bag.cdr),
                bag.deserialize(raw, recorded.msgtype))
    except (ValueError, KeyError, struct.error, SerdeError) as error:
        raise BagReadError(f"{bag.name}: {topic}: message {row} cannot be decoded "
                           f"({error})") from None


def decode_topic(bag: RawBag, topic: str, skipped: Skipped | None = None) -> list[Group]:
    """Decode every message of ``topic`` in bulk, layout by layout.

    Args:
        bag: the bag.
        topic: the topic.
        skipped: where to count messages that cannot be decoded (None: they are an error).

    Returns:
        The groups; together their rows are every decodable message of the topic once.

    Raises:
        BagReadError: a message is not of the topic's type, and ``skipped`` is None.
    """
    raws = bag.topics[topic].raw
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=len(raws))
    groups: list[Group] = []
    for length in np.unique(lengths).tolist():
        pending = np.flatnonzero(lengths == length)
        block = np.frombuffer(b"".join([raws[i] for i in pending]),
                              dtype=np.uint8).reshape(pending.size, length)
        for _ in range(MAX_LAYOUTS_PER_LENGTH):
            if not pending.size:
                break
            first = _first_or_skip(bag, topic, int(pending[0]), skipped)
            if first is None:
                pending, block = pending[1:], block[1:]
                continue
            layout, message = first
            structure = layout.structure()
            same = (block[:, structure] == block[0, structure]).all(axis=1)
            groups.append(_group(pending[same], block[same], layout, message))
            pending, block = pending[~same], block[~same]
        for index, row in enumerate(pending.tolist()):  # too many layouts: one by one
            first = _first_or_skip(bag, topic, row, skipped)
            if first is not None:
                groups.append(_group(pending[index:index + 1], block[index:index + 1], *first))
    return groups
