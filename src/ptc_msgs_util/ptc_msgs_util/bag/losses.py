"""What a recording lacks of the suite's own publishers, and what other publishers added.

Lost messages per topic are the suite's own publisher's (:func:`recording_losses`): from the
recorder's per-publisher accounts (sequence numbers), else published minus recorded where
the publisher's final count is in the bag (``/diagnostics``), else the gaps in the topic's
stamps (with the median step between distinct stamps as the period, a step of n periods is
n - 1 lost messages); never negative.  Other publishers' messages are counted apart.
"""

from __future__ import annotations

import bisect
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.serde import SerdeError

from ptc_msgs_util.bag.source import RawBag, open_bag
from ptc_msgs_util.baxter import (
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_RECORDING_PUBLISHERS,
    TOPIC_RECORDING_SOURCES,
    TOPIC_REFERENCE_SAMPLE,
    TOPIC_REFERENCE_TRAJECTORY,
)
from ptc_msgs_util.gripper import TOPIC_GRIPPER_EVENTS
from ptc_msgs_util.recording_sources import PublisherIndex, RecordingSources, own_log_times
from ptc_msgs_util.status import PUBLISHED_COUNTS


def stamp_gaps(stamps_ns: np.ndarray) -> int:
    """Messages missing from a periodic stamp sequence.

    Losses where a bag has no accounts, and the states a controller left unanswered.  The
    period is the median step between distinct stamps; a step of n periods means n - 1
    messages were lost.

    Args:
        stamps_ns: the stamps (or log times) of one topic, ns, in any order.
    """
    stamps = np.unique(np.asarray(stamps_ns, dtype=np.int64))
    if stamps.size < 3:
        return 0
    steps = np.diff(stamps)
    periods = np.rint(steps / np.median(steps)).astype(np.int64)
    return int(np.maximum(periods - 1, 0).sum())


#: The suite node that publishes each stream topic: the losses analysis reports are its.
OWN_PUBLISHERS = {TOPIC_JOINT_STATES: "/baxter_sim", TOPIC_JOINT_COMMAND: "/pt_controller",
                  TOPIC_REFERENCE_SAMPLE: "/pt_controller",
                  TOPIC_CONTROLLER_DIAGNOSTICS: "/pt_controller"}


#: Whose messages of each topic a run's analysis reads: the suite's own nodes (a
#: stranger's well-formed message is left out, where the recording says who sent it).
OWN_SOURCES = {**{topic: (node,) for topic, node in OWN_PUBLISHERS.items()},
               TOPIC_REFERENCE_TRAJECTORY: ("/pick_and_place",),
               TOPIC_GRIPPER_EVENTS: ("/pick_and_place",),
               TOPIC_DIAGNOSTICS: ("/baxter_sim", "/pt_controller", "/recorder", "/live_view",
                                   "/pick_and_place")}


def leave_out_strangers(bag: RawBag) -> dict[str, int]:
    """Drop other publishers' messages of :data:`OWN_SOURCES`'s topics from ``bag``.

    By the recorder's index of who sent each message (``/ptc/recording/publishers``) and
    its accounts' node names; a bag without them (older, or not the suite's) is left as it
    is.  Returns per topic how many messages were left out.
    """
    sources = recording_sources(bag)
    chunks = bag.messages(TOPIC_RECORDING_PUBLISHERS)
    if sources is None or chunks is None:
        return {}
    texts = []
    for raw in chunks.raw:
        try:
            texts.append(bag.deserialize(raw, chunks.msgtype).data)
        except (ValueError, TypeError, struct.error, SerdeError):
            continue
    index = PublisherIndex.from_chunks(texts)
    left_out = {}
    for topic, nodes in OWN_SOURCES.items():
        recorded = bag.messages(topic)
        decided = own_log_times(index, sources, topic, nodes)
        if recorded is None or decided is None:
            continue
        times, keep = decided
        kept = [i for i, t in enumerate(recorded.log_time_ns) if (t in times) == keep]
        if len(kept) < len(recorded.raw):
            left_out[topic] = len(recorded.raw) - len(kept)
            recorded.raw = [recorded.raw[i] for i in kept]
            recorded.log_time_ns = [recorded.log_time_ns[i] for i in kept]
    return left_out


#: Topics whose publisher's final count is one per message (the batched ones are not).
_COUNTED_PER_MESSAGE = (TOPIC_JOINT_STATES, TOPIC_JOINT_COMMAND)


