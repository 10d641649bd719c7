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

Lost messages per topic are the suite's own publisher's (:func:`recording_losses`): from the
recorder's per-publisher accounts (sequence numbers), else published minus recorded where
the publisher's final count is in the bag (``/diagnostics``), else the gaps in the topic's
stamps (with the median step between distinct stamps as the period, a step of n periods is
n - 1 lost messages); never negative.  Other publishers' messages are counted apart.

The law's parameters are, per parameter: what the caller gives (``law_overrides``), the
controller's recorded parameters (``/ptc/parameters`` or ``/parameter_events``: the value at
the task start, and every later change, in ``params["law_changes"]``), ``/ptc/run_info``,
the caller's defaults (said to be assumed); ``params["law_sources"]`` says which.

Every problem raises :class:`BagReadError` with the bag and what is missing in the message.
"""

from __future__ import annotations

import bisect
import itertools
import json
import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.serde import SerdeError

from ptc_msgs_util.bag.decode import Group, Skipped, decode_topic
from ptc_msgs_util.bag.layout import JOINT_STATE_TYPE, JOINT_TRAJECTORY_TYPE, STRING_TYPE
from ptc_msgs_util.bag.source import BagReadError, RawBag, open_bag
from ptc_msgs_util.baxter import (
    CONTROLLER_SCALAR_CHANNELS,
    RIGHT_ARM_JOINTS,
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_RECORDING_SOURCES,
    TOPIC_REFERENCE_SAMPLE,
    TOPIC_REFERENCE_TRAJECTORY,
    TOPIC_RUN_INFO,
    TORQUE_LIMITS_NM,
    TORQUE_MODE,
)
from ptc_msgs_util.cdr import batch_point_stamps
from ptc_msgs_util.gripper import (
    TOPIC_GRIPPER_EVENTS,
    TOPIC_GRIPPER_STATE,
    GripperEvent,
    carry_intervals,
    events_from_trajectory,
    state_from_json,
)
from ptc_msgs_util.joint_map import JointMap, JointMapError, arm_command_map, arm_state_map
from ptc_msgs_util.parameter_record import (
    TOPIC_PARAMETER_EVENTS,
    TOPIC_PARAMETERS,
    ParameterHistory,
    changes_of_event,
)
from ptc_msgs_util.recording_sources import RecordingSources
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_msgs_util.status import PUBLISHED_COUNTS, ROBOT_STATUS

#: The law's parameters the analysis needs (T, and zeta for zeta T).
REQUIRED_LAW_PARAMETERS = ("terminal_time_s", "zeta")

#: Topics without which no run can be analysed.
REQUIRED_TOPICS = (TOPIC_JOINT_STATES, TOPIC_JOINT_COMMAND)

_NS_PER_S = 1_000_000_000


def lost_messages(stamps_ns: np.ndarray) -> int:
    """Messages missing from a periodic stamp sequence.

    The period is the median step between distinct stamps; a step of n periods means
    n - 1 messages were lost.

    Args:
        stamps_ns: the stamps (or log times) of one topic, ns, in any order.
    """
    stamps = np.unique(np.asarray(stamps_ns, dtype=np.int64))
    if stamps.size < 3:
        return 0
    steps = np.diff(stamps)
    periods = np.rint(steps / np.median(steps)).astype(np.int64)
    return int(np.maximum(periods - 1, 0).sum())


# --- from groups to per-message arrays ----------------------------------------------------------
def _stamps(groups: list[Group], count: int, prefix: str = "header.stamp") -> np.ndarray:
    """Header stamps, ns, (count,)."""
    stamps = np.zeros(count, dtype=np.int64)
    for group in groups:
        stamps[group.rows] = (group.fields[prefix + ".sec"].astype(np.int64) * _NS_PER_S
                              + group.fields[prefix + ".nanosec"])
    return stamps


class _WrongLengths(BagReadError):
    """A message's values do not match its names (the other rejection: bad names)."""


def _rejection_kind(error: BagReadError) -> str:
    return "wrong lengths" if isinstance(error, _WrongLengths) else "bad names"


