"""``sensor_msgs/JointState`` in the 1 kHz loop as bytes: a template writer, a zero-copy reader.

:class:`JointStateWriter` fills the stamp and arrays of a template in place and
:class:`JointStateReader` reads the arrays as numpy views into the received bytes; both walk
the layout (:func:`~ptc_msgs_util.cdr.walker.walk`, the slow path) only when the names or
array lengths change.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ptc_msgs_util.boundary import MESSAGE_BYTES, NAME_CHARS, NAMES
from ptc_msgs_util.cdr.definitions import JOINT_STATE, JOINT_STATE_FIELDDEFS
from ptc_msgs_util.cdr.walker import (
    CDR_HEADER,
    ENCAPSULATION_CDR_LE,
    NANOSECONDS,
    TIME_STRUCT,
    CdrError,
    Layout,
    serialize,
    walk,
)


class JointStateCdrError(CdrError):
    """Bytes that are not a well-formed little-endian CDR sensor_msgs/JointState."""


#: A JointState's limits by default: Baxter publishes 17 names of at most 12 characters
#: (~800 bytes); a robot with grippers, a head and two arms stays far below these.
MAX_JOINT_STATE_BYTES = 65536
MAX_JOINT_NAMES = 64
MAX_JOINT_NAME_CHARS = 128

_UINT32 = struct.Struct("<I")


_ARRAYS = ("position", "velocity", "effort")


_CDR_LE = ENCAPSULATION_CDR_LE[:2]


def header_stamp_ns(data: bytes | memoryview) -> int | None:
    """The ``header.stamp`` of a little-endian CDR message that starts with a Header, ns.

    Reads 8 bytes after the encapsulation (no walk: for deciding whether a message is worth
    decoding at all); None if the bytes are too short or not little-endian CDR.
    """
    if len(data) < 12 or data[1] != 1:
        return None
    sec, nanosec = TIME_STRUCT.unpack_from(data, 4)
    return sec * NANOSECONDS + nanosec


def clock_message(stamp_ns: int) -> bytes:
    """A ``rosgraph_msgs/Clock`` at ``stamp_ns`` as CDR (its one field: a Time)."""
    return ENCAPSULATION_CDR_LE + TIME_STRUCT.pack(*divmod(int(stamp_ns), NANOSECONDS))


def encode_joint_state(stamp_ns: int, names: Sequence[str], position: Sequence[float] = (),
                       velocity: Sequence[float] = (), effort: Sequence[float] = (),
                       frame_id: str = "") -> bytes:
    """Serialise a JointState (zero padding)."""
    return serialize(JOINT_STATE_FIELDDEFS, JOINT_STATE,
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


def _walk_joint_state(data: bytes, max_names: int, max_name_chars: int) -> _Placement:
    """Walk a JointState's bytes once (the slow, general path), within the limits."""
    if len(data) < CDR_HEADER or data[:2] != _CDR_LE:
        raise JointStateCdrError("not little-endian CDR (or too short)")
    try:
        placement = _Placement.of(walk(JOINT_STATE_FIELDDEFS, JOINT_STATE, data,
                                       max_elements=max_names), data)
    except CdrError as error:
        raise JointStateCdrError(str(error), error.kind) from None
    long = [name for name in placement.names if len(name) > max_name_chars]
    if long:
        raise JointStateCdrError(f"a joint name of {len(long[0])} characters (at most "
                                 f"{max_name_chars})", "too_large")
    return placement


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

    Its work per message is bounded before anything is read: at most ``max_bytes`` bytes,
    ``max_names`` names (and values per array), names of ``max_name_chars``.

    Raises (every method): :class:`JointStateCdrError`, kind ``too_large`` past a limit.
    """

    KEPT_LAYOUTS = 8

    def __init__(self, max_bytes: int = MAX_JOINT_STATE_BYTES, max_names: int = MAX_JOINT_NAMES,
                 max_name_chars: int = MAX_JOINT_NAME_CHARS) -> None:
        self.max_bytes = int(max_bytes)
        self.max_names = int(max_names)
        self.max_name_chars = int(max_name_chars)
        self._placements: list[_Placement] = []
        self._gathers: dict[tuple[int, int], tuple] = {}

    @classmethod
    def within(cls, limits: Mapping[str, float]) -> JointStateReader:
        """A reader within a topic's row of a node's limits table (bytes, names, name length)."""
        return cls(limits[MESSAGE_BYTES], limits[NAMES], limits[NAME_CHARS])

    def _placement(self, data: bytes) -> _Placement:
        if len(data) > self.max_bytes:
            raise JointStateCdrError(f"a JointState of {len(data)} bytes (at most "
                                     f"{self.max_bytes})", "too_large")
        if data[:2] == _CDR_LE:
            for index, placement in enumerate(self._placements):
                if data[placement.section_at] == placement.section and \
                        placement.counts_match(data):
                    if index:
                        self._placements.insert(0, self._placements.pop(index))
                    return placement
        placement = _walk_joint_state(data, self.max_names, self.max_name_chars)
        self._placements.insert(0, placement)
        del self._placements[self.KEPT_LAYOUTS:]
        return placement

    def read(self, data: bytes) -> DecodedJointState:
        placement = self._placement(data)
        sec, nanosec = TIME_STRUCT.unpack_from(data, placement.stamp_offset)
        arrays = [np.frombuffer(data, "<f8", n, offset)
                  for n, offset in zip(placement.counts, placement.data_offsets, strict=True)]
        return DecodedJointState(sec * NANOSECONDS + nanosec, placement.names, *arrays)

    def read_state(self, data: bytes) -> DecodedJointState:
        """:meth:`read`, and each array empty or one value per name (JointState's contract).

        Raises:
            JointStateCdrError: malformed bytes, a limit passed, or (kind ``invalid``) an
                array of another length than the names.
        """
        state = self.read(data)
        for name, values in zip(_ARRAYS, (state.position, state.velocity, state.effort),
                                strict=True):
            if len(values) not in (0, len(state.names)):
                raise JointStateCdrError(f"{name} has {len(values)} values for "
                                         f"{len(state.names)} names", "invalid")
        return state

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
        sec, nanosec = TIME_STRUCT.unpack_from(data, placement.stamp_offset)
        values = np.frombuffer(data, "<f8", (len(data) - CDR_HEADER) // 8, CDR_HEADER)[index]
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
            rows.append((offset - CDR_HEADER) // 8 + index)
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
        template, layout = serialize(JOINT_STATE_FIELDDEFS, JOINT_STATE, _joint_state(
            0, names, *(np.zeros(n) for n in sizes), frame_id=""))
        self._template = bytearray(template)
        self._placement = _Placement.of(layout, template)

    def write(self, stamp_ns: int, position: np.ndarray | None = None,
              velocity: np.ndarray | None = None, effort: np.ndarray | None = None) -> bytes:
        """The message's bytes (arrays must have the sizes given at construction)."""
        buffer = self._template  # reused: the bytes() copy below is what gets published
        placement = self._placement
        TIME_STRUCT.pack_into(buffer, placement.stamp_offset, *divmod(int(stamp_ns), NANOSECONDS))
        for values, n, offset in zip((position, velocity, effort), placement.counts,
                                     placement.data_offsets, strict=True):
            if n:
                if values is None or len(values) != n:
                    raise ValueError(f"expected {n} values, got "
                                     f"{'none' if values is None else len(values)}")
                np.frombuffer(buffer, "<f8", n, offset)[:] = values
        return bytes(buffer)
