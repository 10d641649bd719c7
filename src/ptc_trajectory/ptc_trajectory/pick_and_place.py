"""The pick-and-place reference for Baxter's right arm, and its admissibility checks.

The task (the paper's Sec. 6 uses a pick-and-place from its Ref. [33]; this is ours):
home -> above the pick -> descend -> grasp dwell -> lift -> transfer -> descend -> place
dwell -> retreat -> home (the gripper closes at the pick and opens at the place), joined by
rest-to-rest minimum-jerk segments (C2, bounded: the
paper's Assumption 3).  The joint waypoints were solved by inverse kinematics for the gripper
points listed beside them (base frame, m, gripper pointing down) in postures that keep the
shoulder's gravity load (s1) below ~37 Nm of its 50 Nm, so that the paper's 20-degree initial
error can be corrected without saturating.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.baxter import HOME_POSE_RAD, RIGHT_ARM_JOINTS
from ptc_msgs_util.gripper import GRIP, RELEASE, GripperEvent
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.waypoints import Task

_HOME = HOME_POSE_RAD  # gripper at (0.50, -0.60, 0.22)
_ABOVE_PICK = (0.307, -1.185, 0.055, 1.802, -0.025, 0.955, 0.372)  # (0.58, -0.50, 0.10)
_PICK = (0.358, -0.895, -0.013, 1.815, 0.013, 0.650, 0.336)  # (0.58, -0.50, -0.05)
_ABOVE_PLACE = (0.845, -1.269, 0.191, 1.946, -0.072, 0.900, 1.074)  # (0.58, -0.15, 0.10)
_PLACE = (1.036, -0.957, -0.055, 1.962, 0.059, 0.567, 0.938)  # (0.58, -0.15, -0.05)

#: (label, time reached in s, right-arm joint positions in rad).  A repeated pose is a dwell.
PICK_AND_PLACE_WAYPOINTS: tuple[tuple[str, float, tuple[float, ...]], ...] = (
    ("home", 0.0, _HOME),
    ("above pick", 3.0, _ABOVE_PICK),
    ("pick", 4.5, _PICK),
    ("grasp dwell", 5.5, _PICK),
    ("lift", 7.0, _ABOVE_PICK),
    ("transfer", 10.0, _ABOVE_PLACE),
    ("place", 11.5, _PLACE),
    ("place dwell", 12.5, _PLACE),
    ("retreat", 14.0, _ABOVE_PLACE),
    ("home", 17.0, _HOME),
)


#: The built-in task's gripper events: grip on arriving at the pick (the grasp dwell's
#: start), release on arriving at the place (the place dwell's start).
PICK_AND_PLACE_GRIPPER_EVENTS = (GripperEvent(4.5, GRIP), GripperEvent(11.5, RELEASE))


def pick_and_place_reference() -> PiecewiseQuintic:
    """The built-in pick-and-place as a rest-to-rest piecewise quintic (17 s)."""
    times = np.array([time for _, time, _ in PICK_AND_PLACE_WAYPOINTS])
    positions = np.array([pose for _, _, pose in PICK_AND_PLACE_WAYPOINTS])
    return PiecewiseQuintic.rest_to_rest(RIGHT_ARM_JOINTS, times, positions)


def pick_and_place_task() -> Task:
    """The built-in pick-and-place with its grip and release."""
    return Task(pick_and_place_reference(), PICK_AND_PLACE_GRIPPER_EVENTS)


@dataclass(frozen=True)
class AdmissibilityReport:
    """Peaks of a reference against the arm's limits, over a dense sampling.

    Attributes:
        peak_velocity_ratio: max |dq_r| / velocity limit, per joint.
        peak_torque_ratio: max |M ddq_r + C dq_r + G + F| / torque limit, per joint.
        position_violations: joints whose q_r leaves the position range.
    """

    peak_velocity_ratio: np.ndarray
    peak_torque_ratio: np.ndarray
    position_violations: tuple[str, ...]

    def problems(self, torque_margin: float) -> list[str]:
        """Human-readable reasons the reference is not admissible (empty when it is)."""
        problems = [f"{name} leaves its position range" for name in self.position_violations]
        for i, name in enumerate(RIGHT_ARM_JOINTS):
            if self.peak_velocity_ratio[i] > 1.0:
                problems.append(
                    f"{name} reaches {self.peak_velocity_ratio[i]:.0%} of its velocity limit"
                )
            if self.peak_torque_ratio[i] > torque_margin:
                problems.append(
                    f"{name} needs {self.peak_torque_ratio[i]:.0%} of its torque limit "
                    f"(allowed {torque_margin:.0%})"
                )
        return problems


def check_admissible(
    reference: PiecewiseQuintic, model: ArmModel, sample_period_s: float = 5e-3
) -> AdmissibilityReport:
    """Sample the reference and compare it with the model's limits (inverse dynamics)."""
    times = np.arange(reference.start_time_s, reference.end_time_s + sample_period_s,
                      sample_period_s)
    position, velocity, acceleration = reference.sample_many(times)
    torque = np.array([
        model.inverse_dynamics(q, dq, ddq)
        for q, dq, ddq in zip(position, velocity, acceleration, strict=True)
    ])
    outside = (position < model.position_lower) | (position > model.position_upper)
    violations = tuple(name for i, name in enumerate(reference.joint_names) if outside[:, i].any())
    return AdmissibilityReport(
        peak_velocity_ratio=np.abs(velocity).max(axis=0) / model.velocity_limit,
        peak_torque_ratio=np.abs(torque).max(axis=0) / model.torque_limit,
        position_violations=violations,
    )
