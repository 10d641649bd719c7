"""Aligning a recorded run's topics into :class:`RunData`: rosbag2 (MCAP, sqlite3) and ROS 1.

The layout is the one of :mod:`ptc_msgs_util.bag.layout`; a real Baxter's ROS 1 recording
(``/robot/joint_states`` and ``baxter_core_msgs/JointCommand`` only) reads too.  The bag is
opened by :mod:`~ptc_msgs_util.bag.source` and each topic decoded in bulk by
:mod:`~ptc_msgs_util.bag.decode`; joints are mapped by name, never by index.

Rows are the joint-state samples, sorted by header stamp.  Onto them go:

* the command torque: a ``sensor_msgs/JointState`` command carries the stamp of the state it
  answers (matched exactly); a ``baxter_core_msgs/JointCommand`` has no header, so it answers
  the latest state received (log time) at or before it, and only ``TORQUE_MODE`` counts;
* the reference: the ``/ptc/reference`` sample with the state's stamp, else the reference
  spline (``waypoints``, else the bag's ``/ptc/reference_trajectory`` knots) at the task time;
  states with neither are dropped (counted in ``extra["states_without_reference"]``);
* the controller's channels (mu1, ...) of ``/ptc/controller/diagnostics``, by stamp.

Task time is ``(stamp - task_start) / 1e9`` s.  The task start is, in this order: the
``task_start_s`` argument (s after the first joint state), ``task_start_stamp_ns`` of
``/ptc/run_info``, the stamp of the first ``/ptc/reference`` sample at ``time_from_start`` 0,
else the earliest sample's stamp minus its ``time_from_start`` (a recording that joined late).

The pieces: per-message arrays (:mod:`~ptc_msgs_util.bag.samples`), the streams onto the
state rows (:mod:`~ptc_msgs_util.bag.streams`), the law's parameters and where each came from
(:mod:`~ptc_msgs_util.bag.provenance`), losses per publisher
(:mod:`~ptc_msgs_util.bag.losses`).

Every problem raises :class:`BagReadError` with the bag and what is missing in the message.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.serde import SerdeError

from ptc_msgs_util.bag.decode import Skipped
from ptc_msgs_util.bag.layout import STRING_TYPE
from ptc_msgs_util.bag.losses import leave_out_strangers, recording_losses, stamp_gaps
from ptc_msgs_util.bag.provenance import (
    law_params,
    loop_statistics,
    newest_usable,
    parameter_history,
    run_info,
)
from ptc_msgs_util.bag.samples import NS_PER_S, joint_map_indices, match_stamps, scatter_rows
from ptc_msgs_util.bag.source import BagReadError, RawBag, open_bag
from ptc_msgs_util.bag.streams import (
    ReferenceSamples,
    States,
    command_torque,
    controller_channels,
    joint_states,
    reference_samples,
)
from ptc_msgs_util.baxter import (
    RIGHT_ARM_JOINTS,
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_SAMPLE,
    TOPIC_REFERENCE_TRAJECTORY,
    TOPIC_RUN_INFO,
    TORQUE_LIMITS_NM,
)
from ptc_msgs_util.gripper import (
    TOPIC_GRIPPER_EVENTS,
    TOPIC_GRIPPER_STATE,
    GripperEvent,
    carry_intervals,
    events_from_trajectory,
    state_from_json,
)
from ptc_msgs_util.joint_map import arm_command_map
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic

#: Topics without which no run can be analysed.
REQUIRED_TOPICS = (TOPIC_JOINT_STATES, TOPIC_JOINT_COMMAND)


def _gripper_states(bag: RawBag, skipped: Skipped) -> tuple[np.ndarray, np.ndarray] | None:
    """(timestamps ns, gripping) of the gripper's state messages, by timestamp; None: none."""
    recorded = bag.messages(TOPIC_GRIPPER_STATE)
    if recorded is None:
        return None
    stamps, gripping = [], []
    for row, raw in enumerate(recorded.raw):
        try:
            message = bag.deserialize(raw, recorded.msgtype)
            if recorded.msgtype == STRING_TYPE:
                state = state_from_json(message.data)
                stamp, held = state.timestamp_ns, bool(state.gripping)
            else:
                stamp = message.timestamp.sec * NS_PER_S + message.timestamp.nanosec
                held = int(message.gripping) == 1
        except (ValueError, KeyError, TypeError, struct.error, SerdeError) as error:
            skipped.add(TOPIC_GRIPPER_STATE, "undecodable", 1,
                        f"message {row} is not a gripper state ({error})")
            continue
        stamps.append(stamp)
        gripping.append(held)
    if not stamps:
        return None
    order = np.argsort(np.asarray(stamps, dtype=np.int64), kind="stable")
    return np.asarray(stamps, dtype=np.int64)[order], np.asarray(gripping, dtype=bool)[order]


