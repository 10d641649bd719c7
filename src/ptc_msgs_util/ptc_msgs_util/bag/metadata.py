"""rosbag2 ``metadata.yaml`` (version 9): the one builder, and reading and writing the file.

A rosbag2 bag is a directory of storage files and ``metadata.yaml``, whose
``rosbag2_bagfile_information`` describes them: the storage (here ``mcap``); the files, each
with its first log time (``starting_time``), the span to its last (``duration``) and its
message count, and the same for the whole bag; per topic its ``topic_metadata`` (name, type,
serialization format, offered QoS profiles, type description hash) and message count; the
compression (none: MCAP compresses its own chunks), custom data and the ROS distribution.
``ros2 bag info``/``play`` and rosbags read it.  Times are integer nanoseconds.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

METADATA_FILE = "metadata.yaml"
#: The rosbag2 metadata version written (ROS 2 Jazzy's).
METADATA_VERSION = 9
#: The ROS distribution written when nothing else says.
DEFAULT_ROS_DISTRO = "jazzy"


@dataclass(frozen=True)
class StorageFile:
    """One storage file of a bag, as metadata.yaml lists it.

    Attributes:
        name: its name, relative to the bag directory.
        start_ns, end_ns: the first and last log time of its messages (None if it has none).
    """

    name: str
    message_count: int
    start_ns: int | None
    end_ns: int | None


def topic_metadata(name: str, msgtype: str, offered_qos_profiles: list,
                   type_description_hash: str = "", serialization_format: str = "cdr") -> dict:
    """A topic's ``topic_metadata`` entry."""
    return {"name": name, "type": msgtype, "serialization_format": serialization_format,
            "offered_qos_profiles": offered_qos_profiles,
            "type_description_hash": type_description_hash}


def build_metadata(topics: Iterable[tuple[dict, int]], files: Sequence[StorageFile],
                   custom_data: dict | None = None, ros_distro: str | None = None) -> dict:
    """The metadata.yaml content of an MCAP bag.

    Args:
        topics: per topic, its :func:`topic_metadata` and message count.
        files: the storage files, in order.
        custom_data: string -> string, kept from an earlier metadata.yaml (none by default).
        ros_distro: the distribution; :data:`DEFAULT_ROS_DISTRO` by default.
    """
    start, duration = _span(files)
    return {"rosbag2_bagfile_information": {
        "version": METADATA_VERSION, "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(file.message_count for file in files),
        "topics_with_message_count": [
            {"topic_metadata": metadata, "message_count": count} for metadata, count in topics],
        "compression_format": "", "compression_mode": "",
        "relative_file_paths": [file.name for file in files],
        "files": [{"path": file.name,
                   "starting_time": {"nanoseconds_since_epoch": _span([file])[0]},
                   "duration": {"nanoseconds": _span([file])[1]},
                   "message_count": file.message_count} for file in files],
        "custom_data": custom_data or {},
        "ros_distro": ros_distro or DEFAULT_ROS_DISTRO}}


def _span(files: Sequence[StorageFile]) -> tuple[int, int]:
    """The first log time of ``files`` and the span to the last, ns ((0, 0) if no message)."""
    times = [t for file in files for t in (file.start_ns, file.end_ns) if t is not None]
    return (min(times), max(times) - min(times)) if times else (0, 0)


#: libyaml's safe dumper where PyYAML has it (the same text, a quarter of the time: the
#: recorder rewrites metadata.yaml every second, ~40 ms a time with the pure-Python one).
_SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def write_metadata(bag: Path, metadata: dict) -> None:
    """Write ``bag``/metadata.yaml atomically (a reader never sees half a file)."""
    temporary = bag / f"{METADATA_FILE}.tmp"
    temporary.write_text(yaml.dump(metadata, Dumper=_SAFE_DUMPER, sort_keys=False),
                         encoding="utf-8")
    os.replace(temporary, bag / METADATA_FILE)


def load_metadata(bag: Path) -> tuple[dict | None, str | None]:
    """The ``rosbag2_bagfile_information`` of ``bag``/metadata.yaml, or None and why not."""
    path = bag / METADATA_FILE
    if not path.exists():
        return None, "missing"
    try:
        information = yaml.safe_load(path.read_text(encoding="utf-8"))[
            "rosbag2_bagfile_information"]
        metadata_counts(information)
    except (yaml.YAMLError, TypeError, KeyError, ValueError, AttributeError) as error:
        return None, f"unusable ({type(error).__name__}: {error})"
    return information, None


def metadata_counts(information: dict) -> dict[str, int]:
    """Topic -> message count, as ``rosbag2_bagfile_information`` says."""
    return {entry["topic_metadata"]["name"]: int(entry["message_count"])
            for entry in information.get("topics_with_message_count") or []}
