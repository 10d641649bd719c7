"""Who published what a recording holds: per topic and publisher, counts and losses (pure).

A topic can have several publishers: the suite's own (the robot's states, the controller's
commands) and others (a user's tool, a left-over node, a flood).  The recorder takes each
message with its publisher's GID and the publisher's own sequence number (1, 2, 3, ... per
publisher, :mod:`ptc_msgs_util.ros.publisher_take`) and keeps one :class:`PublisherAccount`
per (topic, publisher): how many it recorded, the first and last sequence numbers, and the
numbers it never got (``gaps``: lost while matched).  A publisher's loss is therefore its own,
never another's messages subtracted from it, and never negative:

- ``missed_at_start = first_sequence - 1``: published before the recorder matched it;
- ``gaps``: lost in between;
- after the last one recorded: ``published - last_sequence`` where the publisher's final
  count is known (the suite's nodes report theirs on /diagnostics), else unknown.

The accounts go into the bag (``/ptc/recording/sources``, JSON) every second and at the
end, so a recording killed mid-run keeps them up to its last second.

Which publisher sent each message is in the bag too (:class:`PublisherIndex`,
``/ptc/recording/publishers``): per topic, the log times of every publisher's messages but
the first publisher's (usually the suite's own, so the index holds only the strangers').  An
analysis then reads the suite's own messages only (:func:`own_log_times`): a stranger's
well-formed joint state never becomes a row of the run.  No ROS here.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field

from ptc_msgs_util.errors import RecordedMessageError


@dataclass
class PublisherAccount:
    """What the recorder got from one publisher on one topic.

    Attributes:
        node: the publisher's node, as the graph names it (None: not named yet).
        recorded: messages recorded.
        first_sequence, last_sequence: the publisher's numbers of the first and last
            recorded (None: the middleware gave none).
        gaps: numbers skipped between them: messages lost while matched.
    """

    node: str | None = None
    recorded: int = 0
    first_sequence: int | None = None
    last_sequence: int | None = None
    gaps: int = 0

    def add(self, sequence: int) -> None:
        """One message recorded, with the publisher's sequence number (<= 0: none)."""
        self.recorded += 1
        if sequence <= 0:
            return
        if self.last_sequence is None:
            self.first_sequence = self.last_sequence = sequence
        elif sequence > self.last_sequence:
            self.gaps += sequence - self.last_sequence - 1
            self.last_sequence = sequence
        else:  # older than the last (a reliable reader never delivers that): fills a gap
            self.gaps = max(0, self.gaps - 1)
            self.first_sequence = min(self.first_sequence, sequence)

    @property
    def missed_at_start(self) -> int | None:
        """Messages it published before the recording got its first (None: unknown)."""
        return None if self.first_sequence is None else self.first_sequence - 1

    def lost(self, published: int | None = None) -> int | None:
        """Its messages the recording lacks, >= 0 (None without sequence numbers).

        ``published``: its final count, if known (the tail after the last recorded).
        """
        if self.first_sequence is None:
            return None
        tail = max(0, published - self.last_sequence) if published is not None else 0
        return self.missed_at_start + self.gaps + tail


