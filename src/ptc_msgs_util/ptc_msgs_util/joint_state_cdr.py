"""``sensor_msgs/JointState`` to and from CDR bytes without building Python messages.

The 1 kHz loop exchanges JointState messages; letting rclpy convert each one to and from a
Python object (17 strings, three arrays) costs ~90 us of a round trip at the median and
~200 us at the 99th percentile on this machine (measured: 290/600 us vs 200/410 us for a
bare echo).  So the loop's publishers write serialised bytes from a template and its
subscriptions take raw bytes and read the arrays in place.

Layout (ROS 2 CDR, little endian, XCDR1; alignment relative to the byte after the 4-byte
encapsulation header): int32 sec, uint32 nanosec, string frame_id, sequence<string> name,
then position, velocity, effort as uint32 count + (8-aligned, only if count > 0) doubles.
Padding bytes carry no meaning and are ignored when reading.  Pure Python, no ROS import.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

ENCAPSULATION_CDR_LE = b"\x00\x01\x00\x00"
_HEADER = 4  # encapsulation bytes before the payload
_UINT32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
NANOSECONDS = 1_000_000_000


class JointStateCdrError(ValueError):
    """Bytes that are not a well-formed little-endian CDR sensor_msgs/JointState."""


def _pad(offset: int, alignment: int) -> int:
    """Bytes of padding before a field of ``alignment`` at payload ``offset``."""
    return (-offset) % alignment


def encode_joint_state(stamp_ns: int, names: Sequence[str], position: Sequence[float] = (),
                       velocity: Sequence[float] = (), effort: Sequence[float] = (),
                       frame_id: str = "") -> bytes:
    """Serialise a JointState (zero padding)."""
    out = bytearray()
    sec, nanosec = divmod(int(stamp_ns), NANOSECONDS)

    def align(alignment: int) -> None:
        out.extend(b"\x00" * _pad(len(out), alignment))

    def string(text: str) -> None:
        align(4)
        encoded = text.encode("utf-8") + b"\x00"
        out.extend(_UINT32.pack(len(encoded)))
        out.extend(encoded)

    out.extend(_STAMP.pack(sec, nanosec))
    string(frame_id)
    align(4)
    out.extend(_UINT32.pack(len(names)))
    for name in names:
        string(name)
    for values in (position, velocity, effort):
        array = np.asarray(values, dtype="<f8")
        align(4)
        out.extend(_UINT32.pack(array.size))
        if array.size:
            align(8)
            out.extend(array.tobytes())
    return ENCAPSULATION_CDR_LE + bytes(out)


@dataclass(frozen=True)
class _Layout:
    """Where a JointState's fields sit in its bytes (absolute offsets, with header)."""

    names: tuple[str, ...]
    section: bytes  # frame_id and names, bytes [12, names_end): equal bytes, same layout
    counts: tuple[int, int, int]
    count_offsets: tuple[int, int, int]
    data_offsets: tuple[int, int, int]
    size: int


def _parse_layout(data: bytes | memoryview) -> _Layout:
    """Walk a JointState's bytes once (the slow, general path)."""
    buffer = memoryview(data)
    if len(buffer) < _HEADER + 12 or bytes(buffer[:2]) != b"\x00\x01":
        raise JointStateCdrError("not little-endian CDR (or too short)")
    offset = 8  # payload offset after the stamp

    def read_uint32() -> int:
        nonlocal offset
        offset += _pad(offset, 4)
        end = _HEADER + offset + 4
        if end > len(buffer):
            raise JointStateCdrError("truncated")
        (value,) = _UINT32.unpack_from(buffer, _HEADER + offset)
        offset += 4
        return value

    def read_string() -> str:
        nonlocal offset
        length = read_uint32()
        start = _HEADER + offset
        if length == 0 or start + length > len(buffer):
            raise JointStateCdrError("bad string")
        offset += length
        return bytes(buffer[start:start + length - 1]).decode("utf-8", errors="replace")

    read_string()  # frame_id
    count = read_uint32()
    if count > 100_000:
        raise JointStateCdrError(f"implausible name count {count}")
    names = tuple(read_string() for _ in range(count))
    section = bytes(buffer[_HEADER + 8:_HEADER + offset])
    counts, count_offsets, data_offsets = [], [], []
    for _ in range(3):
        offset += _pad(offset, 4)
        count_offsets.append(_HEADER + offset)
        n = read_uint32()
        if n:
            offset += _pad(offset, 8)
        data_offsets.append(_HEADER + offset)
        offset += 8 * n
        if _HEADER + offset > len(buffer):
            raise JointStateCdrError("truncated arrays")
        counts.append(n)
    return _Layout(names, section, tuple(counts), tuple(count_offsets), tuple(data_offsets),
                   _HEADER + offset)


@dataclass(frozen=True)
class DecodedJointState:
    """A JointState read from bytes; the arrays are read-only views into them."""

    stamp_ns: int
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class JointStateReader:
    """Decodes JointState bytes; re-walks the layout only when the names change."""

    def __init__(self) -> None:
        self._layout: _Layout | None = None

    def read(self, data: bytes) -> DecodedJointState:
        layout = self._layout
        if layout is None or data[:2] != ENCAPSULATION_CDR_LE[:2] or \
                data[_HEADER + 8:_HEADER + 8 + len(layout.section)] != layout.section or \
                not self._counts_match(data, layout):
            layout = self._layout = _parse_layout(data)
        sec, nanosec = _STAMP.unpack_from(data, _HEADER)
        arrays = [np.frombuffer(data, "<f8", n, offset)
                  for n, offset in zip(layout.counts, layout.data_offsets)]
        return DecodedJointState(sec * NANOSECONDS + nanosec, layout.names, *arrays)

    @staticmethod
    def _counts_match(data: bytes, layout: _Layout) -> bool:
        if len(data) < layout.size:
            return False
        return all(_UINT32.unpack_from(data, offset)[0] == n
                   for n, offset in zip(layout.counts, layout.count_offsets))


class JointStateWriter:
    """Serialises JointStates with fixed names and array lengths from a template.

    Args:
        names: the ``name`` field.
        position_size, velocity_size, effort_size: lengths of the three arrays (0: empty).
    """

    def __init__(self, names: Sequence[str], position_size: int = 0, velocity_size: int = 0,
                 effort_size: int = 0) -> None:
        sizes = (position_size, velocity_size, effort_size)
        template = encode_joint_state(0, names, *(np.zeros(n) for n in sizes))
        self._template = bytearray(template)
        self._layout = _parse_layout(template)

    def write(self, stamp_ns: int, position: np.ndarray | None = None,
              velocity: np.ndarray | None = None, effort: np.ndarray | None = None) -> bytes:
        """The message's bytes (arrays must have the sizes given at construction)."""
        buffer = self._template  # reused: the bytes() copy below is what gets published
        _STAMP.pack_into(buffer, _HEADER, *divmod(int(stamp_ns), NANOSECONDS))
        for values, n, offset in zip((position, velocity, effort), self._layout.counts,
                                     self._layout.data_offsets):
            if n:
                if values is None or len(values) != n:
                    raise ValueError(f"expected {n} values, got "
                                     f"{'none' if values is None else len(values)}")
                np.frombuffer(buffer, "<f8", n, offset)[:] = values
        return bytes(buffer)