def _gripper_events(bag: RawBag, notes: list[str]) -> tuple[GripperEvent, ...]:
    return newest_usable(bag, TOPIC_GRIPPER_EVENTS, events_from_trajectory, notes) or ()


def _carrying(states: States, time_s: np.ndarray, gripper: tuple | None,
              events: tuple[GripperEvent, ...]) -> tuple[np.ndarray | None, str]:
    """Per state row, whether the gripper held the object, and where that came from.

    The gripper's own state (the latest at or before each joint state's stamp), else the
    task's events (grip to release, in task time), else unknown (None).
    """
    if gripper is not None:
        stamps, gripping = gripper
        latest = np.searchsorted(stamps, states.stamp_ns, side="right") - 1
        held = np.zeros(states.stamp_ns.size, dtype=bool)
        known = latest >= 0
        held[known] = gripping[latest[known]]
        return held, f"{TOPIC_GRIPPER_STATE} gripping"
    if events:
        held = np.zeros(time_s.size, dtype=bool)
        for start, end in carry_intervals(list(events)):
            held |= (time_s >= start) & (time_s < end)
        return held, f"{TOPIC_GRIPPER_EVENTS} (grip to release)"
    return None, "no gripper record"


def _reference_spline(bag: RawBag, notes: list[str]) -> PiecewiseQuintic | None:
    """The reference knots of ``/ptc/reference_trajectory``, as the spline the controller used.

    The newest usable message (:func:`newest_usable`).
    """
    return newest_usable(bag, TOPIC_REFERENCE_TRAJECTORY,
                          lambda message: _spline_of(bag, message), notes)


def _spline_of(bag: RawBag, message) -> PiecewiseQuintic:
    """A reference message's knots as a spline (BagReadError, a ValueError, if unusable)."""
    index = joint_map_indices(bag, TOPIC_REFERENCE_TRAJECTORY, arm_command_map(),
                               list(message.joint_names))
    points = message.points
    times = np.array([p.time_from_start.sec + p.time_from_start.nanosec / NS_PER_S
                      for p in points])

    def knots(attribute: str) -> np.ndarray | None:
        rows = [np.asarray(getattr(p, attribute), dtype=float) for p in points]
        if any(row.size == 0 for row in rows):
            return None
        return np.array([row[index] for row in rows])

    try:
        return PiecewiseQuintic(RIGHT_ARM_JOINTS, times, knots("positions"),
                                knots("velocities"), knots("accelerations"))
    except (ValueError, TypeError) as error:
        raise BagReadError(f"{bag.name}: {TOPIC_REFERENCE_TRAJECTORY}: not a usable reference "
                           f"({error})") from None


def _task_start(states: States, info: dict, recorded: ReferenceSamples | None,
                task_start_s: float | None) -> tuple[int, str] | None:
    """The task start stamp, ns, and where it came from (None if nothing says)."""
    if task_start_s is not None:
        return (int(states.stamp_ns[0]) + int(round(task_start_s * NS_PER_S)),
                f"--task-start {task_start_s:g} s after the first joint state")
    if isinstance(info.get("task_start_stamp_ns"), int):
        return info["task_start_stamp_ns"], f"{TOPIC_RUN_INFO} task_start_stamp_ns"
    if recorded is not None and recorded.samples.stamp_ns.size:
        at_zero = np.flatnonzero(recorded.time_from_start_s == 0.0)
        if at_zero.size:
            return (int(recorded.samples.stamp_ns[at_zero].min()),
                    f"the {TOPIC_REFERENCE_SAMPLE} sample at time_from_start 0")
        # A recorder that joined after the task started: every sample says its task time.
        first = int(np.argmin(recorded.time_from_start_s))
        start = int(recorded.samples.stamp_ns[first]) - int(round(
            recorded.time_from_start_s[first] * NS_PER_S))
        return (start, f"the first {TOPIC_REFERENCE_SAMPLE} sample (stamp - time_from_start "
                       f"{recorded.time_from_start_s[first]:.3f} s; the recording joined after "
                       "the task started)")
    return None


