"""The parameters of ``baxter_sim``: the table, and the plant's parameters to and from it.

Pure: no ROS import.
"""

from __future__ import annotations

from typing import Any

from ptc_baxter_sim.plant import Disturbance
from ptc_msgs_util import baxter, input_limits, realtime
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch
from ptc_msgs_util.boundary import InputLimit, Limits
from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.gripper import TOPIC_GRIPPER_COMMAND, TOPIC_GRIPPER_STATE
from ptc_msgs_util.interfaces import PUBLISHES, SUBSCRIBES, TopicSpec, status_topics
from ptc_msgs_util.parameters import ParameterSpec
from ptc_msgs_util.status import ROBOT_STATUS

#: ``wait_for_subscribers`` default: the readers already on the graph.
AUTO_SUBSCRIBERS = -1

#: The command timeout a message on the timeout topic may set, s: the start-up parameter's
#: range.  Baxter documents the default (0.2 s) and no bound; past 60 s a dead controller's
#: last torque would stay on the arm for a minute, so a longer one is refused.
COMMAND_TIMEOUT_RANGE_S = (1e-3, 60.0)
#: The joint-state rate a message on the rate topic may set, Hz (the SDK: 100 by default,
#: "up to 800 reliably"; the motor loop's 1 kHz is the most there is).
STATE_RATE_RANGE_HZ = (100.0, 1000.0)

#: What the node is (its --help and docs/nodes page begin with it).
SUMMARY = ("The simulated right arm of Baxter at 1 kHz, on the real robot's topics: eq. (1) "
           "integrated by RK4 with the paper's disturbance, Baxter's command timeout, gravity "
           "compensation and its suppression, enable, E-stop, the electric gripper.")

PARAMETERS = realtime.PARAMETERS + (
    ParameterSpec("joint_state_rate_hz", 1000.0, "rate of /robot/joint_states at start, Hz "
                  "(at run time: the robot's joint_state_publish_rate topic)", *STATE_RATE_RANGE_HZ,
                  read_only=True),
    ParameterSpec("command_timeout_s", baxter.DEFAULT_COMMAND_TIMEOUT_S,
                  "command timeout at start, s (at run time: the robot's "
                  "joint_command_timeout topic, within the same range)", *COMMAND_TIMEOUT_RANGE_S,
                  read_only=True),
    ParameterSpec("command_type", "joint_state",
                  "message types: joint_state (std types: JointState commands and gravity, "
                  "gripper as std_msgs/String JSON) or baxter_core_msgs (JointCommand, "
                  "SEAJointState, EndEffectorCommand/State, AssemblyState on /robot/state)",
                  choices=("joint_state", "baxter_core_msgs"), read_only=True),
    ParameterSpec("clock_mode", "wall", "wall: real time at 1 kHz; lockstep: publish /clock "
                  "and step only once the command answering the last state arrived",
                  choices=("wall", "lockstep"), read_only=True),
    ParameterSpec("lockstep_timeout_s", 0.1, "lock-step: wall time to wait for a command "
                  "before stepping anyway (counted as missed)", 1e-3, 10.0, read_only=True),
    ParameterSpec("initial_positions", list(baxter.HOME_POSE_RAD),
                  "right-arm start configuration, rad, kinematic order", read_only=True),
    ParameterSpec("enabled", True, "start with the motors enabled", read_only=True),
    ParameterSpec("disturbance_amplitude_nm", 0.0, "D(t) = a sin(w t) + b on every joint: a, Nm",
                  -100.0, 100.0, read_only=True),
    ParameterSpec("disturbance_frequency_rad_s", 5.0, "w of D(t), rad/s", 0.0, 1e4,
                  read_only=True),
    ParameterSpec("disturbance_bias_nm", 0.0, "b of D(t), Nm", -100.0, 100.0, read_only=True),
    ParameterSpec("disturbance_phase_rad", 0.0, "phase phi of D(t) = a sin(w t + phi) + b, rad",
                  -10.0, 10.0, read_only=True),
    ParameterSpec("mass_scale", 1.0, "plant links' mass and inertia x this", 0.1, 10.0,
                  read_only=True),
    ParameterSpec("rotor_inertia_kg_m2", 0.0, "rotor inertia added to every joint, kg m^2",
                  0.0, 10.0, read_only=True),
    ParameterSpec("coulomb_friction_nm", 0.0, "Coulomb friction on every joint, Nm", 0.0, 50.0,
                  read_only=True),
    ParameterSpec("urdf_path", "", "Baxter URDF (empty: example-robot-data's)", read_only=True),
    ParameterSpec("duration_s", 0.0, "stop after this much simulated time, s (0: run until "
                  "stopped)", 0.0, 1e7, read_only=True),
    ParameterSpec("commander_lease", True, "one commander at a time: a publisher of valid "
                  "commands holds the arm until it has been silent for the command timeout; "
                  "the others' commands are rejected and counted (false: apply every valid "
                  "command, as the real robot does)", read_only=True),
    ParameterSpec("commander", "", "the node that may hold the arm, e.g. /pt_controller (its "
                  "commands only are applied, a stranger's are refused from the first one); "
                  "empty: the first publisher of a valid command", read_only=True),
    ParameterSpec("payload_mass_kg", 0.0, "mass of the object the right gripper picks up: "
                  "carried at the right_gripper frame from a grip that closes on it to the "
                  "release, kg (0: nothing to pick; Baxter's rated payload is 2.2)", 0.0, 10.0,
                  read_only=True),
    ParameterSpec("gripper_calibrated", True, "the electric gripper starts calibrated (else it "
                  "ignores motion commands until a calibrate command)", read_only=True),
    ParameterSpec("wait_for_subscribers", AUTO_SUBSCRIBERS, "before the loop starts, wait "
                  "for this many readers of /robot/joint_states to match (both sides); -1: "
                  "the readers the graph shows at start-up (within startup_timeout_s); 0: "
                  "start at once", -1, 100, read_only=True),
    ParameterSpec("startup_timeout_s", 60.0, "longest wait for wait_for_subscribers readers, "
                  "s (past it the loop starts anyway, with a warning naming who is missing)",
                  0.0, 3600.0, read_only=True),
)


