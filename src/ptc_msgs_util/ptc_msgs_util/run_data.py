"""One run of the closed loop as aligned time series, whatever produced it.

The offline loop fills it directly; the bag reader fills it from a recording (ROS suite,
offline bag, or a real Baxter's).  Metrics, plots and CSV export take only this.
Row k is the k-th joint-state sample; every array has one row per sample.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class RunData:
    """Aligned per-sample series of one run.

    Attributes:
        label: a short name for legends (bag name, 'offline', ...).
        joint_names: the arm's joints, the column order of every (N, J) array.
        time_s: task time of each state sample, s (0 = task start).
        position, velocity: measured q, dq, rad and rad/s, (N, J).
        reference_position, reference_velocity, reference_acceleration: q_r, dq_r, ddq_r
            at the same instants, (N, J).
        command_torque: the torque command answering sample k, Nm (NaN where none), (N, J).
        applied_torque: the torque the robot applied from sample k on (its measured
            effort), Nm, (N, J).
        diagnostics: the controller's per-step channels answering sample k (names of
            ``CONTROLLER_DIAGNOSTIC_CHANNELS``: mu1, z_norm, w_norm, psi, compute_time_s),
            each (N,), NaN where unknown.
        torque_limit_nm: per-joint torque limits, (J,).
        params: law parameters and scenario, as recorded.
        extra: anything else a producer wants to pass on (loop statistics, lost counts...).
        carrying: (N,) bool, the gripper holds the object at sample k; None: the run has
            no gripper record.
    """

    label: str
    joint_names: tuple[str, ...]
    time_s: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    reference_position: np.ndarray
    reference_velocity: np.ndarray
    reference_acceleration: np.ndarray
    command_torque: np.ndarray
    applied_torque: np.ndarray
    diagnostics: dict[str, np.ndarray]
    torque_limit_nm: np.ndarray
    params: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)
    carrying: np.ndarray | None = None

    @property
    def error(self) -> np.ndarray:
        """Tracking error eps = q - q_r, rad, (N, J) (the paper's eq. (8))."""
        return self.position - self.reference_position

    @property
    def mu1(self) -> np.ndarray:
        """The scaling gain mu1 per sample (NaN where the controller did not report it)."""
        return self.diagnostics.get("mu1", np.full(self.num_samples, np.nan))

    @property
    def num_samples(self) -> int:
        return int(self.time_s.size)
