"""The ``bag check`` library: is a recorded rosbag2 MCAP bag complete, and repairing it.

A recorder killed by SIGKILL leaves an .mcap without footer and summary (readable up to the
last chunk written) and no metadata.yaml.  :func:`check_bag` reads every .mcap of a bag
record by record (chunks opened, CRCs checked, messages counted, not decoded) up to the first
unreadable byte and compares what it read with metadata.yaml (files, storage, message counts
per topic and in all).  The verdict:

* ``complete``: every file read to its footer, with a summary, and metadata.yaml agrees;
* ``incomplete``: all messages intact, but metadata.yaml is missing or wrong, or a file has no
  summary (index);
* ``truncated``: a file ends before its footer;
* ``unreadable``: no storage file, or one that is not MCAP.

:func:`repair_bag` rewrites every truncated or unindexed .mcap into a complete one holding
every readable message, then rebuilds metadata.yaml from the files
(:mod:`ptc_msgs_util.bag.metadata`); originals are renamed to ``<name>.orig``, never deleted.
ROS 1 and sqlite3 bags are only opened with rosbags and counted (:func:`check_with_rosbags`).
:func:`format_report` and :func:`format_rosbags_report` give a report as text.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import InvalidMagic
from mcap.records import Channel, Chunk, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag1 import ReaderError as Rosbag1ReaderError
from rosbags.rosbag2 import ReaderError as Rosbag2ReaderError

from ptc_msgs_util.bag.metadata import (
    METADATA_FILE,
    StorageFile,
    build_metadata,
    load_metadata,
    metadata_counts,
    topic_metadata,
    write_metadata,
)

COMPLETE = "complete"
INCOMPLETE = "incomplete"
TRUNCATED = "truncated"
UNREADABLE = "unreadable"

#: Chunk size of a rewritten .mcap, bytes (rosbag2's default is 768 KiB; rosbags' 1 MiB).
CHUNK_SIZE_BYTES = 1 << 20
_COMPRESSION = {"": CompressionType.NONE, "zstd": CompressionType.ZSTD,
                "lz4": CompressionType.LZ4}


# --- reading an .mcap -----------------------------------------------------------------------
class McapRecords:
    """The records of an .mcap file in order, chunks opened, up to the first unreadable byte.

    Iterating sets ``footer`` (if reached), ``compressions`` (of the chunks) and, if reading
    stopped early, ``error`` (why) and ``stopped_at_byte``.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.footer: Footer | None = None
        self.compressions: set[str] = set()
        self.error: str | None = None
        self.stopped_at_byte: int | None = None

    def __iter__(self) -> Iterator[object]:
        with self.path.open("rb") as stream:
            reader = StreamReader(stream, emit_chunks=True, validate_crcs=True,
                                  record_size_limit=self.path.stat().st_size)
            try:
                for record in reader.records:
                    if isinstance(record, Chunk):
                        self.compressions.add(record.compression)
                        yield from breakup_chunk(record, validate_crc=True)
                    else:
                        if isinstance(record, Footer):
                            self.footer = record
                        yield record
            except Exception as error:  # noqa: BLE001 - any parse failure ends the readable part
                self.stopped_at_byte = stream.tell()
                at_end = self.stopped_at_byte >= self.path.stat().st_size
                self.error = _describe(error, at_end)


def _describe(error: Exception, at_end: bool) -> str:
    """Why reading stopped, for people."""
    if isinstance(error, InvalidMagic):
        return "bad MCAP magic bytes (not an MCAP file, or its closing magic is missing)"
    if at_end:
        return "the file ends before its footer (cut short)"
    return f"unreadable record ({type(error).__module__}.{type(error).__name__}: {error})"


@dataclass
class McapScan:
    """What reading one .mcap file record by record found.

    Attributes:
        message_counts: readable messages per channel id.
        start_ns, end_ns: first and last log time of the readable messages (None if none).
        error: why reading stopped before the footer (None if it did not).
    """

    path: Path
    size_bytes: int
    profile: str | None = None
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    message_counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    compression: str = ""
    has_footer: bool = False
    has_summary: bool = False
    error: str | None = None
    stopped_at_byte: int | None = None

    @property
    def complete(self) -> bool:
        """Read to its footer without a fault."""
        return self.has_footer and self.error is None

    @property
    def topic_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for channel_id, channel in self.channels.items():
            counts[channel.topic] = counts.get(channel.topic, 0) + self.message_counts.get(
                channel_id, 0)
        return counts

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())