def recording_sources(bag: RawBag) -> RecordingSources | None:
    """The recorder's newest per-publisher accounts in the bag (None: the bag has none)."""
    newest = _newest_sources(bag)
    return newest[0] if newest is not None else None


def _newest_sources(bag: RawBag) -> tuple[RecordingSources, int] | None:
    """The newest readable accounts and their log time, ns (None: the bag has none)."""
    recorded = bag.messages(TOPIC_RECORDING_SOURCES)
    if recorded is None:
        return None
    for raw, log_time_ns in zip(reversed(recorded.raw), reversed(recorded.log_time_ns),
                                strict=True):
        try:
            return (RecordingSources.from_json(bag.deserialize(raw, recorded.msgtype).data),
                    log_time_ns)
        except (ValueError, TypeError, struct.error, SerdeError):
            continue
    return None


def _recorded_after(bag: RawBag, topic: str, log_time_ns: int) -> int:
    """How many of ``topic``'s messages the bag logged after ``log_time_ns``."""
    recorded = bag.messages(topic)
    if recorded is None:
        return 0
    return len(recorded.log_time_ns) - bisect.bisect_right(recorded.log_time_ns, log_time_ns)


@dataclass
class Losses:
    """What a recording lacks of the suite's own publishers, and what others added.

    Attributes:
        lost: topic -> messages of the suite's publisher (OWN_PUBLISHERS) the recording
            lacks, never negative.
        foreign: topic -> other publisher (node name) -> messages of it recorded.
        source: how they were counted.
    """

    lost: dict[str, int]
    foreign: dict[str, dict[str, int]]
    source: str


def recording_losses(bag: RawBag, stamped: Mapping[str, np.ndarray], loop: dict,
                     notes: list[str]) -> Losses:
    """Losses per publisher (:class:`Losses`) of the topics in ``stamped``.

    With the recorder's accounts (``/ptc/recording/sources``): each publisher's own sequence
    numbers say what it lost (:meth:`PublisherAccount.lost`; for states and commands the
    tail after the last recorded one too, from the publisher's final count on
    /diagnostics), and other publishers' messages are counted apart.  Without (an older
    bag, another recorder's): published minus recorded where the publisher's final count is
    in the bag, else the gaps in the stamps, never below zero; a bag that holds more than
    was published says so in ``notes`` (other publishers, or a count older than the end).
    """
    newest = _newest_sources(bag)
    sources, sources_log_time_ns = newest if newest is not None else (None, 0)
    lost: dict[str, int] = {}
    foreign: dict[str, dict[str, int]] = {}
    for topic, stamps in stamped.items():
        reporter, key = PUBLISHED_COUNTS.get(topic, ("", ""))
        published = loop.get(reporter, {}).get(key)
        published = int(published) if published is not None and str(published).isdigit() \
            else None
        own, others = (sources.own_and_foreign(topic, OWN_PUBLISHERS.get(topic, ""))
                       if sources is not None and topic in sources.topics else (None, {}))
        if others:
            foreign[topic] = others
        if own is not None and own.lost() is not None:
            # A recording that ended without its final accounts (a killed recorder, then
            # repaired) logged messages after its newest accounts: they are the own
            # publisher's where those accounts saw no other (else they cannot be told apart).
            after = _recorded_after(bag, topic, sources_log_time_ns)
            if after and others:
                notes.append(f"{topic}: {after} messages recorded after the recorder's last "
                             "accounts, with other publishers on the topic: not counted as "
                             "the suite's own")
            own_recorded_after = 0 if others else after
            counted = published if topic in _COUNTED_PER_MESSAGE else None
            if counted is not None:
                counted = max(0, counted - own_recorded_after)
            lost[topic] = own.lost(counted)
        elif published is not None:
            lost[topic] = max(0, published - int(stamps.size))
            if stamps.size > published:
                notes.append(f"{topic}: {stamps.size} messages recorded, {published} published "
                             f"by {reporter.split(':')[0]}: the bag holds other publishers' "
                             "messages too (or the count is older than the recording's end)")
        else:
            lost[topic] = stamp_gaps(stamps)
    source = ("the recorder's per-publisher accounts" if sources is not None else
              "published counts and stamp gaps (no per-publisher accounts in the bag)")
    return Losses(lost, foreign, source)


def publisher_accounts(path: str | Path) -> RecordingSources | None:
    """The recorder's per-publisher accounts of a bag (None: it has none).

    Raises:
        BagReadError: the bag cannot be opened.
    """
    return recording_sources(open_bag(Path(path)))
