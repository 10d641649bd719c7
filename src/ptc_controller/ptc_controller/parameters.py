"""The parameters of ``pt_controller``: the table, and the law's parameters to and from it.

Defaults are the paper's Sec. 6 (:class:`PrescribedTimeParams`).  Pure: no ROS import.
"""

from __future__ import annotations

from typing import Any

from ptc_controller.law import GainSchedule, PrescribedTimeParams
from ptc_msgs_util import baxter, input_limits, realtime
from ptc_msgs_util.boundary import Limits
from ptc_msgs_util.gripper import TOPIC_GRIPPER_COMMAND, TOPIC_GRIPPER_EVENTS
from ptc_msgs_util.interfaces import PUBLISHES, SERVES, SUBSCRIBES, TopicSpec, status_topics
from ptc_msgs_util.parameters import ParameterSpec
from ptc_msgs_util.status import CONTROLLER_STATUS

_PAPER = PrescribedTimeParams()
#: The law's parameters (9)-(22), (46).
LAW_PARAMETERS = (
    ParameterSpec("terminal_time_s", _PAPER.terminal_time_s, "prescribed time T, s",
                  1e-3, 1e5),
    ParameterSpec("k_plus_theta", _PAPER.k_plus_theta, "scaled PD gain k + theta", 1e-9, 1e9),
    ParameterSpec("eta", _PAPER.eta, "nonlinear damping gain eta", 1e-12, 1e9),
    ParameterSpec("alpha", _PAPER.alpha, "alpha of z = dw/dt + alpha w", 1e-9, 1e9),
    ParameterSpec("zeta", _PAPER.zeta, "gain clipping point: mu1 <= 1/(1 - zeta), 0 < zeta < 1",
                  1e-9, 1.0 - 1e-9),
    ParameterSpec("gain_schedule", _PAPER.schedule.value, "mu1(t): clipped (46), unclipped (9); "
                  "baselines: fixed mu1 = 1, held mu1 = 1/(1 - zeta) throughout, "
                  "computed_torque (held gains, C dq compensated, eta 0)",
                  choices=tuple(s.value for s in GainSchedule)),
)
#: Every parameter of the node.
#: What the node is (its --help and docs/nodes page begin with it).
SUMMARY = ("The clipped prescribed-time law (eq. 46) with Pinocchio dynamics: answers each joint "
           "state with a torque command, by joint name.")

PARAMETERS = LAW_PARAMETERS + realtime.PARAMETERS + (
    ParameterSpec("command_type", "joint_state", "message type of the torque command",
                  choices=("joint_state", "baxter_core_msgs"), read_only=True),
    ParameterSpec("auto_start", True, "start the task at the first state once a reference is "
                  "present (else wait for ~/start)"),
    ParameterSpec("state_period_s", 1e-3, "expected period of /robot/joint_states, s",
                  1e-4, 1.0),
    ParameterSpec("sample_batch", baxter.CONTROLLER_SAMPLE_BATCH, "answered states per "
                  "/ptc/reference and /ptc/controller/diagnostics message (JointTrajectory "
                  "points; 1: one message per state)", 1, 1000, read_only=True),
    ParameterSpec("stale_after_periods", 5, "a state older than this many periods is not "
                  "answered (the robot's timeout takes over)", 1, 10000),
    ParameterSpec("urdf_path", "", "URDF of the estimate model (empty: example-robot-data's)",
                  read_only=True),
    ParameterSpec("payload_known", False, "the estimate includes the gripper's object "
                  "(payload_mass_kg at the right_gripper frame) from the grip it sends to the "
                  "release (false: the payload is unknown to the law)"),
    ParameterSpec("payload_mass_kg", 0.0, "the object's mass as the user knows it, kg (used "
                  "with payload_known)", 0.0, 10.0),
    ParameterSpec("robot", "/baxter_sim", "the node whose joint states (and /clock, in "
                  "simulated time) are taken, one publisher of it at a time: others' are "
                  "refused and counted (a real Baxter through ros1_bridge: the bridge's node, "
                  "docs/real-baxter.md); empty: any publisher", read_only=True),
    ParameterSpec("trajectory", "/pick_and_place", "the node whose reference and gripper "
                  "events are taken (others' are refused and counted); empty: any publisher",
                  read_only=True),
)

