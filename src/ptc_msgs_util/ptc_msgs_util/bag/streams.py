"""The recorded streams of a run, each onto the joint-state rows.

The joint states (:func:`joint_states`, the rows), the torque commands (by the stamp of the
state a JointState command answers, or by log time for Baxter's JointCommand), the
controller's channels and the ``/ptc/reference`` samples (by stamp).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptc_msgs_util.bag.decode import Skipped, decode_topic
from ptc_msgs_util.bag.layout import JOINT_STATE_TYPE, JOINT_TRAJECTORY_TYPE
from ptc_msgs_util.bag.samples import (
    NS_PER_S,
    Samples,
    joint_map_indices,
    joint_samples,
    match_stamps,
    num_points,
    point_samples,
    rejection_kind,
    scatter_rows,
    stamps_of,
    values_by_name,
)
from ptc_msgs_util.bag.source import BagReadError, RawBag
from ptc_msgs_util.baxter import (
    CONTROLLER_SCALAR_CHANNELS,
    RIGHT_ARM_JOINTS,
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_SAMPLE,
    TORQUE_MODE,
)
from ptc_msgs_util.cdr import batch_point_stamps
from ptc_msgs_util.joint_map import arm_command_map, arm_state_map


@dataclass
class States:
    stamp_ns: np.ndarray  # sorted
    log_time_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def joint_states(bag: RawBag, skipped: Skipped) -> States:
    recorded = bag.messages(TOPIC_JOINT_STATES)
    samples = joint_samples(bag, TOPIC_JOINT_STATES,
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
    return States(samples.stamp_ns[order], log_time[order],
                   *(samples.values[name][order] for name in ("position", "velocity", "effort")))


def command_torque(bag: RawBag, states: States, notes: list[str],
                    skipped: Skipped) -> tuple[np.ndarray, np.ndarray]:
    """Torque commands onto the state rows, and the stamps (or log times) they came with."""
    recorded = bag.messages(TOPIC_JOINT_COMMAND)
    num_rows = states.stamp_ns.size
    if recorded.msgtype == JOINT_STATE_TYPE:
        samples = joint_samples(bag, TOPIC_JOINT_COMMAND,
                                 decode_topic(bag, TOPIC_JOINT_COMMAND, skipped),
                                 arm_command_map(), "name", {"effort": "effort"},
                                 skipped=skipped)
        rows, which = match_stamps(states.stamp_ns, samples.stamp_ns)
        return scatter_rows(num_rows, rows, samples.values["effort"][which]), samples.stamp_ns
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
                index = joint_map_indices(bag, TOPIC_JOINT_COMMAND, joint_map, names)
                command = values_by_name(bag, TOPIC_JOINT_COMMAND, group.fields["command"], index,
                                   "command", len(names))
            except BagReadError as error:
                skipped.add_error(TOPIC_JOINT_COMMAND, rejection_kind(error), group.rows.size,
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
    return scatter_rows(num_rows, rows, torque[is_torque][answered]), log_time


def controller_channels(bag: RawBag, states: States,
                         skipped: Skipped) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
    """mu1 and the other scalar channels onto the state rows, and the samples' stamps.

    Batched JointTrajectory points (channel names as joint names, values in ``positions``:
    :func:`point_samples`), or, in older bags, one JointState a state (values in
    ``position``).  Channels a message does not name are NaN; names it adds are ignored.
    """
    recorded = bag.messages(TOPIC_CONTROLLER_DIAGNOSTICS)
    if recorded is None:
        return {}, None
    groups = decode_topic(bag, TOPIC_CONTROLLER_DIAGNOSTICS, skipped)
    count = len(recorded.raw)
    batched = recorded.msgtype == JOINT_TRAJECTORY_TYPE
    header = stamps_of(groups, count)
    first = stamps_of([g for g in groups if num_points(g)], count,
                    "points[0].time_from_start") if batched else header
    wanted = [name for name in CONTROLLER_SCALAR_CHANNELS if name != "task_time_s"]
    stamps: list[np.ndarray] = []
    values: dict[str, list[np.ndarray]] = {name: [] for name in wanted}
    for group in groups:
        names = list(group.message.joint_names if batched else group.message.name)
        for k in range(num_points(group) if batched else 1):
            positions = group.fields[f"points[{k}].positions" if batched else "position"]
            if positions.shape[1] != len(names):
                if k == 0:
                    skipped.add(TOPIC_CONTROLLER_DIAGNOSTICS, "wrong lengths", group.rows.size,
                                f"{positions.shape[1]} values for {len(names)} channel names")
                break
            rows = group.rows
            stamps.append(batch_point_stamps(
                header[rows], stamps_of([group], count, f"points[{k}].time_from_start")[rows],
                first[rows]) if batched else header[rows])
            for name in wanted:
                values[name].append(positions[:, names.index(name)] if name in names
                                    else np.full(rows.size, np.nan))
    sample_stamps = np.concatenate(stamps) if stamps else np.zeros(0, np.int64)
    columns = {name: np.concatenate(parts) if parts else np.zeros(0)
               for name, parts in values.items()}
    present = [name for name in wanted if not np.isnan(columns[name]).all()]
    rows, which = match_stamps(states.stamp_ns, sample_stamps)
    num_rows = states.stamp_ns.size
    return ({name: scatter_rows(num_rows, rows, columns[name][which]) for name in present},
            sample_stamps)


@dataclass
class ReferenceSamples:
    """The ``/ptc/reference`` samples: q_r, dq_r, ddq_r by stamp, and their task times."""

    samples: Samples
    time_from_start_s: np.ndarray


def reference_samples(bag: RawBag, skipped: Skipped) -> ReferenceSamples | None:
    if bag.messages(TOPIC_REFERENCE_SAMPLE) is None:
        return None
    groups = decode_topic(bag, TOPIC_REFERENCE_SAMPLE, skipped)
    samples, task_ns = point_samples(bag, TOPIC_REFERENCE_SAMPLE, groups, arm_command_map(),
                                      {"position": "positions", "velocity": "velocities",
                                       "acceleration": "accelerations"}, skipped)
    return ReferenceSamples(samples, task_ns / NS_PER_S)
