"""The offline run's bag: a simulated run written in the recorder's layout.

``ptc simulate --bag`` writes what the ROS recording of the same run would hold, so
``ptc analyze`` and ``ptc bag check`` read both alike.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ptc_msgs_util.bag.layout import LATCHED_TOPICS, SUITE_TOPIC_TYPES
from ptc_msgs_util.bag.message_builders import (
    gripper_events_message,
    joint_state_message,
    string_message,
    trajectory_message,
)
from ptc_msgs_util.bag.scene import SceneWriter
from ptc_msgs_util.bag.writer import BagWriter
from ptc_msgs_util.baxter import (
    BAXTER_JOINT_STATE_ORDER,
    CONTROLLER_DIAGNOSTIC_CHANNELS,
    CONTROLLER_SAMPLE_BATCH,
    CONTROLLER_SCALAR_CHANNELS,
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_SAMPLE,
    TOPIC_REFERENCE_TRAJECTORY,
    TOPIC_RUN_INFO,
)
from ptc_msgs_util.cdr import SampleBatchWriter
from ptc_msgs_util.gripper import (
    HOLD_FORCE_PERCENT,
    HOLD_POSITION,
    POSITION_OPEN,
    TOPIC_GRIPPER_EVENTS,
    TOPIC_GRIPPER_STATE,
    GripperEvent,
    GripperState,
)
from ptc_msgs_util.robot_scene import RobotScene
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic

_EMPTY = np.zeros(0)
#: Samples between two gripper states in an offline bag (100 Hz at 1 kHz).
GRIPPER_STATE_EVERY = 10


def offline_gripper_state(stamp_ns: int, holding: bool) -> GripperState:
    """What the simulated gripper reports when it holds the object or not."""
    return GripperState(timestamp_ns=stamp_ns, enabled=True, calibrated=True, ready=True,
                        moving=False, gripping=holding, missed=False, error=False,
                        position=HOLD_POSITION if holding else POSITION_OPEN,
                        force=HOLD_FORCE_PERCENT if holding else 0.0,
                        command="grip" if holding else "release", command_sender="offline",
                        command_sequence=0)


def write_offline_bag(path: str | Path, run: RunData, reference: PiecewiseQuintic,
                      run_info: dict, full_state_position: dict[str, float] | None = None,
                      scene: RobotScene | None = None,
                      gripper_events: tuple[GripperEvent, ...] = (),
                      sample_batch: int = CONTROLLER_SAMPLE_BATCH) -> dict[str, int]:
    """Write an offline run in the suite's layout; returns the message count per topic.

    ``/ptc/reference`` and ``/ptc/controller/diagnostics`` go in batches of
    ``sample_batch`` states, as the controller sends them.

    Stamps are the run's task time (the offline clock starts at 0 ns with the task).
    Joints the run does not simulate appear on ``/robot/joint_states`` at rest
    (``full_state_position`` gives their positions; 0 otherwise), as the real robot lists all.
    With ``scene``, the bag also gets ``/robot_description``, ``/tf_static`` and ``/tf``
    (:mod:`ptc_msgs_util.bag.scene`), as the recorder writes them.  With ``gripper_events``,
    ``/ptc/gripper_events``, and the gripper's state from ``run.carrying`` (the
    std_msgs/String JSON form) at 100 Hz and at each change.
    """
    stamps = np.round(run.time_s * 1e9).astype(np.int64)
    arm_index = [BAXTER_JOINT_STATE_ORDER.index(name) for name in run.joint_names]
    rest = np.array([(full_state_position or {}).get(name, 0.0)
                     for name in BAXTER_JOINT_STATE_ORDER])
    full_names = list(BAXTER_JOINT_STATE_ORDER)
    arm_names = list(run.joint_names)
    references = SampleBatchWriter(arm_names, ("positions", "velocities", "accelerations"),
                                   sample_batch)
    diagnostics = SampleBatchWriter(CONTROLLER_DIAGNOSTIC_CHANNELS, ("positions",),
                                    sample_batch)
    with BagWriter(path) as bag:
        for topic, msgtype in SUITE_TOPIC_TYPES.items():
            bag.add_topic(topic, msgtype, latched=topic in LATCHED_TOPICS)
        scene_writer = SceneWriter(bag, scene) if scene is not None else None
        if scene_writer is not None:
            scene_writer.add_reference(int(stamps[0]), reference)
        first = int(stamps[0])
        bag.write(TOPIC_RUN_INFO, first, string_message(json.dumps(run_info)))
        if gripper_events:
            bag.write(TOPIC_GRIPPER_EVENTS, first, gripper_events_message(gripper_events))
        carrying = run.carrying if gripper_events and run.carrying is not None else None
        bag.write(TOPIC_REFERENCE_TRAJECTORY, first, trajectory_message(
            0, reference.joint_names, reference.times_s, reference.positions,
            reference.velocities, reference.accelerations))
        position = np.tile(rest, (run.num_samples, 1))
        velocity = np.zeros_like(position)
        effort = np.zeros_like(position)
        position[:, arm_index] = run.position
        velocity[:, arm_index] = run.velocity
        effort[:, arm_index] = run.applied_torque
        error = run.error
        nan = np.full(run.num_samples, np.nan)
        scalars = {**run.diagnostics, "task_time_s": run.time_s}
        channels = np.column_stack(
            [scalars.get(name, nan) for name in CONTROLLER_SCALAR_CHANNELS] + [error])
        for k, stamp in enumerate(stamps.tolist()):
            bag.write(TOPIC_JOINT_STATES, stamp, joint_state_message(
                stamp, full_names, position[k], velocity[k], effort[k]))
            if scene_writer is not None:
                scene_writer.add_state(stamp, stamp, full_names, position[k])
            if carrying is not None and (k % GRIPPER_STATE_EVERY == 0
                                         or carrying[k] != carrying[k - 1]):
                bag.write(TOPIC_GRIPPER_STATE, stamp, string_message(offline_gripper_state(
                    stamp, bool(carrying[k])).to_json()))
            bag.write(TOPIC_JOINT_COMMAND, stamp, joint_state_message(
                stamp, arm_names, _EMPTY, _EMPTY, run.command_torque[k]))
            # Batched as the controller sends them (offline, task time is the stamp).
            for topic, batch, values in (
                    (TOPIC_REFERENCE_SAMPLE, references, (run.reference_position[k],
                                                          run.reference_velocity[k],
                                                          run.reference_acceleration[k])),
                    (TOPIC_CONTROLLER_DIAGNOSTICS, diagnostics, (channels[k],))):
                data = batch.add(stamp, stamp, *values)
                if data is None and k == run.num_samples - 1:
                    data = batch.flush()
                if data is not None:
                    bag.write_serialized(topic, stamp, data)
        return dict(bag.counts)