#: The controller's input limits, per topic (docs/nodes/pt_controller.md).
LIMITS = Limits((
    *input_limits.joint_state_rows(baxter.TOPIC_JOINT_STATES),
    input_limits.stamp_lead_row(baxter.TOPIC_JOINT_STATES, 0.05,
                                "a state's stamp ahead of the controller's clock (more is "
                                "refused, never the task's clock; clocks of two machines must "
                                "agree within ms anyway: a state 5 ms old is stale)"),
    input_limits.stamp_lag_row(baxter.TOPIC_JOINT_STATES, 0.005,
                               "a state's age on the controller's clock past which it is not "
                               "answered: stale_after_periods x state_period_s (parameters; "
                               "their defaults give this)"),
    *input_limits.trajectory_rows(baxter.TOPIC_REFERENCE_TRAJECTORY),
    *input_limits.gripper_event_rows(TOPIC_GRIPPER_EVENTS),
    *input_limits.fixed_rows("/clock", "rosgraph_msgs/Clock (simulated time)"),
))


def law_params(values: dict[str, Any]) -> PrescribedTimeParams:
    """Validated law parameters from parameter values (ValueError names the bad one)."""
    return PrescribedTimeParams(
        terminal_time_s=values["terminal_time_s"], k_plus_theta=values["k_plus_theta"],
        eta=values["eta"], alpha=values["alpha"], zeta=values["zeta"],
        schedule=GainSchedule(values["gain_schedule"]))


def law_values(params: PrescribedTimeParams) -> dict[str, Any]:
    """The parameter values that give ``params`` (the inverse of :func:`law_params`)."""
    return {"terminal_time_s": params.terminal_time_s, "k_plus_theta": params.k_plus_theta,
            "eta": params.eta, "alpha": params.alpha, "zeta": params.zeta,
            "gain_schedule": params.schedule.value}


_TRAJECTORY, _TRIGGER = "trajectory_msgs/msg/JointTrajectory", "std_srvs/srv/Trigger"
#: The controller's topics and services.
TOPICS = (
    TopicSpec(baxter.TOPIC_JOINT_COMMAND, PUBLISHES, "sensor_msgs/msg/JointState",
              "the law's torques, Nm (name + effort), stamped with the state they answer",
              baxter_type="baxter_core_msgs/msg/JointCommand"),
    TopicSpec(baxter.TOPIC_SUPPRESS_GRAVITY, PUBLISHES, "std_msgs/msg/Empty",
              "10 Hz while commanding (the law carries G_hat)"),
    TopicSpec(TOPIC_GRIPPER_COMMAND, PUBLISHES, "std_msgs/msg/String",
              "the task's grip and release, at their times",
              baxter_type="baxter_core_msgs/msg/EndEffectorCommand"),
    TopicSpec(baxter.TOPIC_REFERENCE_SAMPLE, PUBLISHES, _TRAJECTORY,
              "the reference used for each state (q_r, dq_r, ddq_r; time_from_start its task "
              "time), `sample_batch` states a message"),
    TopicSpec(baxter.TOPIC_CONTROLLER_DIAGNOSTICS, PUBLISHES, _TRAJECTORY,
              "per answered state, batched as the reference: task_time_s, mu1, z_norm, "
              "w_norm, psi, compute_time_s, error_<joint> in each point's positions"),
    *status_topics(CONTROLLER_STATUS),
    TopicSpec(baxter.TOPIC_JOINT_STATES, SUBSCRIBES, "sensor_msgs/msg/JointState",
              "the robot's states (from `robot` only), by joint name; each answered once"),
    TopicSpec(baxter.TOPIC_REFERENCE_TRAJECTORY, SUBSCRIBES, _TRAJECTORY,
              "latched: the reference's knots (C2 quintics), from `trajectory` only"),
    TopicSpec(TOPIC_GRIPPER_EVENTS, SUBSCRIBES, _TRAJECTORY,
              "latched: the task's grip and release times, from `trajectory` only"),
    TopicSpec("/clock", SUBSCRIBES, "rosgraph_msgs/msg/Clock",
              "simulated time, from `robot` only", condition="`use_sim_time:=true`"),
    TopicSpec("~/start", SERVES, _TRIGGER, "start the task (with `auto_start` false)"),
    TopicSpec("~/stop", SERVES, _TRIGGER,
              "stop commanding: the robot holds after its command timeout"),
    TopicSpec("~/rearm", SERVES, _TRIGGER,
              "the task restarts at t = 0, at the next state (or on ~/start)"),
)
