"""The parameters of ``pt_controller``: the table, and the law's parameters to and from it.

Defaults are the paper's Sec. 6 (:class:`PrescribedTimeParams`).  Pure: no ROS import.
"""

from __future__ import annotations

from typing import Any

from ptc_controller.law import GainSchedule, PrescribedTimeParams
from ptc_msgs_util import baxter, realtime
from ptc_msgs_util.parameters import ParameterSpec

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
    ParameterSpec("gain_schedule", _PAPER.schedule.value, "mu1(t): clipped (46), unclipped (9) "
                  "or fixed mu1 = 1 (a PD baseline)", choices=tuple(s.value for s in GainSchedule)),
)
#: Every parameter of the node.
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
)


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