@dataclass
class _Reference:
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    known: np.ndarray  # (N,) bool: the state has a reference
    source: str


def _reference(states: States, time_s: np.ndarray, recorded: ReferenceSamples | None,
               spline: PiecewiseQuintic | None, spline_source: str) -> _Reference:
    """q_r, dq_r, ddq_r per state row: the sample with its stamp, else the spline at t."""
    num_rows = states.stamp_ns.size
    shape = (num_rows, len(RIGHT_ARM_JOINTS))
    position, velocity, acceleration = (np.full(shape, np.nan) for _ in range(3))
    known = np.zeros(num_rows, dtype=bool)
    sources = []
    if recorded is not None:
        rows, which = match_stamps(states.stamp_ns, recorded.samples.stamp_ns)
        position, velocity, acceleration = (
            scatter_rows(num_rows, rows, recorded.samples.values[name][which])
            for name in ("position", "velocity", "acceleration"))
        known[rows] = True
        sources.append(f"{TOPIC_REFERENCE_SAMPLE} samples")
    if spline is not None and not known.all():
        missing = ~known
        position[missing], velocity[missing], acceleration[missing] = spline.sample_many(
            time_s[missing])
        known[:] = True
        sources.append(f"{spline_source} at {int(missing.sum())} states" if sources
                       else spline_source)
    return _Reference(position, velocity, acceleration, known, ", ".join(sources))


