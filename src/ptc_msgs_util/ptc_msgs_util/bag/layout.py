"""The recording layout shared by the ROS recorder, the offline loop and the reader.

A run is a rosbag2 bag (``metadata.yaml`` + one ``.mcap``, ros2 profile, ros2msg schemas, CDR)
under ``bags/<run-name>/`` holding these topics:

==================================  ====================================  =====================
topic                               type                                  stamp / rate
==================================  ====================================  =====================
/robot/joint_states                 sensor_msgs/msg/JointState            sample time, 1 kHz
/robot/limb/right/joint_command     sensor_msgs/msg/JointState (effort)   stamp of the state
                                    or baxter_core_msgs/msg/JointCommand  it answers
/ptc/reference                      trajectory_msgs/msg/JointTrajectory   a point per state
                                    (points: q_r, dq_r, ddq_r; time_      (10 a message);
                                    from_start = task time)               stamp: the first's
/ptc/controller/diagnostics         trajectory_msgs/msg/JointTrajectory   as /ptc/reference
                                    (channels as joint names, values in
                                    ``positions``: see
                                    ``CONTROLLER_DIAGNOSTIC_CHANNELS``)
/ptc/reference_trajectory           trajectory_msgs/msg/JointTrajectory   once (the knots)
/ptc/run_info                       std_msgs/msg/String (JSON)            once
/ptc/recording/sources              std_msgs/msg/String (JSON: per topic  1 Hz and at the end
                                    and publisher, counts and losses)     (recorder only)
/diagnostics                        diagnostic_msgs/msg/DiagnosticArray   1 Hz (loop quality)
/ptc/gripper_events                 trajectory_msgs/msg/JointTrajectory   once (the task's
                                    (joint right_gripper; 0 grip, 100     grips and releases)
                                    release)
/robot/end_effector/right_gripper/  std_msgs/msg/String (JSON) or         when sent
command                             baxter_core_msgs/msg/EndEffectorCommand
/robot/end_effector/right_gripper/  std_msgs/msg/String (JSON) or         100 Hz
state                               baxter_core_msgs/msg/EndEffectorState
/ptc/parameters                     rcl_interfaces/msg/ParameterEvent     node clock; start-up
                                    (latched, 1000 deep)                  and every set
/parameter_events                   rcl_interfaces/msg/ParameterEvent     ROS's own events
/robot_description                  std_msgs/msg/String (the URDF)        once (latched)
/tf_static                          tf2_msgs/msg/TFMessage                once (latched)
/tf                                 tf2_msgs/msg/TFMessage                state stamps, 100 Hz
/ptc/reference_path                 visualization_msgs/msg/MarkerArray    once (latched)
==================================  ====================================  =====================

The last four are the scene (:mod:`ptc_msgs_util.robot_scene`): what Foxglove's 3D panel
and RViz need to draw the arm; the recorder computes them from the joint states it records.

The log time of every message is its receive time (recorder) or its stamp (offline loop).  A
real Baxter's ROS 1 recording has ``/robot/joint_states`` and Baxter's own command type only.
"""

from __future__ import annotations

from ptc_msgs_util.baxter import (
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_RECORDING_PUBLISHERS,
    TOPIC_RECORDING_SOURCES,
    TOPIC_REFERENCE_PATH,
    TOPIC_REFERENCE_SAMPLE,
    TOPIC_REFERENCE_TRAJECTORY,
    TOPIC_ROBOT_DESCRIPTION,
    TOPIC_RUN_INFO,
    TOPIC_TF,
    TOPIC_TF_STATIC,
)
from ptc_msgs_util.gripper import TOPIC_GRIPPER_COMMAND, TOPIC_GRIPPER_EVENTS, TOPIC_GRIPPER_STATE
from ptc_msgs_util.parameter_history import (
    PARAMETER_EVENT_TYPE,
    TOPIC_PARAMETER_EVENTS,
    TOPIC_PARAMETERS,
)

JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
JOINT_TRAJECTORY_TYPE = "trajectory_msgs/msg/JointTrajectory"
STRING_TYPE = "std_msgs/msg/String"
DIAGNOSTIC_ARRAY_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
BAXTER_JOINT_COMMAND_TYPE = "baxter_core_msgs/msg/JointCommand"
BAXTER_GRIPPER_COMMAND_TYPE = "baxter_core_msgs/msg/EndEffectorCommand"
BAXTER_GRIPPER_STATE_TYPE = "baxter_core_msgs/msg/EndEffectorState"
TF_MESSAGE_TYPE = "tf2_msgs/msg/TFMessage"
MARKER_ARRAY_TYPE = "visualization_msgs/msg/MarkerArray"

