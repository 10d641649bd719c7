"""Baxter's right electric gripper: its command and state as data, checked (pure).

The real robot (Rethink SDK, ``baxter_interface.Gripper``) takes
``baxter_core_msgs/EndEffectorCommand`` on ``/robot/end_effector/right_gripper/command``:
``id`` (65538 for the electric gripper), ``command`` (``calibrate``, ``grip``, ``release``,
``go`` ...), ``args`` (JSON, e.g. ``{"position": 100.0}`` for ``go``), ``sender``,
``sequence``; and publishes ``baxter_core_msgs/EndEffectorState`` on
``.../right_gripper/state`` (``timestamp``, ``id``, ``enabled``, ``calibrated``, ``ready``,
``moving``, ``gripping``, ``missed``, ``error``, ``reverse``, ``position`` 0 (closed) to 100
(open), ``force``, ``state``, ``command``, ``command_sender``, ``command_sequence``; the
booleans are uint8 0/1/2 = false/true/unknown).

Where baxter_core_msgs is not installed the same content travels as ``std_msgs/String``
holding JSON with those field names (the documented fallback, as JointState is for
JointCommand); :func:`command_json` / :func:`state_json` write it, :func:`parse_command`
checks either form.  Gripper events of a task (grip or release at a task time) are
:class:`GripperEvent`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import asdict, dataclass
from typing import Any

from ptc_msgs_util.boundary import InputRejected, bounded_json, check_text, duration_ns
from ptc_msgs_util.errors import GripperEventError

TOPIC_GRIPPER_COMMAND = "/robot/end_effector/right_gripper/command"
TOPIC_GRIPPER_STATE = "/robot/end_effector/right_gripper/state"
#: The task's gripper events (trajectory_msgs/JointTrajectory, latched): joint
#: ``right_gripper``, one point per event, position 0 (grip) or 100 (release) at its time.
TOPIC_GRIPPER_EVENTS = "/ptc/gripper_events"
EVENT_JOINT = "right_gripper"

ELECTRIC_GRIPPER_ID = 65538
#: Commands the electric gripper accepts (baxter_interface.Gripper sends these).
COMMANDS = ("calibrate", "clear_calibration", "reset", "grip", "release", "go", "stop")
GRIP, RELEASE = "grip", "release"
EVENT_ACTIONS = (GRIP, RELEASE)
POSITION_CLOSED, POSITION_OPEN = 0.0, 100.0
#: The simulated gripper closed on its object: finger position (0-100) and force (% of max).
HOLD_POSITION = 40.0
HOLD_FORCE_PERCENT = 30.0
#: State publication rate of the real robot's end effectors, Hz.
STATE_RATE_HZ = 100.0
#: The most a gripper message's JSON (the String form, or EndEffectorCommand's ``args``)
#: may hold, and how deep: baxter_interface sends a flat object of a few numbers.
MAX_JSON_CHARS = 4096
MAX_JSON_DEPTH = 4
#: The longest ``sender`` or ``command`` string accepted, characters.
MAX_FIELD_CHARS = 256
UINT32_MAX = 2**32 - 1


class GripperCommandError(InputRejected):
    """A gripper command the robot does not carry out; the message says why."""

    kind = "gripper"


def _uint32(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= UINT32_MAX:
        raise GripperCommandError(f"{what} must be an integer in [0, 2^32), got "
                                  f"{str(value)[:40]}")
    return value


@dataclass(frozen=True)
class GripperCommand:
    """A checked gripper command.  ``position`` is the target of ``go`` (0-100), else None."""

    command: str
    position: float | None
    sender: str
    sequence: int


def parse_command(gripper_id: int, command: str, args: str, sender: str = "",
                  sequence: int = 0) -> GripperCommand:
    """Check an EndEffectorCommand's fields; raises :class:`GripperCommandError` if bad.

    Bad: another end effector's id, a command the electric gripper does not know, ``args``
    that are not a JSON object (empty is allowed; at most :data:`MAX_JSON_CHARS`, nested
    at most :data:`MAX_JSON_DEPTH`), ``go`` without a finite ``position`` in 0-100, a
    ``sender`` over :data:`MAX_FIELD_CHARS`, a sequence outside uint32.
    """
    if gripper_id != ELECTRIC_GRIPPER_ID:
        raise GripperCommandError(f"id {str(gripper_id)[:20]} is not the electric gripper's "
                                  f"({ELECTRIC_GRIPPER_ID})")
    check_text(command, MAX_FIELD_CHARS, "command")
    if command not in COMMANDS:
        raise GripperCommandError(f"unknown command {command[:40]!r}; known: {list(COMMANDS)}")
    check_text(sender, MAX_FIELD_CHARS, "sender")
    sequence = _uint32(sequence, "sequence")
    check_text(args, MAX_JSON_CHARS, "args")
    try:
        arguments = bounded_json(args, MAX_JSON_CHARS, MAX_JSON_DEPTH, "args") \
            if args.strip() else {}
    except InputRejected as error:
        raise GripperCommandError(str(error)) from None
    if not isinstance(arguments, dict):
        raise GripperCommandError(f"args must be a JSON object, got {args[:60]!r}")
    position = None
    if command == "go":
        value = arguments.get("position")
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or not POSITION_CLOSED <= value <= POSITION_OPEN:
            raise GripperCommandError(f"go needs a position in 0-100, got {value!r}")
        position = float(value)
    return GripperCommand(command, position, sender, int(sequence))


def parse_command_json(text: str) -> GripperCommand:
    """The std_msgs/String fallback: a JSON object with EndEffectorCommand's fields.

    The text within :data:`MAX_JSON_CHARS` and :data:`MAX_JSON_DEPTH` (checked before it
    is parsed), then :func:`parse_command`.
    """
    try:
        fields = bounded_json(text, MAX_JSON_CHARS, MAX_JSON_DEPTH, "the command")
    except InputRejected as error:
        raise GripperCommandError(str(error)) from None
    if not isinstance(fields, dict):
        raise GripperCommandError(f"not a JSON object: {text[:60]!r}")
    gripper_id, command = fields.get("id"), fields.get("command")
    args, sender, sequence = fields.get("args", ""), fields.get("sender", ""), \
        fields.get("sequence", 0)
    if not isinstance(gripper_id, int) or isinstance(gripper_id, bool):
        raise GripperCommandError(f"id must be an integer, got {gripper_id!r}")
    if not isinstance(command, str) or not isinstance(args, str) or \
            not isinstance(sender, str) or not isinstance(sequence, int):
        raise GripperCommandError("command, args and sender must be strings and sequence an "
                                  f"integer: {text[:80]!r}")
    return parse_command(gripper_id, command, args, sender, sequence)


def command_json(command: str, args: str = "", sender: str = "", sequence: int = 0) -> str:
    """The fallback form of an EndEffectorCommand to the electric gripper."""
    return json.dumps({"id": ELECTRIC_GRIPPER_ID, "command": command, "args": args,
                       "sender": sender, "sequence": sequence})


@dataclass(frozen=True)
class GripperState:
    """EndEffectorState's fields (booleans as bool; ``timestamp_ns`` the robot's clock)."""

    timestamp_ns: int
    enabled: bool
    calibrated: bool
    ready: bool
    moving: bool
    gripping: bool
    missed: bool
    error: bool
    position: float
    force: float
    command: str
    command_sender: str
    command_sequence: int
    id: int = ELECTRIC_GRIPPER_ID

    def to_json(self) -> str:
        return json.dumps(asdict(self))


_STATE_TYPES = {"timestamp_ns": int, "enabled": bool, "calibrated": bool, "ready": bool,
                "moving": bool, "gripping": bool, "missed": bool, "error": bool,
                "position": float, "force": float, "command": str, "command_sender": str,
                "command_sequence": int, "id": int}


def state_from_json(text: str) -> GripperState:
    """The fallback state back, every field checked.

    Raises:
        GripperCommandError: not a JSON object within the limits, an unknown or missing
            field, or a field of the wrong type (a number out of a float's range, a string
            over :data:`MAX_FIELD_CHARS`).
    """
    try:
        fields = bounded_json(text, MAX_JSON_CHARS, MAX_JSON_DEPTH, "the gripper state")
    except InputRejected as error:
        raise GripperCommandError(str(error)) from None
    if not isinstance(fields, dict):
        raise GripperCommandError(f"the gripper state is not a JSON object: {text[:60]!r}")
    unknown = sorted(set(fields) - set(_STATE_TYPES))
    required = {f.name for f in dataclasses.fields(GripperState)
                if f.default is dataclasses.MISSING}
    missing = sorted(required - set(fields))
    if unknown or missing:
        raise GripperCommandError(f"gripper state fields: unknown {unknown[:5]}, missing "
                                  f"{missing}")
    typed = {}
    for name, value in fields.items():
        kind = _STATE_TYPES[name]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise GripperCommandError(f"gripper state field {name} must be {kind.__name__}, "
                                      f"got {type(value).__name__}")
        if kind is str:
            check_text(value, MAX_FIELD_CHARS, f"gripper state field {name}")
        typed[name] = value
    return GripperState(**typed)


@dataclass(frozen=True)
class GripperEvent:
    """A grip or release at task time ``time_s`` (s)."""

    time_s: float
    action: str

    def __post_init__(self) -> None:
        if self.action not in EVENT_ACTIONS:
            raise GripperEventError(f"a gripper event is grip or release, got {self.action!r}")
        if not math.isfinite(self.time_s):
            raise GripperEventError(f"a gripper event's time must be finite, got {self.time_s}")

    @property
    def target_position(self) -> float:
        """The gripper position the event asks for: 0 (grip) or 100 (release)."""
        return POSITION_CLOSED if self.action == GRIP else POSITION_OPEN


def check_event_order(events: list[GripperEvent]) -> None:
    """Grip and release must alternate, starting with a grip; times must not decrease.

    Raises:
        GripperEventError: naming the first event out of order (index from 0).
    """
    holding = False
    for index, event in enumerate(events):
        if index and event.time_s < events[index - 1].time_s:
            raise GripperEventError(f"event {index} at t = {event.time_s} s comes before the one "
                                    "before it")
        if event.action == GRIP and holding:
            raise GripperEventError(f"event {index}: grip at t = {event.time_s} s while already "
                                    "gripping (two grips in a row)")
        if event.action == RELEASE and not holding:
            raise GripperEventError(f"event {index}: release at t = {event.time_s} s without an "
                                    "earlier grip")
        holding = event.action == GRIP


def carry_intervals(events: list[GripperEvent], end_s: float = math.inf
                    ) -> list[tuple[float, float]]:
    """[grip, release) task-time intervals of the events (the last open to ``end_s``)."""
    intervals, start = [], None
    for event in events:
        if event.action == GRIP and start is None:
            start = event.time_s
        elif event.action == RELEASE and start is not None:
            intervals.append((start, event.time_s))
            start = None
    if start is not None:
        intervals.append((start, end_s))
    return intervals


#: The most events a task's ``/ptc/gripper_events`` may hold (a pick and place has two).
MAX_EVENTS = 256


def events_from_trajectory(message: Any, max_events: int = MAX_EVENTS,
                           max_span_s: float = math.inf) -> tuple[GripperEvent, ...]:
    """The events of a ``/ptc/gripper_events`` JointTrajectory (rclpy or rosbags message).

    The count is checked before any point is read; times are ``time_from_start`` (at most
    ``max_span_s``, nanosec below 1e9).

    Raises:
        InputRejected: not joint ``right_gripper``, more than ``max_events`` points, a point
            without exactly one position of 0 or 100, a time out of range, or events out of
            order.
    """
    names = message.joint_names
    if len(names) != 1 or names[0] != EVENT_JOINT:
        raise InputRejected(f"gripper events name {[str(n)[:40] for n in names[:3]]}"
                            f"{' ...' if len(names) > 3 else ''}, expected [{EVENT_JOINT!r}]")
    points = message.points
    if len(points) > max_events:
        raise InputRejected(f"{len(points)} gripper events, over the limit of {max_events}",
                            "too_large")
    events = []
    for index, point in enumerate(points):
        positions = point.positions
        if len(positions) != 1 or positions[0] not in (POSITION_CLOSED, POSITION_OPEN):
            raise InputRejected(f"point {index}: one position, 0 (grip) or 100 (release), "
                                f"expected; got {list(positions[:3])}"
                                f"{' ...' if len(positions) > 3 else ''}")
        time_s = duration_ns(point.time_from_start.sec, point.time_from_start.nanosec,
                             f"point {index}'s time") * 1e-9
        if not 0.0 <= time_s <= max_span_s:
            raise InputRejected(f"point {index}: time {time_s:g} s outside [0, "
                                f"{max_span_s:g}] s", "out_of_range")
        events.append(GripperEvent(time_s, GRIP if positions[0] == POSITION_CLOSED
                                   else RELEASE))
    try:
        check_event_order(events)
    except ValueError as error:
        raise InputRejected(str(error)) from None
    return tuple(events)