@dataclass
class RecordingSources:
    """Every (topic, publisher) of a recording: topic -> publisher GID (hex) -> account."""

    topics: dict[str, dict[str, PublisherAccount]] = field(default_factory=dict)

    def account(self, topic: str, gid: str) -> PublisherAccount:
        return self.topics.setdefault(topic, {}).setdefault(gid, PublisherAccount())

    def unnamed(self) -> list[tuple[str, str]]:
        """(topic, GID) of the publishers the graph has not named yet."""
        return [(topic, gid) for topic, accounts in self.topics.items()
                for gid, account in accounts.items() if account.node is None]

    def to_json(self) -> str:
        return json.dumps({topic: {gid: asdict(account) for gid, account in accounts.items()}
                           for topic, accounts in self.topics.items()}, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> RecordingSources:
        """Parsed back; a malformed text raises RecordedMessageError."""
        try:
            data = json.loads(text)
            return cls({topic: {gid: PublisherAccount(**account)
                                for gid, account in accounts.items()}
                        for topic, accounts in data.items()})
        except (json.JSONDecodeError, TypeError, AttributeError) as error:
            raise RecordedMessageError(f"not a recording's sources: {error}") from None

    def own_and_foreign(self, topic: str, own_node: str) -> tuple[PublisherAccount | None,
                                                                   dict[str, int]]:
        """The account of ``own_node``'s publisher on ``topic`` and the others' counts.

        Several publishers of that node name (one left over from an earlier run, say): the
        one with most messages is the own one, the others count as foreign.  Foreign ones
        are keyed by node name (``publisher <gid>`` where unnamed).
        """
        accounts = self.topics.get(topic, {})
        own_gid = max((gid for gid, account in accounts.items() if account.node == own_node),
                      key=lambda gid: accounts[gid].recorded, default=None)
        foreign: dict[str, int] = {}
        for gid, account in accounts.items():
            if gid != own_gid:
                name = account.node or f"publisher {gid}"
                foreign[name] = foreign.get(name, 0) + account.recorded
        return (accounts[own_gid] if own_gid is not None else None), foreign


@dataclass
class PublisherIndex:
    """Per topic: the first publisher seen (not indexed), the others' messages' log times.

    The recorder adds every message (:meth:`add`) and writes what is new every second
    (:meth:`take_new`, a JSON chunk); an analysis joins the chunks (:meth:`from_chunks`).
    """

    unindexed: dict[str, str] = field(default_factory=dict)
    log_times: dict[str, dict[str, list[int]]] = field(default_factory=dict)
    _new: dict[str, dict[str, list[int]]] = field(default_factory=dict)

    def add(self, topic: str, gid: str, log_time_ns: int) -> None:
        first = self.unindexed.setdefault(topic, gid)
        if gid != first:
            self._new.setdefault(topic, {}).setdefault(gid, []).append(int(log_time_ns))

    def take_new(self) -> str:
        """The chunk of what was added since the last call, as JSON (then forgotten here)."""
        chunk = json.dumps({"unindexed": self.unindexed, "log_times": self._new})
        self._new = {}
        return chunk

    @classmethod
    def from_chunks(cls, chunks: Iterable[str]) -> PublisherIndex:
        """The index of a bag's chunks, in order (malformed ones are skipped)."""
        index = cls()
        for text in chunks:
            try:
                chunk = json.loads(text)
                unindexed, new = dict(chunk["unindexed"]), dict(chunk["log_times"])
            except (json.JSONDecodeError, TypeError, KeyError, ValueError):
                continue
            index.unindexed.update({str(t): str(g) for t, g in unindexed.items()})
            for topic, by_gid in new.items():
                if isinstance(by_gid, dict):
                    for gid, times in by_gid.items():
                        index.log_times.setdefault(topic, {}).setdefault(gid, []).extend(
                            int(t) for t in times if isinstance(t, int))
        return index


def own_log_times(index: PublisherIndex, sources: RecordingSources, topic: str,
                  own_nodes: Iterable[str]) -> tuple[set[int], bool] | None:
    """Which of ``topic``'s messages are the suite's own (its publishers are ``own_nodes``).

    Returns (log times, keep): with ``keep`` True, the own messages are exactly those log
    times; with False, every message but those.  None where there is nothing to tell apart:
    the topic has no accounts, every publisher is the suite's, or none is (a real robot's
    states through a bridge: every message kept, as without an index).
    """
    accounts = sources.topics.get(topic)
    first = index.unindexed.get(topic)
    if not accounts or first is None:
        return None
    own = {gid for gid, account in accounts.items() if account.node in set(own_nodes)}
    if not own or own >= set(accounts):
        return None
    indexed = index.log_times.get(topic, {})
    if first in own:  # the usual case: only strangers indexed, their messages left out
        return {t for gid, times in indexed.items() if gid not in own for t in times}, False
    return {t for gid, times in indexed.items() if gid in own for t in times}, True


def format_accounts(sources: RecordingSources) -> list[str]:
    """A table: per topic and publisher, messages recorded and lost (``ptc bag check``)."""
    rows = [(topic, account.node or f"publisher {gid}", account)
            for topic, accounts in sorted(sources.topics.items())
            for gid, account in sorted(accounts.items(), key=lambda kv: -kv[1].recorded)]
    if not rows:
        return []
    width = max(len(topic) for topic, _, _ in rows)
    node_width = max(len(node) for _, node, _ in rows)
    lines = [f"{'topic':<{width}} {'publisher':<{node_width}} {'recorded':>9} "
             f"{'before':>7} {'gaps':>6}"]
    for topic, node, account in rows:
        before = account.missed_at_start
        known = before is not None
        lines.append(f"{topic:<{width}} {node:<{node_width}} {account.recorded:>9} "
                     f"{before if known else 'n/a':>7} {account.gaps if known else 'n/a':>6}")
    return lines


def format_losses(lost: dict[str, int], foreign: dict[str, dict[str, int]]) -> str:
    """One line: the suite's own publishers' losses, then what other publishers added."""
    text = "lost of the suite's publishers: " + (
        ", ".join(f"{topic} {count}" for topic, count in lost.items()) or "nothing counted")
    if foreign:
        text += "; recorded from other publishers: " + "; ".join(
            f"{topic} " + ", ".join(f"{node} {count}" for node, count in nodes.items())
            for topic, nodes in foreign.items())
    return text
