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

import json
import math
from dataclasses import asdict, dataclass
from typing import Any

from ptc_msgs_util.errors import MsgsUtilError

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


class GripperCommandError(MsgsUtilError, ValueError):
    """A gripper command the robot does not carry out; the message says why."""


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
    that are not a JSON object (empty is allowed), ``go`` without a finite ``position`` in
    0-100.
    """
    if gripper_id != ELECTRIC_GRIPPER_ID:
        raise GripperCommandError(f"id {gripper_id} is not the electric gripper's "
                                  f"({ELECTRIC_GRIPPER_ID})")
    if command not in COMMANDS:
        raise GripperCommandError(f"unknown command {command!r}; known: {list(COMMANDS)}")
    try:
        arguments = json.loads(args) if args.strip() else {}
    except json.JSONDecodeError as error:
        raise GripperCommandError(f"args are not JSON ({error.msg}): {args[:60]!r}") from None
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
    """The std_msgs/String fallback: a JSON object with EndEffectorCommand's fields."""
    try:
        fields = json.loads(text)
    except json.JSONDecodeError as error:
        raise GripperCommandError(f"not JSON ({error.msg}): {text[:60]!r}") from None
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


def state_from_json(text: str) -> GripperState:
    """The fallback state back (ValueError if it is not one)."""
    fields: dict[str, Any] = json.loads(text)
    return GripperState(**fields)


@dataclass(frozen=True)
class GripperEvent:
    """A grip or release at task time ``time_s`` (s)."""

    time_s: float
    action: str

    def __post_init__(self) -> None:
        if self.action not in EVENT_ACTIONS:
            raise ValueError(f"a gripper event is grip or release, got {self.action!r}")
        if not math.isfinite(self.time_s):
            raise ValueError(f"a gripper event's time must be finite, got {self.time_s}")

    @property
    def target_position(self) -> float:
        """The gripper position the event asks for: 0 (grip) or 100 (release)."""
        return POSITION_CLOSED if self.action == GRIP else POSITION_OPEN


def check_event_order(events: list[GripperEvent]) -> None:
    """Grip and release must alternate, starting with a grip; times must not decrease.

    Raises:
        ValueError: naming the first event out of order (index from 0).
    """
    holding = False
    for index, event in enumerate(events):
        if index and event.time_s < events[index - 1].time_s:
            raise ValueError(f"event {index} at t = {event.time_s} s comes before the one "
                             "before it")
        if event.action == GRIP and holding:
            raise ValueError(f"event {index}: grip at t = {event.time_s} s while already "
                             "gripping (two grips in a row)")
        if event.action == RELEASE and not holding:
            raise ValueError(f"event {index}: release at t = {event.time_s} s without an "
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


def events_from_trajectory(message: Any) -> tuple[GripperEvent, ...]:
    """The events of a ``/ptc/gripper_events`` JointTrajectory (rclpy or rosbags message).

    Raises:
        ValueError: not joint ``right_gripper``, a point without exactly one position of
            0 or 100, or events out of order.
    """
    names = list(message.joint_names)
    if names != [EVENT_JOINT]:
        raise ValueError(f"gripper events name {names}, expected [{EVENT_JOINT!r}]")
    events = []
    for index, point in enumerate(message.points):
        positions = list(point.positions)
        if len(positions) != 1 or positions[0] not in (POSITION_CLOSED, POSITION_OPEN):
            raise ValueError(f"point {index}: one position, 0 (grip) or 100 (release), "
                             f"expected; got {positions}")
        time_s = point.time_from_start.sec + point.time_from_start.nanosec * 1e-9
        events.append(GripperEvent(time_s, GRIP if positions[0] == POSITION_CLOSED
                                   else RELEASE))
    check_event_order(events)
    return tuple(events)
