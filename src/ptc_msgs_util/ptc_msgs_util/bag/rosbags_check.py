"""``ptc bag check`` of a ROS 1 or rosbag2 sqlite3 bag: opened with rosbags and counted.

The suite's own bags (rosbag2 MCAP) are checked record by record by
:mod:`ptc_msgs_util.bag.check`; other bags only as far as rosbags reads them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag1 import ReaderError as Rosbag1ReaderError
from rosbags.rosbag2 import ReaderError as Rosbag2ReaderError

from ptc_msgs_util.bag.check import COMPLETE, INCOMPLETE, UNREADABLE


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