def scan_mcap(path: Path) -> McapScan:
    """Read ``path`` record by record (messages are counted, not decoded)."""
    scan = McapScan(path=path, size_bytes=path.stat().st_size)
    records = McapRecords(path)
    for record in records:
        if isinstance(record, Message):
            scan.message_counts[record.channel_id] = scan.message_counts.get(
                record.channel_id, 0) + 1
            scan.start_ns = record.log_time if scan.start_ns is None else min(scan.start_ns,
                                                                              record.log_time)
            scan.end_ns = record.log_time if scan.end_ns is None else max(scan.end_ns,
                                                                          record.log_time)
        elif isinstance(record, Schema):
            scan.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            scan.channels.setdefault(record.id, record)
        elif isinstance(record, Header):
            scan.profile, scan.library = record.profile, record.library
    scan.has_footer = records.footer is not None
    scan.has_summary = bool(records.footer and records.footer.summary_start)
    scan.compression = _one_compression(records.compressions)
    scan.error, scan.stopped_at_byte = records.error, records.stopped_at_byte
    return scan


def _one_compression(used: set[str]) -> str:
    """The chunk compression to rewrite with: the one used, zstd if several, none if none."""
    if len(used) == 1:
        return next(iter(used))
    return "zstd" if used else ""


def _offered_qos(channel: Channel) -> list:
    """A channel's QoS profiles (YAML in its metadata) as metadata.yaml v9 lists them."""
    try:
        profiles = yaml.safe_load(channel.metadata.get("offered_qos_profiles", ""))
    except yaml.YAMLError:
        return []
    return profiles if isinstance(profiles, list) else []


def copy_readable(scan: McapScan, destination: Path) -> int:
    """Write every readable message of ``scan.path`` into a complete .mcap; returns the count."""
    copied = 0
    with destination.open("xb") as stream:
        writer = Writer(stream, chunk_size=CHUNK_SIZE_BYTES,
                        compression=_COMPRESSION.get(scan.compression, CompressionType.ZSTD))
        writer.start(profile=scan.profile or "ros2", library=scan.library or "ptc bag check")
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        for record in McapRecords(scan.path):
            if isinstance(record, Schema) and record.id not in schema_ids:
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding,
                                                               record.data)
            elif isinstance(record, Channel) and record.id not in channel_ids:
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0),
                    record.metadata)
            elif isinstance(record, Message) and record.channel_id in channel_ids:
                writer.add_message(channel_ids[record.channel_id], record.log_time, record.data,
                                   record.publish_time, record.sequence)
                copied += 1
        writer.finish()
    return copied


# --- metadata.yaml --------------------------------------------------------------------------
def metadata_problems(information: dict, scans: list[McapScan]) -> list[str]:
    """Where metadata.yaml disagrees with the readable content of the files."""
    problems = []
    listed = [Path(name).name for name in information.get("relative_file_paths") or []]
    present = [scan.path.name for scan in scans]
    problems += [f"metadata.yaml lists {name}, which is missing" for name in listed
                 if name not in present]
    problems += [f"metadata.yaml does not list {name}" for name in present if name not in listed]
    if information.get("storage_identifier") != "mcap":
        problems.append(f"metadata.yaml says storage {information.get('storage_identifier')!r}, "
                        "the files are mcap")
    readable = _readable_counts(scans)
    recorded = metadata_counts(information)
    for topic in sorted(set(readable) | set(recorded)):
        if readable.get(topic) != recorded.get(topic):
            problems.append(f"{topic}: metadata.yaml says {recorded.get(topic, 'nothing')}, "
                            f"the files hold {readable.get(topic, 'nothing')} readable messages")
    if information.get("message_count") != sum(readable.values()):
        problems.append(f"metadata.yaml says {information.get('message_count')} messages in all, "
                        f"the files hold {sum(readable.values())}")
    return problems


