"""``ptc bag check BAG [--repair]``: say whether a recorded bag is complete, and repair it.

A recorder killed by SIGKILL leaves an .mcap without footer and summary (readable up to the
last chunk written) and no metadata.yaml; the check reads every .mcap record by record,
compares with metadata.yaml, and the repair rewrites what can be rewritten, keeping every
readable message and the originals.  See ``ptc bag check --help``.
"""

from __future__ import annotations

import argparse
import sys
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
EXIT_CODES = {COMPLETE: 0, INCOMPLETE: 1, TRUNCATED: 1, UNREADABLE: 2}

#: Chunk size of a rewritten .mcap, bytes (rosbag2's default is 768 KiB; rosbags' 1 MiB).
CHUNK_SIZE_BYTES = 1 << 20
CHECK_DESCRIPTION = """\
For a rosbag2 MCAP bag (the suite's layout) read every .mcap record by record and report:
whether the file ends with its footer and summary, the readable messages per topic, and
whether metadata.yaml is there and agrees (files, topics, message counts).  Verdict:

  complete    every file read to its footer, with a summary, and metadata.yaml agrees
  incomplete  all messages intact, but metadata.yaml is missing or wrong, or a file has
              no summary (index)
  truncated   a file ends before its footer (a recorder killed by SIGKILL: everything up
              to the last chunk written is still readable)
  unreadable  no storage file, or one that is not MCAP

--repair rewrites every truncated or unindexed .mcap into a complete one holding every
readable message and rebuilds metadata.yaml from the files.  Nothing is deleted: the
originals are kept as <name>.orig.  ROS 1 and sqlite3 bags are only opened with rosbags and
counted (repair those with `rosbag reindex` / `ros2 bag reindex`).

Exit status: 0 complete (after the repair, if asked), 1 incomplete or truncated,
2 unreadable.
"""
_COMPRESSION = {"": CompressionType.NONE, "zstd": CompressionType.ZSTD,
                "lz4": CompressionType.LZ4}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    commands = parser.add_subparsers(dest="bag_command", metavar="BAG_COMMAND", required=True)
    check = commands.add_parser("check", help="say whether a bag is complete; --repair fixes it",
                                description=CHECK_DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    check.add_argument("bag", metavar="BAG", help="rosbag2 directory (or ROS 1 .bag file)")
    check.add_argument("--repair", action="store_true",
                       help="rewrite truncated .mcap files and rebuild metadata.yaml "
                            "(originals kept as *.orig)")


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
    """metadata.yaml for the files as they are (type hashes, custom data and distro kept from
    ``previous``)."""
    previous = previous or {}
    hashes = {entry["topic_metadata"]["name"]: entry["topic_metadata"].get(
        "type_description_hash", "")
        for entry in previous.get("topics_with_message_count") or []}
    topics: dict[str, dict] = {}
    counts: dict[str, int] = {}
    for scan in scans:
        for channel_id, channel in scan.channels.items():
            if channel.topic not in topics:
                schema = scan.schemas.get(channel.schema_id)
                topics[channel.topic] = topic_metadata(
                    channel.topic, schema.name if schema else "", _offered_qos(channel),
                    hashes.get(channel.topic, ""), channel.message_encoding)
            counts[channel.topic] = counts.get(channel.topic, 0) + scan.message_counts.get(
                channel_id, 0)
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


def _print_report(report: BagReport) -> None:
    print(f"bag: {report.bag} (rosbag2, mcap)")
    if not report.scans:
        print("  no .mcap file")
    for scan in report.scans:
        if scan.profile is None:
            state = f"not an MCAP file ({scan.error})"
        elif scan.complete:
            state = "complete" + ("" if scan.has_summary else ", but without summary (index)")
        else:
            state = (f"stops at byte {scan.stopped_at_byte}: {scan.error} "
                     f"({'footer seen' if scan.has_footer else 'no footer, no summary'})")
        print(f"  {scan.path.name}: {scan.size_bytes} bytes, {scan.message_count} readable "
              f"messages; {state}")
    print(f"  {METADATA_FILE}: {report.metadata_problem or 'present'}")
    for problem in report.problems:
        print(f"    {problem}")
    readable = _readable_counts(report.scans)
    recorded = metadata_counts(report.metadata) if report.metadata else {}
    if readable or recorded:
        width = max(len(topic) for topic in {*readable, *recorded})
        print(f"  {'topic':<{width}} {'readable':>9} {METADATA_FILE:>14}")
        for topic in sorted({*readable, *recorded}):
            print(f"  {topic:<{width}} {readable.get(topic, 0):>9} "
                  f"{recorded.get(topic, '-'):>14}")
    print(f"verdict: {report.verdict}")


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


def _check_with_rosbags(path: Path, repair: bool) -> int:
    """ROS 1 and sqlite3 bags: open with rosbags and count the messages per topic."""
    print(f"bag: {path} ({'ROS 1' if path.suffix == '.bag' else 'rosbag2'}, read with rosbags)")
    readable: dict[str, int] = {}
    try:
        with AnyReader([path]) as reader:
            indexed = {topic: info.msgcount for topic, info in reader.topics.items()}
            for connection, _, _ in reader.messages():
                readable[connection.topic] = readable.get(connection.topic, 0) + 1
    except (AnyReaderError, Rosbag1ReaderError, Rosbag2ReaderError, OSError) as error:
        print(f"  cannot read: {error}")
        print(f"verdict: {UNREADABLE}")
        if repair:
            print("  --repair handles rosbag2 MCAP bags only (ROS 1: `rosbag reindex`)")
        return EXIT_CODES[UNREADABLE]
    for topic in sorted(indexed):
        print(f"  {topic}: {readable.get(topic, 0)} readable, {indexed[topic]} indexed")
    verdict = COMPLETE if readable == {t: n for t, n in indexed.items() if n} else INCOMPLETE
    print(f"verdict: {verdict}")
    if repair and verdict != COMPLETE:
        print("  --repair handles rosbag2 MCAP bags only (ROS 1: `rosbag reindex`)")
    return EXIT_CODES[verdict]


def run(args: argparse.Namespace) -> int:
    path = Path(args.bag)
    if not path.exists():
        print(f"ptc bag check: error: {path}: no such bag", file=sys.stderr)
        return 2
    if path.is_file() and path.suffix == ".mcap":
        path = path.parent
    if path.is_file() or (not any(path.glob("*.mcap")) and any(path.glob("*.db3"))):
        return _check_with_rosbags(path, args.repair)
    report = check_bag(path)
    _print_report(report)
    if not args.repair or report.verdict == COMPLETE:
        return EXIT_CODES[report.verdict]
    if report.verdict == UNREADABLE:
        print("nothing to repair from: no readable .mcap file", file=sys.stderr)
        return EXIT_CODES[UNREADABLE]
    for action in repair_bag(report):
        print(f"repair: {action}")
    repaired = check_bag(path)
    _print_report(repaired)
    return EXIT_CODES[repaired.verdict]