def _by_name(bag: RawBag, topic: str, values: np.ndarray, index: np.ndarray, what: str,
             num_names: int) -> np.ndarray:
    """Columns ``index`` of ``values`` (n, num_names) as float; NaN if the field is empty."""
    if values.shape[1] == num_names:
        return values[:, index].astype(float)
    if values.shape[1] == 0:
        return np.full((values.shape[0], index.size), np.nan)
    raise _WrongLengths(f"{bag.name}: {topic}: {what} has {values.shape[1]} values for "
                       f"{num_names} names")


def _joint_map_indices(bag: RawBag, topic: str, joint_map: JointMap,
                       names: list[str]) -> np.ndarray:
    try:
        return joint_map.indices(names)
    except JointMapError as error:
        raise BagReadError(f"{bag.name}: {topic}: {error}") from None


@dataclass
class _Samples:
    """Per-message arrays of a topic whose messages name joints or channels."""

    rows: np.ndarray  # which messages of the topic these are (log-time order)
    stamp_ns: np.ndarray
    values: dict[str, np.ndarray]  # field -> (n, J)


def _joint_samples(bag: RawBag, topic: str, groups: list[Group], joint_map: JointMap,
                   names_field: str, value_fields: dict[str, str],
                   skip_foreign: bool = False, skipped: Skipped | None = None) -> _Samples:
    """Stamps and named values of a JointState- or JointTrajectory-like topic.

    Args:
        bag: the bag.
        topic: the topic.
        groups: the topic's messages, decoded.
        joint_map: the joints wanted, in their order.
        names_field: attribute of the message holding the names.
        value_fields: output name -> numeric field path (in the order of the names).
        skip_foreign: drop messages naming none of the wanted joints (another device's).
        skipped: where to count the messages the nodes would reject (unknown or duplicate
            names, wrong lengths, non-finite values on a wanted joint), left out; None: they
            are an error.
    """
    count = len(bag.topics[topic].raw)
    stamps = _stamps(groups, count)
    keep = np.zeros(count, dtype=bool)
    values = {name: np.full((count, len(joint_map.joint_names)), np.nan) for name in value_fields}
    for group in groups:
        names = list(getattr(group.message, names_field))
        if skip_foreign and not set(names) & set(joint_map.joint_names):
            if skipped is not None:
                skipped.add(topic, "another device's joints", group.rows.size,
                            f"names {names[:3]}...")
            continue
        if not all(path in group.fields for path in value_fields.values()):
            continue  # e.g. a trajectory without points
        try:
            index = _joint_map_indices(bag, topic, joint_map, names)
            columns = {name: _by_name(bag, topic, group.fields[path], index, path, len(names))
                       for name, path in value_fields.items()}
        except BagReadError as error:
            if skipped is None:
                raise
            skipped.add_error(topic, _rejection_kind(error), group.rows.size, error)
            continue
        good = np.ones(group.rows.size, dtype=bool)
        if skipped is not None:  # a present field must be finite on the wanted joints
            for name, path in value_fields.items():
                if group.fields[path].shape[1]:
                    good &= np.isfinite(columns[name]).all(axis=1)
            skipped.add(topic, "non-finite values", int((~good).sum()),
                        f"non-finite {', '.join(value_fields.values())} on a right-arm joint")
        for name, column in columns.items():
            values[name][group.rows[good]] = column[good]
        keep[group.rows[good]] = True
    rows = np.flatnonzero(keep)
    return _Samples(rows, stamps[rows], {name: v[rows] for name, v in values.items()})


def _last_per_row(rows: np.ndarray) -> np.ndarray:
    """Indices into ``rows`` of the last occurrence of each distinct row."""
    _, first_of_reversed = np.unique(rows[::-1], return_index=True)
    return rows.size - 1 - first_of_reversed