_JOINT_STATE, _STRING = "sensor_msgs/msg/JointState", "std_msgs/msg/String"
_BAXTER = "baxter_core_msgs/msg/"
#: The robot's topics (Baxter's names and behaviours).
TOPICS = (
    TopicSpec(baxter.TOPIC_JOINT_STATES, PUBLISHES, _JOINT_STATE,
              "all 17 joints in Baxter's alphabetical order, position/velocity/effort, stamped "
              "with the sample time; 1 kHz (100-1000 Hz)"),
    TopicSpec(baxter.TOPIC_GRAVITY_TORQUES, PUBLISHES, _JOINT_STATE,
              "100 Hz: the gravity torque the robot adds itself (zeros while suppressed)",
              baxter_type=_BAXTER + "SEAJointState"),
    TopicSpec(TOPIC_GRIPPER_STATE, PUBLISHES, _STRING,
              "100 Hz: calibrated, gripping, position 0-100, force, the last command (JSON)",
              baxter_type=_BAXTER + "EndEffectorState"),
    TopicSpec(baxter.TOPIC_ROBOT_STATE, PUBLISHES, _BAXTER + "AssemblyState",
              "100 Hz: ready, enabled, stopped, error, E-stop",
              condition="`command_type:=baxter_core_msgs`"),
    TopicSpec(baxter.TOPIC_ROBOT_DESCRIPTION, PUBLISHES, _STRING,
              "latched (TRANSIENT_LOCAL, depth 1), once at start-up: the URDF text, for "
              "robot_state_publisher and RViz"),
    TopicSpec("/clock", PUBLISHES, "rosgraph_msgs/msg/Clock",
              "the simulated time, stepped once each state is answered",
              condition="`clock_mode:=lockstep`"),
    *status_topics(ROBOT_STATUS),
    TopicSpec(baxter.TOPIC_JOINT_COMMAND, SUBSCRIBES, _JOINT_STATE,
              "torques (name + effort, by joint name), stamped with the state they answer; "
              "one commander holds the arm (the `commander` parameter)",
              baxter_type=_BAXTER + "JointCommand"),
    TopicSpec(baxter.TOPIC_SUPPRESS_GRAVITY, SUBSCRIBES, "std_msgs/msg/Empty",
              "each message suppresses the robot's own gravity compensation for 0.2 s"),
    TopicSpec(TOPIC_GRIPPER_COMMAND, SUBSCRIBES, _STRING,
              "grip, release, calibrate (JSON; id 65538)",
              baxter_type=_BAXTER + "EndEffectorCommand"),
    TopicSpec(baxter.TOPIC_COMMAND_TIMEOUT, SUBSCRIBES, "std_msgs/msg/Float64",
              "command timeout, s (default 0.2; 0.001-60, else refused): past it the arm "
              "holds"),
    TopicSpec(baxter.TOPIC_SUPER_ENABLE, SUBSCRIBES, "std_msgs/msg/Bool", "motors on or off"),
    TopicSpec(baxter.TOPIC_SUPER_STOP, SUBSCRIBES, "std_msgs/msg/Empty", "the software E-stop"),
    TopicSpec(baxter.TOPIC_SUPER_RESET, SUBSCRIBES, "std_msgs/msg/Empty", "clears the E-stop"),
    TopicSpec(baxter.TOPIC_JOINT_STATE_PUBLISH_RATE, SUBSCRIBES, "std_msgs/msg/UInt16",
              "joint-state rate, 100-1000 Hz"),
)


