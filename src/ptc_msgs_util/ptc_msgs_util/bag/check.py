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
The files are read by :mod:`ptc_msgs_util.bag.mcap_records`; ROS 1 and sqlite3 bags are
only opened with rosbags and counted (:mod:`ptc_msgs_util.bag.rosbags_check`).
:func:`format_report` gives a report as text.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.records import Channel

from ptc_msgs_util.bag.mcap_records import McapScan, copy_readable, scan_mcap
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


def _offered_qos(channel: Channel) -> list:
    """A channel's QoS profiles (YAML in its metadata) as metadata.yaml v9 lists them."""
    try:
        profiles = yaml.safe_load(channel.metadata.get("offered_qos_profiles", ""))
    except yaml.YAMLError:
        return []
    return profiles if isinstance(profiles, list) else []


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