def _scatter(num_rows: int, rows: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values[i]`` into row ``rows[i]`` of a NaN array; of several on one row, the last."""
    out = np.full((num_rows, *values.shape[1:]), np.nan)
    last = _last_per_row(rows)
    out[rows[last]] = values[last]
    return out


def _match_stamps(state_stamps: np.ndarray, stamps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(row, sample) pairs where a sample's stamp equals a state's (``state_stamps`` sorted)."""
    position = np.searchsorted(state_stamps, stamps)
    inside = position < state_stamps.size
    matched = np.zeros(stamps.size, dtype=bool)
    matched[inside] = state_stamps[position[inside]] == stamps[inside]
    return position[matched], np.flatnonzero(matched)


# --- the pieces of a run -----------------------------------------------------------------------
@dataclass
class _States:
    stamp_ns: np.ndarray  # sorted
    log_time_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def _states(bag: RawBag, skipped: Skipped) -> _States:
    recorded = bag.messages(TOPIC_JOINT_STATES)
    samples = _joint_samples(bag, TOPIC_JOINT_STATES,
                             decode_topic(bag, TOPIC_JOINT_STATES, skipped), arm_state_map(),
                             "name", {"position": "position", "velocity": "velocity",
                                      "effort": "effort"}, skip_foreign=True, skipped=skipped)
    if not samples.rows.size and set(skipped.counts.get(TOPIC_JOINT_STATES, {})) - {
            "another device's joints"}:
        raise BagReadError(f"{bag.name}: no usable joint state: "
                           + "; ".join(note for note in skipped.notes()
                                       if TOPIC_JOINT_STATES in note))
    if not samples.rows.size:
        names = list(bag.deserialize(recorded.raw[0], recorded.msgtype).name)
        raise BagReadError(f"{bag.name}: {TOPIC_JOINT_STATES} names none of the right arm's "
                           f"joints {list(RIGHT_ARM_JOINTS)} (it names {names}): not a "
                           "recording of Baxter's right arm")
    order = np.argsort(samples.stamp_ns, kind="stable")
    log_time = np.asarray(recorded.log_time_ns, dtype=np.int64)[samples.rows]
    if np.isnan(samples.values["position"]).all():
        raise BagReadError(f"{bag.name}: {TOPIC_JOINT_STATES} has no positions")
    return _States(samples.stamp_ns[order], log_time[order],
                   *(samples.values[name][order] for name in ("position", "velocity", "effort")))


def _command_torque(bag: RawBag, states: _States, notes: list[str],
                    skipped: Skipped) -> tuple[np.ndarray, np.ndarray]:
    """Torque commands onto the state rows, and the stamps (or log times) they came with."""
    recorded = bag.messages(TOPIC_JOINT_COMMAND)
    num_rows = states.stamp_ns.size
    if recorded.msgtype == JOINT_STATE_TYPE:
        samples = _joint_samples(bag, TOPIC_JOINT_COMMAND,
                                 decode_topic(bag, TOPIC_JOINT_COMMAND, skipped),
                                 arm_command_map(), "name", {"effort": "effort"},
                                 skipped=skipped)
        rows, which = _match_stamps(states.stamp_ns, samples.stamp_ns)
        return _scatter(num_rows, rows, samples.values["effort"][which]), samples.stamp_ns
    groups = decode_topic(bag, TOPIC_JOINT_COMMAND, skipped)
    count = len(recorded.raw)
    mode = np.zeros(count, dtype=np.int64)
    torque = np.full((count, len(RIGHT_ARM_JOINTS)), np.nan)
    decoded = np.zeros(count, dtype=bool)
    joint_map = arm_command_map()
    for group in groups:
        if (group.fields["mode"] == TORQUE_MODE).any():
            names = list(group.message.names)
            try:
                index = _joint_map_indices(bag, TOPIC_JOINT_COMMAND, joint_map, names)
                command = _by_name(bag, TOPIC_JOINT_COMMAND, group.fields["command"], index,
                                   "command", len(names))
            except BagReadError as error:
                skipped.add_error(TOPIC_JOINT_COMMAND, _rejection_kind(error), group.rows.size,
                                  error)
                continue
            finite = np.isfinite(command).all(axis=1)
            skipped.add(TOPIC_JOINT_COMMAND, "non-finite values", int((~finite).sum()),
                        "non-finite command on a right-arm joint")
            torque[group.rows[finite]] = command[finite]
            mode[group.rows[finite]] = group.fields["mode"][finite]
            decoded[group.rows[finite]] = True
        else:
            mode[group.rows] = group.fields["mode"]
            decoded[group.rows] = True
    log_time = np.asarray(recorded.log_time_ns, dtype=np.int64)[decoded]
    mode, torque = mode[decoded], torque[decoded]
    is_torque = mode == TORQUE_MODE
    if not is_torque.any():
        notes.append(f"{TOPIC_JOINT_COMMAND} has no TORQUE_MODE command (modes "
                     f"{sorted(set(mode.tolist()))}): no torques")
    by_log = np.argsort(states.log_time_ns, kind="stable")
    latest = np.searchsorted(states.log_time_ns[by_log], log_time[is_torque], side="right") - 1
    answered = latest >= 0
    rows = by_log[latest[answered]]
    return _scatter(num_rows, rows, torque[is_torque][answered]), log_time


def _newest_usable(bag: RawBag, topic: str, use: Callable[[object], Any],
                   notes: list[str]) -> Any:
    """``use`` of the newest message of a once-published topic that it accepts (None: none).

    Another publisher on the topic (a user's tool, a left-over node) may have sent something
    else since: each unusable message is named in ``notes`` and the one before is tried.
    """
    recorded = bag.messages(topic)
    if recorded is None:
        return None
    for row in range(len(recorded.raw) - 1, -1, -1):
        try:
            return use(bag.deserialize(recorded.raw[row], recorded.msgtype))
        except (ValueError, KeyError, TypeError, struct.error, SerdeError) as error:
            notes.append(f"{topic}: message {row} unusable ({str(error).split(': ')[-1]}); "
                         "ignored")
    return None


def _run_info(bag: RawBag, notes: list[str]) -> dict:
    def use(message) -> dict:
        info = json.loads(message.data)  # JSONDecodeError is a ValueError
        if not isinstance(info, dict):
            raise ValueError("not a JSON object")
        return info

    return _newest_usable(bag, TOPIC_RUN_INFO, use, notes) or {}


def _parameter_history(bag: RawBag, skipped: Skipped) -> ParameterHistory:
    """Every parameter value the bag recorded, on ``/ptc/parameters`` and ``/parameter_events``."""
    changes = []
    for topic in (TOPIC_PARAMETERS, TOPIC_PARAMETER_EVENTS):
        recorded = bag.messages(topic)
        if recorded is None:
            continue
        for row, raw in enumerate(recorded.raw):
            try:
                changes += changes_of_event(bag.deserialize(raw, recorded.msgtype), topic)
            except (ValueError, KeyError, TypeError, struct.error, SerdeError) as error:
                skipped.add(topic, "undecodable", 1, f"message {row} cannot be decoded ({error})")
    return ParameterHistory(changes)


def _controller_node(history: ParameterHistory, loop: dict, notes: list[str]) -> str | None:
    """The node whose parameters are the law's: the one that recorded T and zeta.

    Several (two controllers in the graph): the robot's commander if it is one of them.
    """
    candidates = history.nodes_with(REQUIRED_LAW_PARAMETERS)
    if len(candidates) <= 1:
        return candidates[0] if candidates else None
    commander = str(loop.get(ROBOT_STATUS, {}).get("commander", ""))
    chosen = next((node for node in candidates if commander.startswith(node)), candidates[0])
    notes.append(f"several nodes recorded the law's parameters ({', '.join(candidates)}); "
                 f"used {chosen}'s")
    return chosen


def _law_params(info: dict, history: ParameterHistory, loop: dict, task_start_ns: int,
                law_defaults: Mapping[str, Any] | None,
                overrides: Mapping[str, tuple[Any, str]] | None, notes: list[str]) -> dict:
    """The recorded scenario with the law's parameters, where each came from, and changes.

    Per parameter, the first of: ``overrides`` (the analysis's flags, a parameter file),
    the controller node's recorded parameters (the value at the task start, and every later
    change), ``/ptc/run_info``'s scenario, ``law_defaults`` (said to be assumed).

    Returns:
        The scenario dict with ``law`` (name -> value at the task start), ``law_sources``
        (name -> where it came from) and ``law_changes`` (``time_s``, ``name``, ``value``,
        ``source`` of each recorded change after the task start, in time order).
    """
    params = dict(info.get("scenario") or {})
    run_info_law = dict(params.get("law") or {})
    if "schedule" in run_info_law:  # bags written before the law was named by its parameters
        run_info_law.setdefault("gain_schedule", run_info_law.pop("schedule"))
    overrides = dict(overrides or {})
    names = list(dict.fromkeys([*REQUIRED_LAW_PARAMETERS, *(law_defaults or {}), *overrides]))
    node = _controller_node(history, loop, notes)
    law: dict[str, Any] = {}
    sources: dict[str, str] = {}
    changes: list[dict] = []
    for name in names:
        recorded = history.at(node, name, task_start_ns) if node is not None else None
        if name in overrides:
            law[name], sources[name] = overrides[name]
            if recorded is not None and recorded.value != law[name]:
                notes.append(f"{name} = {law[name]!r} from {sources[name]} overrides the "
                             f"recorded {recorded.value!r} ({recorded.topic}, {node})")
        elif recorded is not None:
            law[name], sources[name] = recorded.value, f"{recorded.topic} ({node})"
            changes += [{"time_s": (change.stamp_ns - task_start_ns) / _NS_PER_S, "name": name,
                         "value": change.value, "source": f"{change.topic} ({node})"}
                        for change in history.changes_after(node, name, task_start_ns)]
        elif name in run_info_law:
            law[name], sources[name] = run_info_law[name], TOPIC_RUN_INFO
        elif law_defaults is not None and name in law_defaults:
            law[name] = law_defaults[name]
            sources[name] = "assumed: the controller's default"
            notes.append(f"the bag does not record the law's {name}; assumed the controller's "
                         f"default {law[name]}")
        elif name in REQUIRED_LAW_PARAMETERS:
            notes.append(f"the bag does not record the law's {name}")
    for change in sorted(changes, key=lambda change: change["time_s"]):
        notes.append(f"the law's {change['name']} changed to {change['value']!r} at t = "
                     f"{change['time_s']:.3f} s ({change['source']})")
    params["law"] = {**run_info_law, **law}
    params["law_sources"] = sources
    params["law_changes"] = sorted(changes, key=lambda change: change["time_s"])
    return params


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
                stamp = message.timestamp.sec * _NS_PER_S + message.timestamp.nanosec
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
    return _newest_usable(bag, TOPIC_GRIPPER_EVENTS, events_from_trajectory, notes) or ()


def _carrying(states: _States, time_s: np.ndarray, gripper: tuple | None,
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

    The newest usable message (:func:`_newest_usable`).
    """
    return _newest_usable(bag, TOPIC_REFERENCE_TRAJECTORY,
                          lambda message: _spline_of(bag, message), notes)


def _spline_of(bag: RawBag, message) -> PiecewiseQuintic:
    """A reference message's knots as a spline (BagReadError, a ValueError, if unusable)."""
    index = _joint_map_indices(bag, TOPIC_REFERENCE_TRAJECTORY, arm_command_map(),
                               list(message.joint_names))
    points = message.points
    times = np.array([p.time_from_start.sec + p.time_from_start.nanosec / _NS_PER_S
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


#: The suite node that publishes each stream topic: the losses analysis reports are its.
OWN_PUBLISHERS = {TOPIC_JOINT_STATES: "/baxter_sim", TOPIC_JOINT_COMMAND: "/pt_controller",
                  TOPIC_REFERENCE_SAMPLE: "/pt_controller",
                  TOPIC_CONTROLLER_DIAGNOSTICS: "/pt_controller"}
#: Topics whose publisher's final count is one per message (the batched ones are not).
_COUNTED_PER_MESSAGE = (TOPIC_JOINT_STATES, TOPIC_JOINT_COMMAND)


def recording_sources(bag: RawBag) -> RecordingSources | None:
    """The recorder's newest per-publisher accounts in the bag (None: the bag has none)."""
    newest = _newest_sources(bag)
    return newest[0] if newest is not None else None


def _newest_sources(bag: RawBag) -> tuple[RecordingSources, int] | None:
    """The newest readable accounts and their log time, ns (None: the bag has none)."""
    recorded = bag.messages(TOPIC_RECORDING_SOURCES)
    if recorded is None:
        return None
    for raw, log_time_ns in zip(reversed(recorded.raw), reversed(recorded.log_time_ns),
                                strict=True):
        try:
            return (RecordingSources.from_json(bag.deserialize(raw, recorded.msgtype).data),
                    log_time_ns)
        except (ValueError, TypeError, struct.error, SerdeError):
            continue
    return None


def _recorded_after(bag: RawBag, topic: str, log_time_ns: int) -> int:
    """How many of ``topic``'s messages the bag logged after ``log_time_ns``."""
    recorded = bag.messages(topic)
    if recorded is None:
        return 0
    return len(recorded.log_time_ns) - bisect.bisect_right(recorded.log_time_ns, log_time_ns)


@dataclass
class Losses:
    """What a recording lacks of the suite's own publishers, and what others added.

    Attributes:
        lost: topic -> messages of the suite's publisher (OWN_PUBLISHERS) the recording
            lacks, never negative.
        foreign: topic -> other publisher (node name) -> messages of it recorded.
        source: how they were counted.
    """

    lost: dict[str, int]
    foreign: dict[str, dict[str, int]]
    source: str


def recording_losses(bag: RawBag, stamped: Mapping[str, np.ndarray], loop: dict,
                     notes: list[str]) -> Losses:
    """Losses per publisher (:class:`Losses`) of the topics in ``stamped``.

    With the recorder's accounts (``/ptc/recording/sources``): each publisher's own sequence
    numbers say what it lost (:meth:`PublisherAccount.lost`; for states and commands the
    tail after the last recorded one too, from the publisher's final count on
    /diagnostics), and other publishers' messages are counted apart.  Without (an older
    bag, another recorder's): published minus recorded where the publisher's final count is
    in the bag, else the gaps in the stamps, never below zero; a bag that holds more than
    was published says so in ``notes`` (other publishers, or a count older than the end).
    """
    newest = _newest_sources(bag)
    sources, sources_log_time_ns = newest if newest is not None else (None, 0)
    lost: dict[str, int] = {}
    foreign: dict[str, dict[str, int]] = {}
    for topic, stamps in stamped.items():
        reporter, key = PUBLISHED_COUNTS.get(topic, ("", ""))
        published = loop.get(reporter, {}).get(key)
        published = int(published) if published is not None and str(published).isdigit() \
            else None
        own, others = (sources.own_and_foreign(topic, OWN_PUBLISHERS.get(topic, ""))
                       if sources is not None and topic in sources.topics else (None, {}))
        if others:
            foreign[topic] = others
        if own is not None and own.lost() is not None:
            # A recording that ended without its final accounts (a killed recorder, then
            # repaired) logged messages after its newest accounts: they are the own
            # publisher's where those accounts saw no other (else they cannot be told apart).
            after = _recorded_after(bag, topic, sources_log_time_ns)
            if after and others:
                notes.append(f"{topic}: {after} messages recorded after the recorder's last "
                             "accounts, with other publishers on the topic: not counted as "
                             "the suite's own")
            own_recorded_after = 0 if others else after
            counted = published if topic in _COUNTED_PER_MESSAGE else None
            if counted is not None:
                counted = max(0, counted - own_recorded_after)
            lost[topic] = own.lost(counted)
        elif published is not None:
            lost[topic] = max(0, published - int(stamps.size))
            if stamps.size > published:
                notes.append(f"{topic}: {stamps.size} messages recorded, {published} published "
                             f"by {reporter.split(':')[0]}: the bag holds other publishers' "
                             "messages too (or the count is older than the recording's end)")
        else:
            lost[topic] = lost_messages(stamps)
    source = ("the recorder's per-publisher accounts" if sources is not None else
              "published counts and stamp gaps (no per-publisher accounts in the bag)")
    return Losses(lost, foreign, source)


def _loop_statistics(bag: RawBag) -> dict:
    """The last status of each reporter on ``/diagnostics``.

    The robot's loop statistics, the controller's counts, the recorder's: status name ->
    level, message, key/values.
    """
    recorded = bag.messages(TOPIC_DIAGNOSTICS)
    if recorded is None:
        return {}
    latest: dict = {}
    for raw in recorded.raw:
        for status in bag.deserialize(raw, recorded.msgtype).status:
            latest[status.name] = {"level": int(status.level), "message": status.message,
                                   **{pair.key: pair.value for pair in status.values}}
    return latest


def _point_samples(bag: RawBag, topic: str, groups: list[Group], joint_map: JointMap,
                   value_fields: dict[str, str],
                   skipped: Skipped) -> tuple[_Samples, np.ndarray]:
    """Every point of a topic of batched JointTrajectories, and each point's task time, ns.

    ``/ptc/reference`` and ``/ptc/controller/diagnostics`` carry one point per answered state
    (:class:`~ptc_msgs_util.cdr.SampleBatchWriter`; one point a message in older bags): a
    point's stamp is the header's plus its ``time_from_start`` minus the first point's.
    ``value_fields``: output name -> the point's field (``positions``, ...).  A message the
    nodes would reject is counted once in ``skipped`` (by its first point).
    """
    count = len(bag.topics[topic].raw)
    header = _stamps(groups, count)
    first = _stamps([g for g in groups if "points[0].time_from_start.sec" in g.fields], count,
                    "points[0].time_from_start")
    parts, task_times = [], []
    for k in range(max((_num_points(group) for group in groups), default=0)):
        with_point = [g for g in groups if _num_points(g) > k]
        samples = _joint_samples(
            bag, topic, with_point, joint_map, "joint_names",
            {name: f"points[{k}].{field}" for name, field in value_fields.items()},
            skipped=skipped if k == 0 else Skipped())
        task_ns = _stamps(with_point, count, f"points[{k}].time_from_start")[samples.rows]
        samples.stamp_ns = batch_point_stamps(header[samples.rows], task_ns,
                                              first[samples.rows])
        parts.append(samples)
        task_times.append(task_ns)
    if not parts:
        return _Samples(np.zeros(0, np.intp), np.zeros(0, np.int64),
                        {name: np.zeros((0, len(joint_map.joint_names)))
                         for name in value_fields}), np.zeros(0, np.int64)
    return (_Samples(np.concatenate([part.rows for part in parts]),
                     np.concatenate([part.stamp_ns for part in parts]),
                     {name: np.concatenate([part.values[name] for part in parts])
                      for name in value_fields}),
            np.concatenate(task_times))


def _num_points(group: Group) -> int:
    """How many points the messages of a JointTrajectory group hold."""
    return next(k for k in itertools.count()
                 if f"points[{k}].time_from_start.sec" not in group.fields)


def _controller_channels(bag: RawBag, states: _States,
                         skipped: Skipped) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
    """mu1 and the other scalar channels onto the state rows, and the samples' stamps.

    Batched JointTrajectory points (channel names as joint names, values in ``positions``:
    :func:`_point_samples`), or, in older bags, one JointState a state (values in
    ``position``).  Channels a message does not name are NaN; names it adds are ignored.
    """
    recorded = bag.messages(TOPIC_CONTROLLER_DIAGNOSTICS)
    if recorded is None:
        return {}, None
    groups = decode_topic(bag, TOPIC_CONTROLLER_DIAGNOSTICS, skipped)
    count = len(recorded.raw)
    batched = recorded.msgtype == JOINT_TRAJECTORY_TYPE
    header = _stamps(groups, count)
    first = _stamps([g for g in groups if _num_points(g)], count,
                    "points[0].time_from_start") if batched else header
    wanted = [name for name in CONTROLLER_SCALAR_CHANNELS if name != "task_time_s"]
    stamps: list[np.ndarray] = []
    values: dict[str, list[np.ndarray]] = {name: [] for name in wanted}
    for group in groups:
        names = list(group.message.joint_names if batched else group.message.name)
        for k in range(_num_points(group) if batched else 1):
            positions = group.fields[f"points[{k}].positions" if batched else "position"]
            if positions.shape[1] != len(names):
                if k == 0:
                    skipped.add(TOPIC_CONTROLLER_DIAGNOSTICS, "wrong lengths", group.rows.size,
                                f"{positions.shape[1]} values for {len(names)} channel names")
                break
            rows = group.rows
            stamps.append(batch_point_stamps(
                header[rows], _stamps([group], count, f"points[{k}].time_from_start")[rows],
                first[rows]) if batched else header[rows])
            for name in wanted:
                values[name].append(positions[:, names.index(name)] if name in names
                                    else np.full(rows.size, np.nan))
    sample_stamps = np.concatenate(stamps) if stamps else np.zeros(0, np.int64)
    columns = {name: np.concatenate(parts) if parts else np.zeros(0)
               for name, parts in values.items()}
    present = [name for name in wanted if not np.isnan(columns[name]).all()]
    rows, which = _match_stamps(states.stamp_ns, sample_stamps)
    num_rows = states.stamp_ns.size
    return ({name: _scatter(num_rows, rows, columns[name][which]) for name in present},
            sample_stamps)


@dataclass
class _ReferenceSamples:
    """The ``/ptc/reference`` samples: q_r, dq_r, ddq_r by stamp, and their task times."""

    samples: _Samples
    time_from_start_s: np.ndarray


def _reference_samples(bag: RawBag, skipped: Skipped) -> _ReferenceSamples | None:
    if bag.messages(TOPIC_REFERENCE_SAMPLE) is None:
        return None
    groups = decode_topic(bag, TOPIC_REFERENCE_SAMPLE, skipped)
    samples, task_ns = _point_samples(bag, TOPIC_REFERENCE_SAMPLE, groups, arm_command_map(),
                                      {"position": "positions", "velocity": "velocities",
                                       "acceleration": "accelerations"}, skipped)
    return _ReferenceSamples(samples, task_ns / _NS_PER_S)


def _task_start(states: _States, info: dict, recorded: _ReferenceSamples | None,
                task_start_s: float | None) -> tuple[int, str] | None:
    """The task start stamp, ns, and where it came from (None if nothing says)."""
    if task_start_s is not None:
        return (int(states.stamp_ns[0]) + int(round(task_start_s * _NS_PER_S)),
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
            recorded.time_from_start_s[first] * _NS_PER_S))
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


def _reference(states: _States, time_s: np.ndarray, recorded: _ReferenceSamples | None,
               spline: PiecewiseQuintic | None, spline_source: str) -> _Reference:
    """q_r, dq_r, ddq_r per state row: the sample with its stamp, else the spline at t."""
    num_rows = states.stamp_ns.size
    shape = (num_rows, len(RIGHT_ARM_JOINTS))
    position, velocity, acceleration = (np.full(shape, np.nan) for _ in range(3))
    known = np.zeros(num_rows, dtype=bool)
    sources = []
    if recorded is not None:
        rows, which = _match_stamps(states.stamp_ns, recorded.samples.stamp_ns)
        position, velocity, acceleration = (
            _scatter(num_rows, rows, recorded.samples.values[name][which])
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
    for topic in REQUIRED_TOPICS:
        if bag.messages(topic) is None:
            where = "has no messages on" if topic in bag.topics else "has no topic"
            raise BagReadError(f"{path}: the bag {where} {topic} (it records "
                               f"{sorted(t for t, r in bag.topics.items() if r.raw) or 'none'})")
    notes = list(bag.notes)
    skipped = Skipped()
    states = _states(bag, skipped)
    torque, command_stamps = _command_torque(bag, states, notes, skipped)
    info = _run_info(bag, notes)
    history = _parameter_history(bag, skipped)

    recorded = _reference_samples(bag, skipped)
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
    loop = _loop_statistics(bag)
    params = _law_params(info, history, loop, task_start_ns, law_defaults, law_overrides, notes)
    time_s = (states.stamp_ns - task_start_ns) / _NS_PER_S
    reference = _reference(states, time_s, recorded, spline, spline_source)
    channels, channel_stamps = _controller_channels(bag, states, skipped)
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
            "unanswered_states": lost_messages(command_stamps),
            "states_without_reference": dropped,
            "reference_source": reference.source,
            "task_start_source": task_start_source,
            "command_type": bag.topics[TOPIC_JOINT_COMMAND].msgtype,
            "skipped": skipped.counts,
            "notes": notes,
        },
    )


def publisher_accounts(path: str | Path) -> RecordingSources | None:
    """The recorder's per-publisher accounts of a bag (None: it has none).

    Raises:
        BagReadError: the bag cannot be opened.
    """
    return recording_sources(open_bag(Path(path)))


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
        states = _states(bag, skipped)
        if bag.messages(TOPIC_JOINT_COMMAND) is not None:
            _command_torque(bag, states, notes, skipped)
        _controller_channels(bag, states, skipped)
    _reference_samples(bag, skipped)
    _parameter_history(bag, skipped)
    _gripper_states(bag, skipped)
    return skipped
