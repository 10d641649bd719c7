"""One walker over ROS message definitions for serialised bytes, and the JointState codec on it.

Definitions come in the form of rosbags' ``typestore.fielddefs``: message type ->
``(constants, fields)``, each field ``(name, (Nodetype, argument))``.  :func:`walk` goes through
a message's bytes once, by its definition, and returns its :class:`Layout`: where each numeric
field lies (path -> offset, dtype, count), which bytes fix the layout, the strings it passed
and where each sequence's element count is.  :func:`serialize` is the same walk writing a
message instead of reading one.  Paths join field names with '.', elements of message arrays
as ``points[0]``: ``header.stamp.sec``, ``position``, ``points[0].time_from_start.nanosec``.

The two formats:

* ROS 2 CDR (XCDR1): a 4-byte encapsulation header (``00 01`` little endian, ``00 00`` big
  endian, then two option bytes); every primitive aligned to its own size, counted from the
  byte after the header (padding bytes carry no meaning); a string is a uint32 length that
  counts its terminating NUL, then its bytes; a sequence is a uint32 element count, then the
  elements (an array of primitives aligned to its element size only if it is not empty); a
  fixed-size array has no count.
* ROS 1: little endian, no header, no alignment, strings without the NUL.

Two messages of one type and length whose structure bytes (encapsulation, every length and
count, the string bytes) are equal have the same layout; their padding may differ.

``sensor_msgs/JointState`` (ROS 2 CDR, little endian) travels in the 1 kHz loop as bytes:
:class:`JointStateWriter` fills the stamp and arrays of a template in place and
:class:`JointStateReader` reads the arrays as numpy views into the received bytes; both walk
the layout (the slow path) only when the names or array lengths change.  The JointState
definition is a literal here (:data:`JOINT_STATE_FIELDDEFS`), so nothing of ROS or rosbags is
imported.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np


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

_JOINT_STATE = "sensor_msgs/msg/JointState"
_FLOAT64S = (Nodetype.SEQUENCE, ((Nodetype.BASE, ("float64", 0)), 0))
#: ``sensor_msgs/msg/JointState`` and what it contains (ROS 2 Jazzy), as rosbags defines them.
JOINT_STATE_FIELDDEFS: dict[str, tuple[list, list]] = {
    "builtin_interfaces/msg/Time": ([], [
        ("sec", (Nodetype.BASE, ("int32", 0))),
        ("nanosec", (Nodetype.BASE, ("uint32", 0)))]),
    "std_msgs/msg/Header": ([], [
        ("stamp", (Nodetype.NAME, "builtin_interfaces/msg/Time")),
        ("frame_id", (Nodetype.BASE, ("string", 0)))]),
    _JOINT_STATE: ([], [
        ("header", (Nodetype.NAME, "std_msgs/msg/Header")),
        ("name", (Nodetype.SEQUENCE, ((Nodetype.BASE, ("string", 0)), 0))),
        ("position", _FLOAT64S),
        ("velocity", _FLOAT64S),
        ("effort", _FLOAT64S)]),
}

_JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
_TIME_FIELDDEF = JOINT_STATE_FIELDDEFS["builtin_interfaces/msg/Time"]
#: ``trajectory_msgs/msg/JointTrajectory`` and what it contains (ROS 2 Jazzy).
JOINT_TRAJECTORY_FIELDDEFS: dict[str, tuple[list, list]] = {
    "builtin_interfaces/msg/Time": _TIME_FIELDDEF,
    "builtin_interfaces/msg/Duration": _TIME_FIELDDEF,  # the same fields: int32 sec, uint32 nanosec
    "std_msgs/msg/Header": JOINT_STATE_FIELDDEFS["std_msgs/msg/Header"],
    "trajectory_msgs/msg/JointTrajectoryPoint": ([], [
        ("positions", _FLOAT64S),
        ("velocities", _FLOAT64S),
        ("accelerations", _FLOAT64S),
        ("effort", _FLOAT64S),
        ("time_from_start", (Nodetype.NAME, "builtin_interfaces/msg/Duration"))]),
    _JOINT_TRAJECTORY: ([], [
        ("header", (Nodetype.NAME, "std_msgs/msg/Header")),
        ("joint_names", (Nodetype.SEQUENCE, ((Nodetype.BASE, ("string", 0)), 0))),
        ("points", (Nodetype.SEQUENCE,
                    ((Nodetype.NAME, "trajectory_msgs/msg/JointTrajectoryPoint"), 0)))]),
}

ENCAPSULATION_CDR_LE = b"\x00\x01\x00\x00"
_CDR_HEADER = len(ENCAPSULATION_CDR_LE)
NANOSECONDS = 1_000_000_000


class CdrError(ValueError):
    """Bytes that do not hold a message of the type they are read as."""


class JointStateCdrError(CdrError):
    """Bytes that are not a well-formed little-endian CDR sensor_msgs/JointState."""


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


def walk(fielddefs: Mapping, msgtype: str, raw: bytes | memoryview, cdr: bool = True) -> Layout:
    """The layout of the message of type ``msgtype`` serialised in ``raw``.

    Args:
        fielddefs: the definitions of ``msgtype`` and of every type it contains.
        msgtype: the message type, ``pkg/msg/Name``.
        raw: the message's bytes (bytes after its end are ignored).
        cdr: ROS 2 CDR (either byte order); False: ROS 1.

    Raises:
        CdrError: the bytes do not hold a message of this type.
    """
    try:
        walker = _Walker(fielddefs, cdr, raw)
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

    def __init__(self, fielddefs: Mapping, cdr: bool, raw: bytes | memoryview | None) -> None:
        self._fielddefs = fielddefs
        self._cdr = cdr
        self._raw = raw
        self.out = bytearray(ENCAPSULATION_CDR_LE) if raw is None else None
        origin = _CDR_HEADER if cdr else 0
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


# --- sensor_msgs/JointState ---------------------------------------------------------------------
_STAMP = struct.Struct("<iI")
_UINT32 = struct.Struct("<I")
_ARRAYS = ("position", "velocity", "effort")
_CDR_LE = ENCAPSULATION_CDR_LE[:2]


_STAMP = struct.Struct("<iI")


def header_stamp_ns(data: bytes | memoryview) -> int | None:
    """The ``header.stamp`` of a little-endian CDR message that starts with a Header, ns.

    Reads 8 bytes after the encapsulation (no walk: for deciding whether a message is worth
    decoding at all); None if the bytes are too short or not little-endian CDR.
    """
    if len(data) < 12 or data[1] != 1:
        return None
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return sec * NANOSECONDS + nanosec


def clock_message(stamp_ns: int) -> bytes:
    """A ``rosgraph_msgs/Clock`` at ``stamp_ns`` as CDR (its one field: a Time)."""
    return ENCAPSULATION_CDR_LE + _STAMP.pack(*divmod(int(stamp_ns), NANOSECONDS))


def encode_joint_state(stamp_ns: int, names: Sequence[str], position: Sequence[float] = (),
                       velocity: Sequence[float] = (), effort: Sequence[float] = (),
                       frame_id: str = "") -> bytes:
    """Serialise a JointState (zero padding)."""
    return serialize(JOINT_STATE_FIELDDEFS, _JOINT_STATE,
                     _joint_state(stamp_ns, names, position, velocity, effort, frame_id))[0]


def _joint_state(stamp_ns: int, names: Sequence[str], position: Sequence[float],
                 velocity: Sequence[float], effort: Sequence[float], frame_id: str) -> dict:
    sec, nanosec = divmod(int(stamp_ns), NANOSECONDS)
    return {"header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame_id},
            "name": names, "position": position, "velocity": velocity, "effort": effort}


@dataclass(frozen=True)
class _Placement:
    """What the fast paths need of a JointState layout (absolute offsets, with header)."""

    names: tuple[str, ...]
    stamp_offset: int
    section_at: slice  # frame_id and names: equal bytes there, same layout
    section: bytes
    counts: tuple[int, int, int]
    count_offsets: tuple[int, int, int]
    data_offsets: tuple[int, int, int]
    size: int

    @classmethod
    def of(cls, layout: Layout, data: bytes | bytearray) -> _Placement:
        arrays = [layout.leaves[name] for name in _ARRAYS]
        count_offsets = tuple(layout.counts[name] for name in _ARRAYS)
        section_start = layout.leaves["header.stamp.nanosec"].end
        section_end = max(end for _, end in layout.spans if end <= count_offsets[0])
        return cls(layout.strings["name"], layout.leaves["header.stamp.sec"].offset,
                   slice(section_start, section_end), bytes(data[section_start:section_end]),
                   tuple(leaf.count for leaf in arrays), count_offsets,
                   tuple(leaf.offset for leaf in arrays), layout.size)

    def counts_match(self, data: bytes) -> bool:
        if len(data) < self.size:
            return False
        return all(_UINT32.unpack_from(data, offset)[0] == n
                   for n, offset in zip(self.counts, self.count_offsets, strict=True))


def _walk_joint_state(data: bytes) -> _Placement:
    """Walk a JointState's bytes once (the slow, general path)."""
    if len(data) < _CDR_HEADER or data[:2] != _CDR_LE:
        raise JointStateCdrError("not little-endian CDR (or too short)")
    try:
        return _Placement.of(walk(JOINT_STATE_FIELDDEFS, _JOINT_STATE, data), data)
    except CdrError as error:
        raise JointStateCdrError(str(error)) from None


