"""The one walker over ROS message definitions for serialised bytes.

:func:`walk` reads a message's layout, :func:`serialize` writes a message.

The formats it reads and writes are described in :mod:`ptc_msgs_util.cdr`.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from ptc_msgs_util.boundary import InputRejected


class Nodetype(IntEnum):
    """The kinds of field in a definition, numbered as ``rosbags.interfaces.Nodetype``."""

    BASE = 1  # primitive or string: (type name, string bound)
    NAME = 2  # nested message: its type name
    ARRAY = 3  # fixed-size array: (element, size)
    SEQUENCE = 4  # sequence: (element, bound)


#: Primitive type name -> numpy type code (byte order added by the format).
_PRIMITIVES: dict[str, str] = {
    "bool": "u1", "byte": "u1", "char": "u1", "int8": "i1", "uint8": "u1",
    "int16": "i2", "uint16": "u2", "int32": "i4", "uint32": "u4",
    "int64": "i8", "uint64": "u8", "float32": "f4", "float64": "f8",
}


ENCAPSULATION_CDR_LE = b"\x00\x01\x00\x00"


CDR_HEADER = len(ENCAPSULATION_CDR_LE)


NANOSECONDS = 1_000_000_000
#: A builtin_interfaces Time (or Duration) in little-endian CDR: int32 sec, uint32 nanosec.
TIME_STRUCT = struct.Struct("<iI")


class CdrError(InputRejected):
    """Bytes that do not hold a message of the type they are read as."""

    kind = "malformed"


@dataclass(frozen=True)
class Leaf:
    """Where one numeric field lies in a serialised message.

    Attributes:
        offset: its first byte (from the message's first byte, encapsulation included).
        dtype: its values' type, with the message's byte order.
        count: how many values (1 for a scalar).
        scalar: a single value rather than an array.
    """

    offset: int
    dtype: np.dtype
    count: int
    scalar: bool

    @property
    def end(self) -> int:
        return self.offset + self.dtype.itemsize * self.count


@dataclass
class Layout:
    """Where the fields of one serialised message lie.

    Attributes:
        leaves: numeric field path -> where its values lie.
        strings: string field path -> its value (a tuple for an array or sequence of strings).
        counts: sequence path -> offset of its uint32 element count.
        spans: the byte ranges that fix the layout: encapsulation, every length and count,
            the string bytes.
        size: the bytes the message takes.
    """

    leaves: dict[str, Leaf] = field(default_factory=dict)
    strings: dict[str, str | tuple[str, ...]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    spans: list[tuple[int, int]] = field(default_factory=list)
    size: int = 0

    def structure(self) -> np.ndarray:
        """Offsets of the bytes that fix the layout: encapsulation, lengths, strings."""
        return np.concatenate([np.arange(start, end) for start, end in self.spans])


def walk(fielddefs: Mapping, msgtype: str, raw: bytes | memoryview, cdr: bool = True,
         max_elements: int | None = None) -> Layout:
    """The layout of the message of type ``msgtype`` serialised in ``raw``.

    The work is linear in ``len(raw)``: a sequence's element count is checked against the
    bytes left (every element takes at least one) and against ``max_elements`` before any
    element is read.

    Args:
        fielddefs: the definitions of ``msgtype`` and of every type it contains.
        msgtype: the message type, ``pkg/msg/Name``.
        raw: the message's bytes (bytes after its end are ignored).
        cdr: ROS 2 CDR (either byte order); False: ROS 1.
        max_elements: the most elements any one sequence may have (None: no limit but the
            bytes').

    Raises:
        CdrError: the bytes do not hold a message of this type (or a sequence is longer
            than ``max_elements``: kind ``too_large``).
    """
    try:
        walker = _Walker(fielddefs, cdr, raw, max_elements)
        walker.message(msgtype, "", None)
    except (struct.error, KeyError) as error:
        raise CdrError(f"not a {msgtype}: {error}") from None
    return walker.done()


def serialize(fielddefs: Mapping, msgtype: str, message: Mapping) -> tuple[bytes, Layout]:
    """A message as little-endian CDR (zero padding), and its layout.

    Args:
        fielddefs: the definitions of ``msgtype`` and of every type it contains.
        msgtype: the message type, ``pkg/msg/Name``.
        message: field name -> value: a mapping for a nested message, a str for a string, a
            sequence for an array; a field left out is zero (or empty).
    """
    walker = _Walker(fielddefs, True, None)
    walker.message(msgtype, "", message)
    layout = walker.done()
    return bytes(walker.out), layout


class _Walker:
    """One pass over a definition: reads ``raw``, or (``raw`` None) writes into ``out``."""

    def __init__(self, fielddefs: Mapping, cdr: bool, raw: bytes | memoryview | None,
                 max_elements: int | None = None) -> None:
        self._fielddefs = fielddefs
        self._max_elements = max_elements
        self._cdr = cdr
        self._raw = raw
        self.out = bytearray(ENCAPSULATION_CDR_LE) if raw is None else None
        origin = CDR_HEADER if cdr else 0
        if raw is not None and len(raw) < origin:
            raise CdrError(f"{len(raw)} bytes: shorter than the CDR encapsulation header")
        self._origin = origin
        self._order = ">" if cdr and raw is not None and raw[1] == 0 else "<"
        self._terminator = b"\x00" if cdr else b""  # CDR strings end in NUL, ROS 1's do not
        self._uint32 = struct.Struct(self._order + "I")
        self._pos = origin
        self._layout = Layout(spans=[(0, origin)])

    def done(self) -> Layout:
        self._layout.size = self._pos
        return self._layout

    def message(self, msgtype: str, prefix: str, value: Mapping | None) -> None:
        for name, desc in self._fielddefs[msgtype][1]:
            self._field(desc, prefix + name, None if value is None else value.get(name))

    def _field(self, desc: tuple, path: str, value: object) -> None:
        kind, argument = desc
        if kind == Nodetype.NAME:
            self.message(argument, path + ".", value)
        elif kind == Nodetype.BASE and argument[0] == "string":
            self._layout.strings[path] = self._string(value)
        elif kind == Nodetype.BASE:
            self._numbers(argument[0], path, 1, value, scalar=True)
        elif kind == Nodetype.ARRAY:
            self._elements(argument[0], argument[1], path, value)
        else:
            self._align(4)
            self._layout.counts[path] = self._pos
            count = self._uint32_field(0 if value is None else len(value))
            if self.out is None:
                self._check_count(path, count)
            self._elements(argument[0], count, path, value)

    def _elements(self, desc: tuple, count: int, path: str, values: Sequence | None) -> None:
        kind, argument = desc
        if kind == Nodetype.BASE and argument[0] in _PRIMITIVES:
            self._numbers(argument[0], path, count, values, scalar=False)
        elif kind == Nodetype.BASE and argument[0] == "string":
            self._layout.strings[path] = tuple(
                self._string(None if values is None else values[index]) for index in range(count))
        else:
            for index in range(count):
                self._field(desc, f"{path}[{index}]", None if values is None else values[index])

    def _check_count(self, path: str, count: int) -> None:
        """A read sequence's count: within the bytes left and ``max_elements``."""
        if count > len(self._raw) - self._pos:
            raise CdrError(f"{path}: {count} elements in the {len(self._raw) - self._pos} "
                           "bytes left")
        if self._max_elements is not None and count > self._max_elements:
            raise CdrError(f"{path}: {count} elements, over the limit of {self._max_elements}",
                           "too_large")

    def _align(self, size: int) -> None:
        if self._cdr:
            aligned = self._origin + -(-(self._pos - self._origin) // size) * size
            if self.out is not None:
                self.out += bytes(aligned - self._pos)
            self._pos = aligned

    def _uint32_field(self, value: int) -> int:
        """A length or count (aligned): read (``value`` unused), or ``value`` written."""
        self._align(4)
        if self.out is None:
            (value,) = self._uint32.unpack_from(self._raw, self._pos)
        else:
            self.out += self._uint32.pack(value)
        self._layout.spans.append((self._pos, self._pos + 4))
        self._pos += 4
        return value

    def _string(self, text: str | None) -> str:
        if self.out is None:
            length = self._uint32_field(0)
            if length < len(self._terminator):
                raise CdrError(f"a string of length 0 at byte {self._pos - 4} (CDR counts its NUL)")
            if self._pos + length > len(self._raw):
                raise CdrError(f"a string of {length} bytes at byte {self._pos}, past the end "
                               f"({len(self._raw)} bytes)")
            text = bytes(self._raw[self._pos:self._pos + length - len(self._terminator)]).decode(
                "utf-8", errors="replace")
        else:
            encoded = (text or "").encode("utf-8") + self._terminator
            length = self._uint32_field(len(encoded))
            self.out += encoded
        self._layout.spans.append((self._pos, self._pos + length))
        self._pos += length
        return text

    def _numbers(self, typename: str, path: str, count: int, values: object,
                 scalar: bool) -> None:
        dtype = np.dtype(self._order + _PRIMITIVES[typename])
        if count:
            self._align(dtype.itemsize)
        self._layout.leaves[path] = Leaf(self._pos, dtype, count, scalar)
        self._pos += dtype.itemsize * count
        if self.out is not None:
            array = np.zeros(count, dtype) if values is None else np.asarray(values, dtype)
            if array.size != count:
                raise ValueError(f"{path}: {array.size} values for {count}")
            self.out += array.tobytes()
        elif self._pos > len(self._raw):
            raise CdrError(f"{len(self._raw)} bytes, the fields up to {path} need {self._pos}")
