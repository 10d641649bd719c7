"""Load a joint-space reference from a waypoint YAML file the user writes.

Format (radians; ``t`` in seconds is when each waypoint is reached; consecutive waypoints
are joined by rest-to-rest quintic, i.e. minimum-jerk, segments; a repeated q is a dwell)::

    joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]
    waypoints:
      - {t: 0.0, q: [0.092, -1.381, 0.038, 1.731, -0.008, 1.221, 0.132]}
      - {t: 3.0, q: [0.358, -0.895, -0.013, 1.815, 0.013, 0.650, 0.336], gripper: grip}
      - {t: 4.0, q: [0.358, -0.895, -0.013, 1.815, 0.013, 0.650, 0.336]}
      - {t: 8.0, q: [0.845, -1.269, 0.191, 1.946, -0.072, 0.900, 1.074], gripper: release}

``joints`` may list the seven right-arm joints in any order; columns are mapped by name.
A waypoint may carry a gripper event, ``gripper: grip`` or ``gripper: release``, which
happens at that waypoint's ``t``, instantly.  Grips and releases alternate, a grip first.
An event at which the reference itself moves (its dq_r or ddq_r at the event's time above
:data:`AT_REST_SPEED_RAD_S` or :data:`AT_REST_ACCELERATION_RAD_S2` on a joint) is allowed
with a warning (:func:`moving_event_warnings`); every waypoint of a rest-to-rest file is at
rest, so an event there never is.  Every fault raises :class:`WaypointFileError` naming the
file and line.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS
from ptc_msgs_util.gripper import EVENT_ACTIONS, GRIP, RELEASE, GripperEvent
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.errors import WaypointFileError

#: Peak speed of a rest-to-rest minimum-jerk segment is this times |dq| / duration.
MIN_JERK_PEAK_SPEED_FACTOR = 1.875


@dataclass(frozen=True)
class Task:
    """What a waypoint file describes: the reference, the gripper events, and warnings."""

    reference: PiecewiseQuintic
    gripper_events: tuple[GripperEvent, ...] = ()
    warnings: tuple[str, ...] = ()


#: The reference is at rest at an event when every joint's |dq_r| is at most this, rad/s.
#: A rest-to-rest segment meets its knots at 0 to rounding (~1e-15); 1 mrad/s moves the
#: gripper (at most ~1.1 m from the shoulder) ~1 mm a second, nothing beside the 5 cm a
#: grip may miss its object by (``GRASP_RADIUS_M``).
AT_REST_SPEED_RAD_S = 1e-3
#: ... and every joint's |ddq_r| at most this, rad/s^2 (a reference that is about to move,
#: or turns round, is not at rest): from rest at 0.01 rad/s^2 a joint moves 0.05 mrad in
#: the first 0.1 s.
AT_REST_ACCELERATION_RAD_S2 = 1e-2


def moving_event_warnings(reference: PiecewiseQuintic, events: Sequence[GripperEvent],
                          where: Sequence[str] | None = None) -> list[str]:
    """Warnings for the events at which the reference moves.

    Judged by the reference's own velocity and acceleration at the event's time (not by
    the waypoints around it): moving means some joint's |dq_r| above
    :data:`AT_REST_SPEED_RAD_S` or |ddq_r| above :data:`AT_REST_ACCELERATION_RAD_S2`.
    ``where``: a prefix per event (``file:line``), or None.
    """
    warnings = []
    for index, event in enumerate(events):
        sample = reference.sample(event.time_s)
        speed, acceleration = np.abs(sample.velocity), np.abs(sample.acceleration)
        if speed.max() <= AT_REST_SPEED_RAD_S and acceleration.max() <= \
                AT_REST_ACCELERATION_RAD_S2:
            continue
        joint = int(np.argmax(np.maximum(speed / AT_REST_SPEED_RAD_S,
                                         acceleration / AT_REST_ACCELERATION_RAD_S2)))
        prefix = f"{where[index]}: " if where is not None else ""
        warnings.append(
            f"{prefix}{event.action} at t = {event.time_s} s while the arm is moving: the "
            f"reference's {reference.joint_names[joint]} has dq_r = "
            f"{sample.velocity[joint]:.3g} rad/s, ddq_r = {sample.acceleration[joint]:.3g} "
            f"rad/s^2 there (at rest: |dq_r| <= {AT_REST_SPEED_RAD_S:g} rad/s and |ddq_r| <= "
            f"{AT_REST_ACCELERATION_RAD_S2:g} rad/s^2 on every joint)")
    return warnings


def _where(path: str, node: yaml.Node) -> str:
    return f"{path}:{node.start_mark.line + 1}"


def _number(path: str, node: yaml.Node, what: str) -> float:
    bad_tags = ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:null")
    if not isinstance(node, yaml.ScalarNode) or node.tag in bad_tags:
        raise WaypointFileError(f"{_where(path, node)}: {what} must be a number")
    try:
        value = float(node.value)
    except ValueError:
        raise WaypointFileError(
            f"{_where(path, node)}: {what} must be a number, got {node.value!r}"
        ) from None
    if not math.isfinite(value):
        raise WaypointFileError(f"{_where(path, node)}: {what} must be finite, got {node.value}")
    return value


def _mapping_get(node: yaml.MappingNode, key: str) -> yaml.Node | None:
    for key_node, value_node in node.value:
        if isinstance(key_node, yaml.ScalarNode) and key_node.value == key:
            return value_node
    return None


def parse_waypoints(text: str, path: str = "<waypoints>", model: ArmModel | None = None
                    ) -> PiecewiseQuintic:
    """The reference of waypoint YAML ``text`` (see :func:`parse_task`)."""
    return parse_task(text, path, model).reference


def parse_task(text: str, path: str = "<waypoints>", model: ArmModel | None = None) -> Task:
    """Parse waypoint YAML ``text``; with ``model``, also check position and velocity limits."""
    try:
        root = yaml.compose(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        raise WaypointFileError(f"{path}{line}: not valid YAML ({error})") from None
    if not isinstance(root, yaml.MappingNode):
        raise WaypointFileError(f"{path}:1: expected a mapping with 'joints' and 'waypoints'")
    joints_node = _mapping_get(root, "joints")
    waypoints_node = _mapping_get(root, "waypoints")
    for key, node in (("joints", joints_node), ("waypoints", waypoints_node)):
        if not isinstance(node, yaml.SequenceNode):
            where = _where(path, node) if node is not None else f"{path}:1"
            raise WaypointFileError(f"{where}: '{key}' must be a list")
    names: list[str] = []
    for name_node in joints_node.value:
        name = name_node.value if isinstance(name_node, yaml.ScalarNode) else None
        if name not in RIGHT_ARM_JOINTS:
            raise WaypointFileError(
                f"{_where(path, name_node)}: unknown joint {name!r}; expected right-arm joints "
                f"{list(RIGHT_ARM_JOINTS)}"
            )
        if name in names:
            raise WaypointFileError(f"{_where(path, name_node)}: joint {name!r} listed twice")
        names.append(name)
    missing = [name for name in RIGHT_ARM_JOINTS if name not in names]
    if missing:
        raise WaypointFileError(f"{_where(path, joints_node)}: missing joints {missing}")
    column = [names.index(name) for name in RIGHT_ARM_JOINTS]
    if len(waypoints_node.value) < 2:
        raise WaypointFileError(f"{_where(path, waypoints_node)}: need at least two waypoints")

    times: list[float] = []
    positions: list[np.ndarray] = []
    events: dict[int, GripperEvent] = {}
    event_where: dict[int, str] = {}
    holding = False
    for entry in waypoints_node.value:
        where = _where(path, entry)
        if not isinstance(entry, yaml.MappingNode):
            raise WaypointFileError(f"{where}: a waypoint must be a mapping {{t: ..., q: [...]}}")
        t_node, q_node = _mapping_get(entry, "t"), _mapping_get(entry, "q")
        if t_node is None or q_node is None:
            raise WaypointFileError(f"{where}: a waypoint needs both 't' and 'q'")
        t = _number(path, t_node, "t")
        if not isinstance(q_node, yaml.SequenceNode):
            raise WaypointFileError(f"{_where(path, q_node)}: 'q' must be a list")
        if len(q_node.value) != len(names):
            raise WaypointFileError(
                f"{_where(path, q_node)}: 'q' has {len(q_node.value)} values for "
                f"{len(names)} joints"
            )
        q_file = [_number(path, value, "q value") for value in q_node.value]
        if times and t <= times[-1]:
            raise WaypointFileError(
                f"{where}: times must increase, got t = {t} after t = {times[-1]}"
            )
        q = np.array([q_file[i] for i in column])
        if model is not None:
            for i, name in enumerate(RIGHT_ARM_JOINTS):
                low, high = model.position_lower[i], model.position_upper[i]
                if not low <= q[i] <= high:
                    raise WaypointFileError(
                        f"{where}: {name} = {q[i]} rad is outside its range [{low:.3f}, {high:.3f}]"
                    )
            if positions:
                speed = MIN_JERK_PEAK_SPEED_FACTOR * np.abs(q - positions[-1]) / (t - times[-1])
                over = np.flatnonzero(speed > model.velocity_limit)
                if over.size:
                    i = int(over[0])
                    raise WaypointFileError(
                        f"{where}: reaching this waypoint needs {speed[i]:.2f} rad/s on "
                        f"{RIGHT_ARM_JOINTS[i]} (limit {model.velocity_limit[i]:.2f}); "
                        f"allow more time"
                    )
        gripper_node = _mapping_get(entry, "gripper")
        if gripper_node is not None:
            action = gripper_node.value if isinstance(gripper_node, yaml.ScalarNode) else None
            at = _where(path, gripper_node)
            if action not in EVENT_ACTIONS:
                raise WaypointFileError(f"{at}: 'gripper' must be one of {list(EVENT_ACTIONS)}, "
                                        f"got {action!r}")
            if action == GRIP and holding:
                raise WaypointFileError(f"{at}: grip at t = {t} while already gripping (two "
                                        "grips in a row)")
            if action == RELEASE and not holding:
                raise WaypointFileError(f"{at}: release at t = {t} without an earlier grip")
            holding = action == GRIP
            events[len(times)] = GripperEvent(t, action)
            event_where[len(times)] = at
        times.append(t)
        positions.append(q)
    reference = PiecewiseQuintic.rest_to_rest(RIGHT_ARM_JOINTS, np.array(times),
                                              np.array(positions))
    return Task(reference, tuple(events.values()),
                tuple(moving_event_warnings(reference, list(events.values()),
                                            list(event_where.values()))))


#: The largest waypoint file read, bytes (a file of 10 000 waypoints is ~1 MB).  The
#: parameter can be set at run time by anyone on the graph: a path to a device or a huge
#: file must cost no more than this.
MAX_WAYPOINT_FILE_BYTES = 4 * 1024 * 1024


def load_task(path: str | Path, model: ArmModel | None = None) -> Task:
    """Read and parse a waypoint file: reference, gripper events, warnings.

    Only a regular file of at most :data:`MAX_WAYPOINT_FILE_BYTES` is read (never more than
    that many bytes of it), as UTF-8.
    """
    path = Path(path)
    try:
        if path.exists() and not path.is_file():  # a device or a pipe would never end
            raise WaypointFileError(f"{path}: not a regular file")
        with path.open("rb") as file:
            data = file.read(MAX_WAYPOINT_FILE_BYTES + 1)
    except OSError as error:
        raise WaypointFileError(f"{path}: cannot read ({error.strerror})") from None
    if len(data) > MAX_WAYPOINT_FILE_BYTES:
        raise WaypointFileError(f"{path}: over {MAX_WAYPOINT_FILE_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise WaypointFileError(f"{path}: not UTF-8 ({error.reason})") from None
    return parse_task(text, str(path), model)


def load_waypoints(path: str | Path, model: ArmModel | None = None) -> PiecewiseQuintic:
    """Read and parse a waypoint file's reference (see :func:`parse_task`)."""
    return load_task(path, model).reference