@dataclass(frozen=True)
class DecodedJointState:
    """A JointState read from bytes; the arrays are read-only views into them."""

    stamp_ns: int
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class JointStateReader:
    """Decodes JointState bytes; walks a layout only the first time its names or lengths come.

    The last ``KEPT_LAYOUTS`` layouts are kept, the most recent first: a topic with several
    writers (the robot's states among another node's, or a flood of malformed ones) would
    otherwise re-walk at every change of writer, ~100 us each in the generic walker.
    """

    KEPT_LAYOUTS = 8

    def __init__(self) -> None:
        self._placements: list[_Placement] = []
        self._gathers: dict[tuple[int, int], tuple] = {}

    def _placement(self, data: bytes) -> _Placement:
        if data[:2] == _CDR_LE:
            for index, placement in enumerate(self._placements):
                if data[placement.section_at] == placement.section and \
                        placement.counts_match(data):
                    if index:
                        self._placements.insert(0, self._placements.pop(index))
                    return placement
        placement = _walk_joint_state(data)
        self._placements.insert(0, placement)
        del self._placements[self.KEPT_LAYOUTS:]
        return placement

    def read(self, data: bytes) -> DecodedJointState:
        placement = self._placement(data)
        sec, nanosec = _STAMP.unpack_from(data, placement.stamp_offset)
        arrays = [np.frombuffer(data, "<f8", n, offset)
                  for n, offset in zip(placement.counts, placement.data_offsets, strict=True)]
        return DecodedJointState(sec * NANOSECONDS + nanosec, placement.names, *arrays)

    def read_joints(self, data: bytes, joint_map, fields: tuple[str, ...] = _ARRAYS,
                    optional: tuple[str, ...] = ("effort",)) -> tuple[int, np.ndarray]:
        """The stamp and the (len(fields), J) values of ``joint_map``'s joints.

        What :meth:`read` and ``joint_map.gather`` of each field give, validated alike (a
        field in ``optional`` may be empty: a row of NaN then), in a few numpy calls: the
        loops' hot path.  The arrays are read through one float64 view of the message (CDR
        aligns them to 8 bytes from the encapsulation).

        Raises:
            JointStateCdrError: malformed bytes.
            ValueError: (``joint_map.error``) bad names, wrong lengths, non-finite values.
        """
        placement = self._placement(data)
        key = (id(placement), id(joint_map), fields)
        plan = self._gathers.get(key)
        if plan is None or plan[0] is not placement:
            plan = (placement, *self._gather_plan(placement, joint_map, fields, optional))
            if len(self._gathers) >= 4 * self.KEPT_LAYOUTS:
                self._gathers.clear()
            self._gathers[key] = plan
        _, index, present = plan
        sec, nanosec = _STAMP.unpack_from(data, placement.stamp_offset)
        values = np.frombuffer(data, "<f8", (len(data) - _CDR_HEADER) // 8, _CDR_HEADER)[index]
        if not np.isfinite(values).all():
            row = int(np.flatnonzero(~np.isfinite(values).all(axis=1))[0])
            bad = [joint_map.joint_names[j] for j in np.flatnonzero(~np.isfinite(values[row]))]
            raise joint_map.error(f"non-finite {present[row]} on {bad}")
        if len(present) < len(fields):  # an optional field left empty
            full = np.full((len(fields), values.shape[1]), np.nan)
            full[[fields.index(name) for name in present]] = values
            values = full
        return sec * NANOSECONDS + nanosec, values

    @staticmethod
    def _gather_plan(placement: _Placement, joint_map, fields: tuple[str, ...],
                     optional: tuple[str, ...]) -> tuple[np.ndarray, tuple[str, ...]]:
        """Indices into the message's float64 view of the wanted joints' values."""
        names = placement.names
        index = joint_map.indices(names)  # validates the names
        rows, present = [], []
        for name in fields:
            slot = _ARRAYS.index(name)
            count, offset = placement.counts[slot], placement.data_offsets[slot]
            if name in optional and count == 0:
                continue
            if count != len(names):
                raise joint_map.error(f"{name} has {count} values for {len(names)} names")
            rows.append((offset - _CDR_HEADER) // 8 + index)
            present.append(name)
        return np.array(rows).reshape(len(rows), len(index)), tuple(present)


class JointStateWriter:
    """Serialises JointStates with fixed names and array lengths from a template.

    Args:
        names: the ``name`` field.
        position_size, velocity_size, effort_size: lengths of the three arrays (0: empty).
    """

    def __init__(self, names: Sequence[str], position_size: int = 0, velocity_size: int = 0,
                 effort_size: int = 0) -> None:
        sizes = (position_size, velocity_size, effort_size)
        template, layout = serialize(JOINT_STATE_FIELDDEFS, _JOINT_STATE, _joint_state(
            0, names, *(np.zeros(n) for n in sizes), frame_id=""))
        self._template = bytearray(template)
        self._placement = _Placement.of(layout, template)

    def write(self, stamp_ns: int, position: np.ndarray | None = None,
              velocity: np.ndarray | None = None, effort: np.ndarray | None = None) -> bytes:
        """The message's bytes (arrays must have the sizes given at construction)."""
        buffer = self._template  # reused: the bytes() copy below is what gets published
        placement = self._placement
        _STAMP.pack_into(buffer, placement.stamp_offset, *divmod(int(stamp_ns), NANOSECONDS))
        for values, n, offset in zip((position, velocity, effort), placement.counts,
                                     placement.data_offsets, strict=True):
            if n:
                if values is None or len(values) != n:
                    raise ValueError(f"expected {n} values, got "
                                     f"{'none' if values is None else len(values)}")
                np.frombuffer(buffer, "<f8", n, offset)[:] = values
        return bytes(buffer)


class SampleBatchWriter:
    """Batches of timed samples as one ``trajectory_msgs/JointTrajectory``, from templates.

    The controller's ``/ptc/reference`` (joint names; each point q_r, dq_r, ddq_r in
    rad, rad/s, rad/s^2) and ``/ptc/controller/diagnostics`` (channel names; each point the
    channels' values in ``positions``) go out ``size`` answered states a message, not one:
    at 1 kHz a publication and its reception cost the controller and the recorder more
    than the sample itself.  A point's ``time_from_start`` is its sample's task time
    (stamp - task start, exact ns) and ``header.stamp`` is the first sample's stamp, so the
    stamp of point k is ``header.stamp + time_from_start[k] - time_from_start[0]``
    (:func:`batch_point_stamps`).  A batch of one is the one-point message of the suite's
    earlier bags.  What rclpy would serialise (padding zeroed).

    Args:
        names: the ``joint_names`` field.
        fields: the point's arrays each sample fills (``positions``, ``velocities``,
            ``accelerations``), each as long as ``names``.
        size: samples per message (>= 1).
    """

    def __init__(self, names: Sequence[str], fields: Sequence[str], size: int) -> None:
        if size < 1:
            raise ValueError(f"a batch holds at least one sample, got {size}")
        self._names = list(names)
        self._fields = tuple(fields)
        self.size = size
        n, f = len(self._names), len(self._fields)
        self._stamps = np.zeros(size, dtype=np.int64)
        self._task_ns = np.zeros(size, dtype=np.int64)
        self._values = np.zeros((f, size, n))
        self.pending = 0
        self._templates: dict[int, tuple] = {}

    def _template(self, count: int) -> tuple:
        """The message with ``count`` points: buffer and where its numbers lie."""
        if count not in self._templates:
            n = len(self._names)
            point = {name: np.zeros(n) for name in self._fields}
            point["time_from_start"] = {"sec": 0, "nanosec": 0}
            template, layout = serialize(JOINT_TRAJECTORY_FIELDDEFS, _JOINT_TRAJECTORY, {
                "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                "joint_names": self._names, "points": [point] * count})
            buffer = bytearray(template)
            # Numbers are aligned from the byte after the encapsulation: index them there.
            doubles = np.frombuffer(buffer, "<f8", (len(buffer) - _CDR_HEADER) // 8, _CDR_HEADER)
            words = np.frombuffer(buffer, "<u4", (len(buffer) - _CDR_HEADER) // 4, _CDR_HEADER)
            data = [np.array([(layout.leaves[f"points[{k}].{name}"].offset - _CDR_HEADER) // 8
                              + np.arange(n) for k in range(count)]) for name in self._fields]
            sec = np.array([(layout.leaves[f"points[{k}].time_from_start.sec"].offset
                             - _CDR_HEADER) // 4 for k in range(count)])
            self._templates[count] = (buffer, doubles, words, data, sec,
                                      layout.leaves["header.stamp.sec"].offset)
        return self._templates[count]

    def add(self, stamp_ns: int, task_time_ns: int, *arrays: np.ndarray) -> bytes | None:
        """Add a sample; the message's bytes when this sample completes a batch, else None.

        Args:
            stamp_ns: the sample's stamp (the state it answers).
            task_time_ns: its task time, ns (>= 0).
            arrays: one per field, each as long as ``names``.
        """
        k = self.pending
        self._stamps[k] = stamp_ns
        self._task_ns[k] = task_time_ns
        for index, values in enumerate(arrays):
            self._values[index, k] = values
        self.pending = k + 1
        return self.flush() if self.pending == self.size else None

    def flush(self) -> bytes | None:
        """The message of the samples added and not yet written (None if there are none)."""
        count = self.pending
        if not count:
            return None
        self.pending = 0
        buffer, doubles, words, data, sec, stamp_offset = self._template(count)
        _STAMP.pack_into(buffer, stamp_offset, *divmod(int(self._stamps[0]), NANOSECONDS))
        seconds, nanoseconds = np.divmod(self._task_ns[:count], NANOSECONDS)
        words[sec] = seconds
        words[sec + 1] = nanoseconds
        for index, where in enumerate(data):
            doubles[where] = self._values[index, :count]
        return bytes(buffer)


def batch_point_stamps(header_stamp_ns: np.ndarray, time_from_start_ns: np.ndarray,
                       first_time_from_start_ns: np.ndarray) -> np.ndarray:
    """The stamps of batched points (:class:`SampleBatchWriter`), ns (elementwise)."""
    return header_stamp_ns + time_from_start_ns - first_time_from_start_ns
