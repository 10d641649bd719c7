"""An .mcap read record by record, up to its first unreadable byte (``ptc bag check``).

:class:`McapRecords` yields the records of a file in order, chunks opened and CRCs checked;
:func:`scan_mcap` counts what it holds (messages per channel, not decoded; footer, summary,
why reading stopped); :func:`copy_readable` writes its readable messages into a complete
.mcap (the repair of :mod:`ptc_msgs_util.bag.check`).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import InvalidMagic
from mcap.records import Channel, Chunk, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

#: Chunk size of a rewritten .mcap, bytes (rosbag2's default is 768 KiB; rosbags' 1 MiB).
CHUNK_SIZE_BYTES = 1 << 20
_COMPRESSION = {"": CompressionType.NONE, "zstd": CompressionType.ZSTD,
                "lz4": CompressionType.LZ4}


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

