"""Facts about Rethink Baxter's right arm and its ROS interface.

Plain constants, no ROS import: the topic names, the joint orders and the limits that the
simulated robot, the controller, the recorder and the analysis must all agree on.
Sources: Rethink SDK (topics, joint order of ``/robot/joint_states``, command modes) and the
paper, Sec. 6 (torque limits 50 Nm for joints 1-4 and 15 Nm for joints 5-7).
"""

from __future__ import annotations

import numpy as np

#: The right arm in kinematic order: the paper's joints 1..7.
RIGHT_ARM_JOINTS: tuple[str, ...] = (
    "right_s0",
    "right_s1",
    "right_e0",
    "right_e1",
    "right_w0",
    "right_w1",
    "right_w2",
)
NUM_ARM_JOINTS = len(RIGHT_ARM_JOINTS)

#: Every joint the real robot lists on ``/robot/joint_states``, in its (alphabetical) order.
#: Consumers must map by name, never by index.
BAXTER_JOINT_STATE_ORDER: tuple[str, ...] = (
    "head_nod",
    "head_pan",
    "left_e0",
    "left_e1",
    "left_s0",
    "left_s1",
    "left_w0",
    "left_w1",
    "left_w2",
    "right_e0",
    "right_e1",
    "right_s0",
    "right_s1",
    "right_w0",
    "right_w1",
    "right_w2",
    "torso_t0",
)

#: Joint torque limits, Nm (paper Sec. 6; identical to the URDF's effort limits).
TORQUE_LIMITS_NM = np.array([50.0, 50.0, 50.0, 50.0, 15.0, 15.0, 15.0])
#: Joint velocity limits, rad/s (Baxter URDF / Rethink hardware specification).
VELOCITY_LIMITS_RAD_S = np.array([1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0])

#: The suite's home pose of the right arm, rad: gripper at (0.50, -0.60, 0.22) m in the base
#: frame, pointing down, shoulder gravity load 26 of 50 Nm.  Start and end of the pick-and-place.
HOME_POSE_RAD = (0.092, -1.381, 0.038, 1.731, -0.008, 1.221, 0.132)

# --- topics of the real robot (Rethink SDK) --------------------------------------------------
TOPIC_JOINT_STATES = "/robot/joint_states"
TOPIC_JOINT_STATE_PUBLISH_RATE = "/robot/joint_state_publish_rate"
TOPIC_JOINT_COMMAND = "/robot/limb/right/joint_command"
TOPIC_COMMAND_TIMEOUT = "/robot/limb/right/joint_command_timeout"
TOPIC_SUPPRESS_GRAVITY = "/robot/limb/right/suppress_gravity_compensation"
TOPIC_GRAVITY_TORQUES = "/robot/limb/right/gravity_compensation_torques"
TOPIC_SUPER_ENABLE = "/robot/set_super_enable"
TOPIC_SUPER_STOP = "/robot/set_super_stop"  # std_msgs/Empty: the software E-stop
TOPIC_SUPER_RESET = "/robot/set_super_reset"  # std_msgs/Empty: clears it
#: baxter_core_msgs/AssemblyState: ready, enabled, stopped, error, E-stop (~100 Hz).
TOPIC_ROBOT_STATE = "/robot/state"

# --- topics of this suite ---------------------------------------------------------------------
#: The whole reference as knots (trajectory_msgs/JointTrajectory, latched).
TOPIC_REFERENCE_TRAJECTORY = "/ptc/reference_trajectory"
#: The reference sample the controller used for each state it answered (control rate).
TOPIC_REFERENCE_SAMPLE = "/ptc/reference"
#: Per-step controller diagnostics (trajectory_msgs/JointTrajectory, channels as joint names,
#: a point per answered state; sensor_msgs/JointState, one a state, in older bags).
TOPIC_CONTROLLER_DIAGNOSTICS = "/ptc/controller/diagnostics"
#: A JSON description of the run: parameters, scenario, source (std_msgs/String, latched).
TOPIC_RUN_INFO = "/ptc/run_info"
#: Who published what the recording holds: per topic and publisher, counts and sequence gaps
#: (std_msgs/String JSON, written into the bag by the recorder; recording_sources.py).
TOPIC_RECORDING_SOURCES = "/ptc/recording/sources"
#: The recorder's index of which publisher sent each message (std_msgs/String, JSON chunks).
TOPIC_RECORDING_PUBLISHERS = "/ptc/recording/publishers"
#: The URDF (std_msgs/String, latched), as robot_state_publisher offers it.
TOPIC_ROBOT_DESCRIPTION = "/robot_description"
#: tf2's transform topics (tf2_msgs/TFMessage): moving joints, and fixed ones (latched).
TOPIC_TF = "/tf"
TOPIC_TF_STATIC = "/tf_static"
#: The reference's gripper path as markers (visualization_msgs/MarkerArray, latched).
TOPIC_REFERENCE_PATH = "/ptc/reference_path"
#: Standard aggregated diagnostics (diagnostic_msgs/DiagnosticArray): loop statistics, 1 Hz.
TOPIC_DIAGNOSTICS = "/diagnostics"

# baxter_core_msgs/JointCommand modes.
POSITION_MODE = 1
VELOCITY_MODE = 2
TORQUE_MODE = 3
RAW_POSITION_MODE = 4

#: Real robot defaults.
DEFAULT_COMMAND_TIMEOUT_S = 0.2
GRAVITY_SUPPRESSION_MIN_RATE_HZ = 5.0
MOTOR_LOOP_RATE_HZ = 1000.0

#: Scalar channels of the controller's per-step diagnostics: task time t (s), mu1 (9)/(46),
#: |z| (12), |w| (11), psi (22), and the wall time the law took (s).
CONTROLLER_SCALAR_CHANNELS: tuple[str, ...] = (
    "task_time_s",
    "mu1",
    "z_norm",
    "w_norm",
    "psi",
    "compute_time_s",
)
#: Answered states per /ptc/reference and /ptc/controller/diagnostics message (the
#: controller's ``sample_batch``): 100 messages a second each at 1 kHz.
CONTROLLER_SAMPLE_BATCH = 10
#: All channel names, in order, of the per-step diagnostics message: the scalars, then the
#: tracking error eps = q - q_r (rad) per right-arm joint.
CONTROLLER_DIAGNOSTIC_CHANNELS: tuple[str, ...] = CONTROLLER_SCALAR_CHANNELS + tuple(
    f"error_{name}" for name in RIGHT_ARM_JOINTS)

#: History depth of the suite's stream publishers (RELIABLE, KEEP_LAST) and of the
#: recorder's readers: 5 s at 1 kHz, about 3 MB of joint states.  With 1 s, a recorder
#: starved of CPU in company (other readers and tools on a 2-core machine) fell more than a
#: second behind and lost states.  ``ros.qos`` builds the profiles with it; bag metadata
#: states it as the offered QoS.
STREAM_HISTORY_DEPTH = 5000