#: The robot's input limits, per topic (docs/nodes/baxter_sim.md): what each message may
#: hold before it is read, and the ranges of the configuration topics.
LIMITS = Limits((
    # A command is 7 names and 7 efforts (~250 bytes); a stranger's long list is refused
    # before it is walked.
    *input_limits.joint_state_rows(baxter.TOPIC_JOINT_COMMAND, "a torque command", 4096, 32,
                                   "7 names and efforts take ~250 bytes", "the right arm has 7"),
    input_limits.stamp_lead_row(baxter.TOPIC_JOINT_COMMAND, 1.0,
                                "a JointState command's stamp ahead of the newest state "
                                "(it answers a state; unstamped, 0, is taken as the newest)"),
    *input_limits.gripper_json_rows(TOPIC_GRIPPER_COMMAND, "a gripper command"),
    *input_limits.fixed_rows(baxter.TOPIC_SUPPRESS_GRAVITY, "std_msgs/Empty"),
    *input_limits.fixed_rows(baxter.TOPIC_COMMAND_TIMEOUT, "std_msgs/Float64"),
    InputLimit(baxter.TOPIC_COMMAND_TIMEOUT, "minimum", COMMAND_TIMEOUT_RANGE_S[0], "s",
               "the shortest timeout (one motor tick)"),
    InputLimit(baxter.TOPIC_COMMAND_TIMEOUT, "maximum", COMMAND_TIMEOUT_RANGE_S[1], "s",
               "the longest: Baxter documents none; a dead controller's torque stays this long"),
    *input_limits.fixed_rows(baxter.TOPIC_SUPER_ENABLE, "std_msgs/Bool"),
    *input_limits.fixed_rows(baxter.TOPIC_SUPER_STOP, "std_msgs/Empty"),
    *input_limits.fixed_rows(baxter.TOPIC_SUPER_RESET, "std_msgs/Empty"),
    *input_limits.fixed_rows(baxter.TOPIC_JOINT_STATE_PUBLISH_RATE, "std_msgs/UInt16"),
    InputLimit(baxter.TOPIC_JOINT_STATE_PUBLISH_RATE, "minimum", STATE_RATE_RANGE_HZ[0], "Hz",
               "the SDK's default rate"),
    InputLimit(baxter.TOPIC_JOINT_STATE_PUBLISH_RATE, "maximum", STATE_RATE_RANGE_HZ[1], "Hz",
               "the motor loop's rate"),
    *input_limits.diagnostics_rows(baxter.TOPIC_DIAGNOSTICS),
))


def disturbance(values: dict[str, Any]) -> Disturbance:
    """D(t) of the parameter values."""
    return Disturbance(values["disturbance_amplitude_nm"], values["disturbance_frequency_rad_s"],
                       values["disturbance_bias_nm"], values["disturbance_phase_rad"])


def plant_model(values: dict[str, Any]) -> ArmModel:
    """The plant's model: the URDF with the parameters' mismatch."""
    mismatch = ModelMismatch(values["mass_scale"], values["rotor_inertia_kg_m2"],
                             values["coulomb_friction_nm"])
    return ArmModel(values["urdf_path"] or None, mismatch=mismatch)


def plant_values(applied: Disturbance, mismatch: ModelMismatch) -> dict[str, Any]:
    """The parameter values of a disturbance and a model mismatch (inverse of the above)."""
    return {"disturbance_amplitude_nm": applied.amplitude_nm,
            "disturbance_frequency_rad_s": applied.frequency_rad_s,
            "disturbance_bias_nm": applied.bias_nm,
            "disturbance_phase_rad": applied.phase_rad,
            "mass_scale": mismatch.mass_scale,
            "rotor_inertia_kg_m2": mismatch.rotor_inertia_kg_m2,
            "coulomb_friction_nm": mismatch.coulomb_friction_nm}


def ticks_per_state(rate_hz: float) -> int:
    """Plant steps per joint state at ``rate_hz`` (the start value, or the rate topic's)."""
    low, high = STATE_RATE_RANGE_HZ
    if not (low <= rate_hz <= high):
        raise ParameterError(f"joint state rate must be within [{low:g}, {high:g}] Hz, got "
                             f"{rate_hz}")
    return max(1, int(round(1000.0 / rate_hz)))