#: Topic -> message type of a run recorded with the default (JointState) command type.
SUITE_TOPIC_TYPES: dict[str, str] = {
    TOPIC_JOINT_STATES: JOINT_STATE_TYPE,
    TOPIC_JOINT_COMMAND: JOINT_STATE_TYPE,
    TOPIC_REFERENCE_SAMPLE: JOINT_TRAJECTORY_TYPE,
    TOPIC_CONTROLLER_DIAGNOSTICS: JOINT_TRAJECTORY_TYPE,
    TOPIC_REFERENCE_TRAJECTORY: JOINT_TRAJECTORY_TYPE,
    TOPIC_RUN_INFO: STRING_TYPE,
    TOPIC_DIAGNOSTICS: DIAGNOSTIC_ARRAY_TYPE,
    TOPIC_GRIPPER_EVENTS: JOINT_TRAJECTORY_TYPE,
    TOPIC_GRIPPER_COMMAND: STRING_TYPE,
    TOPIC_GRIPPER_STATE: STRING_TYPE,
}

#: The types of the topics that change with ``command_type:=baxter_core_msgs``.
BAXTER_TOPIC_TYPES: dict[str, str] = {
    TOPIC_JOINT_COMMAND: BAXTER_JOINT_COMMAND_TYPE,
    TOPIC_GRIPPER_COMMAND: BAXTER_GRIPPER_COMMAND_TYPE,
    TOPIC_GRIPPER_STATE: BAXTER_GRIPPER_STATE_TYPE,
}

#: The nodes' parameters (:mod:`ptc_msgs_util.parameter_history`), recorded from the graph.
PARAMETER_TOPIC_TYPES: dict[str, str] = {
    TOPIC_PARAMETERS: PARAMETER_EVENT_TYPE,
    TOPIC_PARAMETER_EVENTS: PARAMETER_EVENT_TYPE,
}

#: The scene (URDF and transforms), computed from the joint states by whoever writes the bag.
SCENE_TOPIC_TYPES: dict[str, str] = {
    TOPIC_ROBOT_DESCRIPTION: STRING_TYPE,
    TOPIC_TF_STATIC: TF_MESSAGE_TYPE,
    TOPIC_TF: TF_MESSAGE_TYPE,
    TOPIC_REFERENCE_PATH: MARKER_ARRAY_TYPE,
}

#: What the recorder records by default (the scene it writes itself, see ``scene``).
RECORDED_TOPIC_TYPES: dict[str, str] = {**SUITE_TOPIC_TYPES, **PARAMETER_TOPIC_TYPES}

#: What the recorder writes about the recording itself.
RECORDER_TOPIC_TYPES: dict[str, str] = {TOPIC_RECORDING_SOURCES: STRING_TYPE,
                                        TOPIC_RECORDING_PUBLISHERS: STRING_TYPE}

#: Message types a reader accepts on each topic: the suite's, and Baxter's own command type.
ACCEPTED_TYPES: dict[str, tuple[str, ...]] = {
    **{topic: (msgtype,) for topic, msgtype in
       {**RECORDED_TOPIC_TYPES, **SCENE_TOPIC_TYPES, **RECORDER_TOPIC_TYPES}.items()},
    **{topic: (SUITE_TOPIC_TYPES[topic], msgtype) for topic, msgtype in
       BAXTER_TOPIC_TYPES.items()},
    # One JointState per answered state in the suite's bags before the batches.
    TOPIC_CONTROLLER_DIAGNOSTICS: (JOINT_TRAJECTORY_TYPE, JOINT_STATE_TYPE),
}

#: Topics published once and latched (transient local, depth 1) rather than streamed.
LATCHED_TOPICS = frozenset({TOPIC_REFERENCE_TRAJECTORY, TOPIC_RUN_INFO, TOPIC_ROBOT_DESCRIPTION,
                            TOPIC_TF_STATIC, TOPIC_REFERENCE_PATH, TOPIC_GRIPPER_EVENTS})

#: The ROS 1 message definition of Baxter's command, for bags a real robot recorded.
BAXTER_JOINT_COMMAND_MSG = """int32 mode
float64[] command
string[] names

int32 POSITION_MODE=1
int32 VELOCITY_MODE=2
int32 TORQUE_MODE=3
int32 RAW_POSITION_MODE=4
"""

#: Baxter's gripper messages (ROS 2 port), for bags and the type store.
BAXTER_GRIPPER_COMMAND_MSG = """uint32 id
string command
string args
string sender
uint32 sequence
"""
BAXTER_GRIPPER_STATE_MSG = """builtin_interfaces/Time timestamp
uint32 id
uint8 enabled
uint8 calibrated
uint8 ready
uint8 moving
uint8 gripping
uint8 missed
uint8 error
uint8 reverse
float32 position
float32 force
string state
string command
string command_sender
uint32 command_sequence

uint8 STATE_FALSE=0
uint8 STATE_TRUE=1
uint8 STATE_UNKNOWN=2
"""