def read_run(path: str | Path, waypoints: PiecewiseQuintic | None = None,
             task_start_s: float | None = None, label: str | None = None,
             law_defaults: Mapping[str, Any] | None = None,
             law_overrides: Mapping[str, tuple[Any, str]] | None = None) -> RunData:
    """Read a recorded run (rosbag2 directory or file, or ROS 1 ``.bag``) as aligned series.

    Args:
        path: the bag directory (rosbag2), its .mcap/.db3 file, or a ROS 1 .bag file.
        waypoints: the reference, for bags that record none (a real robot's); evaluated at
            task time where a state has no ``/ptc/reference`` sample.  Takes precedence over
            the bag's ``/ptc/reference_trajectory``.
        task_start_s: the task start, s after the first joint-state stamp; takes precedence
            over what the bag says.
        label: the run's name in legends; the bag's name by default.
        law_defaults: the law's parameters (at least T, ``terminal_time_s``, and ``zeta``)
            for a bag that does not record them (the controller's defaults, say; said to be
            assumed); without them such a bag's run has none (a note says so), and cannot be
            summarised.
        law_overrides: name -> (value, where it came from) of law parameters given by the
            user (``ptc analyze --zeta``, ``--params FILE``); they win over the bag's.

    Returns:
        The run.  ``extra`` holds ``bag``, ``loop`` (the last status of each reporter on
        ``/diagnostics``), ``lost_messages`` (per topic: the suite's own publisher's, >= 0),
        ``foreign_messages`` (per topic, other publishers' recorded), ``unanswered_states``,
        ``states_without_reference``, ``reference_source``,
        ``task_start_source``, ``command_type`` and ``notes`` (what was assumed, for people).

    Raises:
        BagReadError: the bag cannot be read or lacks what the analysis needs.
    """
    path = Path(path)
    bag = open_bag(path)
    left_out = leave_out_strangers(bag)  # a stranger's well-formed state is no row of the run
    for topic in REQUIRED_TOPICS:
        if bag.messages(topic) is None:
            where = "has no messages on" if topic in bag.topics else "has no topic"
            raise BagReadError(f"{path}: the bag {where} {topic} (it records "
                               f"{sorted(t for t, r in bag.topics.items() if r.raw) or 'none'})")
    notes = list(bag.notes) + [f"{topic}: {count} messages of other publishers left out"
                               for topic, count in left_out.items()]
    skipped = Skipped()
    states = joint_states(bag, skipped)
    torque, command_stamps = command_torque(bag, states, notes, skipped)
    info = run_info(bag, notes)
    history = parameter_history(bag, skipped)

    recorded = reference_samples(bag, skipped)
    if waypoints is not None:
        spline, spline_source = waypoints, "the waypoints"
    else:
        spline, spline_source = (_reference_spline(bag, notes),
                                 f"{TOPIC_REFERENCE_TRAJECTORY} knots")
    if recorded is None and spline is None:
        raise BagReadError(f"{path}: no reference: the bag has no {TOPIC_REFERENCE_SAMPLE} and no "
                           f"{TOPIC_REFERENCE_TRAJECTORY}; pass the task's waypoints "
                           "(--waypoints FILE) and its start (--task-start S)")
    start = _task_start(states, info, recorded, task_start_s)
    if start is None:
        raise BagReadError(f"{path}: no task start: the bag has no {TOPIC_RUN_INFO} "
                           f"task_start_stamp_ns and no {TOPIC_REFERENCE_SAMPLE} sample at "
                           "time_from_start 0; pass --task-start S (s after the first joint "
                           "state)")
    task_start_ns, task_start_source = start
    loop = loop_statistics(bag)
    params = law_params(info, history, loop, task_start_ns, law_defaults, law_overrides, notes)
    time_s = (states.stamp_ns - task_start_ns) / NS_PER_S
    reference = _reference(states, time_s, recorded, spline, spline_source)
    channels, channel_stamps = controller_channels(bag, states, skipped)
    carrying, carrying_source = _carrying(states, time_s, _gripper_states(bag, skipped),
                                          _gripper_events(bag, notes))
    notes.extend(skipped.notes())

    keep = reference.known
    dropped = int((~keep).sum())
    if dropped:
        notes.append(f"{dropped} joint states have no {TOPIC_REFERENCE_SAMPLE} sample and "
                     "there is no spline to evaluate: left out")
    if not keep.any():
        raise BagReadError(f"{path}: no joint state has a {TOPIC_REFERENCE_SAMPLE} sample with "
                           "its stamp; pass --waypoints FILE to evaluate the reference")
    stamped = {TOPIC_JOINT_STATES: states.stamp_ns, TOPIC_JOINT_COMMAND: command_stamps}
    if recorded is not None:
        stamped[TOPIC_REFERENCE_SAMPLE] = recorded.samples.stamp_ns
    if channel_stamps is not None:
        stamped[TOPIC_CONTROLLER_DIAGNOSTICS] = channel_stamps
    losses = recording_losses(bag, stamped, loop, notes)
    return RunData(
        label=label or (path.stem if path.is_file() else path.name),
        joint_names=RIGHT_ARM_JOINTS,
        time_s=time_s[keep],
        position=states.position[keep],
        velocity=states.velocity[keep],
        reference_position=reference.position[keep],
        reference_velocity=reference.velocity[keep],
        reference_acceleration=reference.acceleration[keep],
        command_torque=torque[keep],
        applied_torque=states.effort[keep],
        diagnostics={name: values[keep] for name, values in channels.items()},
        torque_limit_nm=TORQUE_LIMITS_NM.copy(),
        params=params,
        carrying=carrying[keep] if carrying is not None else None,
        extra={
            "carrying_source": carrying_source,
            "bag": str(path),
            "loop": loop,
            "lost_messages": losses.lost,
            "foreign_messages": losses.foreign,
            "losses_source": losses.source,
            "unanswered_states": stamp_gaps(command_stamps),
            "states_without_reference": dropped,
            "reference_source": reference.source,
            "task_start_source": task_start_source,
            "command_type": bag.topics[TOPIC_JOINT_COMMAND].msgtype,
            "skipped": skipped.counts,
            "notes": notes,
        },
    )


def rejected_messages(path: str | Path) -> Skipped:
    """What analysis of the bag would skip, per topic and kind (``ptc bag check``).

    The same checks as :func:`read_run` (undecodable bytes, wrong lengths, unknown or
    duplicate names, non-finite values, another device's joints) on every topic the suite
    analyses, without needing what an analysis needs (a reference, a task start).

    Raises:
        BagReadError: the bag cannot be opened, or none of its joint states is usable.
    """
    bag = open_bag(Path(path))
    skipped = Skipped()
    notes: list[str] = []
    if bag.messages(TOPIC_JOINT_STATES) is not None:
        states = joint_states(bag, skipped)
        if bag.messages(TOPIC_JOINT_COMMAND) is not None:
            command_torque(bag, states, notes, skipped)
        controller_channels(bag, states, skipped)
    reference_samples(bag, skipped)
    parameter_history(bag, skipped)
    _gripper_states(bag, skipped)
    return skipped