def _readable_counts(scans: list[McapScan]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for scan in scans:
        for topic, count in scan.topic_counts.items():
            counts[topic] = counts.get(topic, 0) + count
    return counts


def _rebuilt_metadata(scans: list[McapScan], previous: dict | None) -> dict:
    """metadata.yaml for the files as they are.

    Type hashes, custom data and distro are kept from ``previous``.
    """
    previous = previous or {}
    hashes = {entry["topic_metadata"]["name"]: entry["topic_metadata"].get(
        "type_description_hash", "")
        for entry in previous.get("topics_with_message_count") or []}
    topics: dict[str, dict] = {}
    for scan in scans:
        for channel in scan.channels.values():
            if channel.topic not in topics:
                schema = scan.schemas.get(channel.schema_id)
                topics[channel.topic] = topic_metadata(
                    channel.topic, schema.name if schema else "", _offered_qos(channel),
                    hashes.get(channel.topic, ""), channel.message_encoding)
    counts = _readable_counts(scans)
    files = [StorageFile(scan.path.name, scan.message_count, scan.start_ns, scan.end_ns)
             for scan in scans]
    return build_metadata([(topics[topic], counts[topic]) for topic in topics], files,
                          previous.get("custom_data"), previous.get("ros_distro"))


# --- the check ------------------------------------------------------------------------------
@dataclass
class BagReport:
    """The state of a rosbag2 MCAP bag."""

    bag: Path
    scans: list[McapScan]
    metadata: dict | None
    metadata_problem: str | None  # why metadata.yaml cannot be used (None if it can)
    problems: list[str]  # what disagrees between metadata.yaml and the files
    verdict: str


def _storage_files(bag: Path, metadata: dict | None) -> list[Path]:
    """The bag's .mcap files: those metadata.yaml lists and those present, by start time."""
    names = {Path(name).name for name in (metadata or {}).get("relative_file_paths") or []
             if name.endswith(".mcap")}
    names |= {path.name for path in bag.glob("*.mcap")}
    return [bag / name for name in sorted(names) if (bag / name).is_file()]


def check_bag(bag: Path) -> BagReport:
    """Scan every .mcap of ``bag`` and compare with its metadata.yaml."""
    metadata, metadata_problem = load_metadata(bag)
    scans = [scan_mcap(path) for path in _storage_files(bag, metadata)]
    scans.sort(key=lambda scan: (scan.start_ns is None, scan.start_ns or 0, scan.path.name))
    problems = metadata_problems(metadata, scans) if metadata is not None else []
    if not scans or any(scan.profile is None for scan in scans):
        verdict = UNREADABLE
    elif not all(scan.complete for scan in scans):
        verdict = TRUNCATED
    elif metadata is None or problems or not all(scan.has_summary for scan in scans):
        verdict = INCOMPLETE
    else:
        verdict = COMPLETE
    return BagReport(bag, scans, metadata, metadata_problem, problems, verdict)


def format_report(report: BagReport) -> str:
    """The report as ``ptc bag check`` prints it: files, metadata.yaml, counts, verdict."""
    lines = [f"bag: {report.bag} (rosbag2, mcap)"]
    if not report.scans:
        lines.append("  no .mcap file")
    for scan in report.scans:
        if scan.profile is None:
            state = f"not an MCAP file ({scan.error})"
        elif scan.complete:
            state = "complete" + ("" if scan.has_summary else ", but without summary (index)")
        else:
            state = (f"stops at byte {scan.stopped_at_byte}: {scan.error} "
                     f"({'footer seen' if scan.has_footer else 'no footer, no summary'})")
        lines.append(f"  {scan.path.name}: {scan.size_bytes} bytes, {scan.message_count} "
                     f"readable messages; {state}")
    lines.append(f"  {METADATA_FILE}: {report.metadata_problem or 'present'}")
    lines += [f"    {problem}" for problem in report.problems]
    readable = _readable_counts(report.scans)
    recorded = metadata_counts(report.metadata) if report.metadata else {}
    if readable or recorded:
        width = max(len(topic) for topic in {*readable, *recorded})
        lines.append(f"  {'topic':<{width}} {'readable':>9} {METADATA_FILE:>14}")
        lines += [f"  {topic:<{width}} {readable.get(topic, 0):>9} {recorded.get(topic, '-'):>14}"
                  for topic in sorted({*readable, *recorded})]
    lines.append(f"verdict: {report.verdict}")
    return "\n".join(lines)


def _backup_name(path: Path) -> Path:
    """The first free ``<name>.orig``, ``<name>.orig2``, ... next to ``path``."""
    candidate, index = path.with_name(path.name + ".orig"), 1
    while candidate.exists():
        index += 1
        candidate = path.with_name(f"{path.name}.orig{index}")
    return candidate


def repair_bag(report: BagReport) -> list[str]:
    """Rewrite truncated or unindexed .mcap files, then rebuild metadata.yaml if it disagrees.

    Returns:
        What was done, one line each.  Originals are renamed, never deleted.
    """
    actions = []
    for scan in report.scans:
        if scan.complete and scan.has_summary:
            continue
        rewritten = scan.path.with_name(scan.path.name + ".repairing")
        rewritten.unlink(missing_ok=True)  # left by an interrupted repair: ours, derived
        copied = copy_readable(scan, rewritten)
        backup = _backup_name(scan.path)
        scan.path.rename(backup)
        rewritten.rename(scan.path)
        actions.append(f"rewrote {scan.path.name} with its {copied} readable messages and a "
                       f"summary (original kept as {backup.name})")
    repaired = check_bag(report.bag)
    if repaired.metadata is None or repaired.problems:
        path = report.bag / METADATA_FILE
        kept = ""
        if path.exists():
            backup = _backup_name(path)
            path.rename(backup)
            kept = f" (original kept as {backup.name})"
        write_metadata(report.bag, _rebuilt_metadata(repaired.scans, report.metadata))
        actions.append(f"rebuilt {METADATA_FILE} from the files{kept}")
    return actions


# --- ROS 1 and sqlite3 bags -----------------------------------------------------------------
@dataclass
class RosbagsReport:
    """A ROS 1 or rosbag2 sqlite3 bag as rosbags reads it.

    Attributes:
        kind: "ROS 1" or "rosbag2".
        readable: messages read per topic.
        indexed: messages per topic as the bag's index (or metadata) says.
        error: why reading failed (None if it did not).
    """

    bag: Path
    kind: str
    readable: dict[str, int]
    indexed: dict[str, int]
    error: str | None
    verdict: str


def check_with_rosbags(path: Path) -> RosbagsReport:
    """Open ``path`` with rosbags and count its messages per topic (complete: as indexed)."""
    kind = "ROS 1" if path.suffix == ".bag" else "rosbag2"
    readable: dict[str, int] = {}
    try:
        with AnyReader([path]) as reader:
            indexed = {topic: info.msgcount for topic, info in reader.topics.items()}
            for connection, _, _ in reader.messages():
                readable[connection.topic] = readable.get(connection.topic, 0) + 1
    except (AnyReaderError, Rosbag1ReaderError, Rosbag2ReaderError, OSError) as error:
        return RosbagsReport(path, kind, readable, {}, str(error), UNREADABLE)
    verdict = COMPLETE if readable == {t: n for t, n in indexed.items() if n} else INCOMPLETE
    return RosbagsReport(path, kind, readable, indexed, None, verdict)


def format_rosbags_report(report: RosbagsReport) -> str:
    """The report as ``ptc bag check`` prints it: per-topic counts (or the error), verdict."""
    lines = [f"bag: {report.bag} ({report.kind}, read with rosbags)"]
    if report.error is not None:
        lines.append(f"  cannot read: {report.error}")
    lines += [f"  {topic}: {report.readable.get(topic, 0)} readable, {count} indexed"
              for topic, count in sorted(report.indexed.items())]
    lines.append(f"verdict: {report.verdict}")
    return "\n".join(lines)
