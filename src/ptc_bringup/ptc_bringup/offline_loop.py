"""The closed loop without ROS: the same law, plant and reference cores as the nodes.

Tick k at t_k = k dt: the plant's true state x_k is sampled; the controller answers it with
the reference at t_k; the plant integrates [t_k, t_(k+1)) with the torque that answered the
state ``delay_ticks`` earlier (one tick on the real loop: the command for x_k arrives during
[t_k, t_(k+1)) and is applied from t_(k+1)).  Before the first answer arrives the robot holds
its pose with its own gravity compensation.
"""

from __future__ import annotations

import collections
import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from ptc_baxter_sim.plant import ArmPlant, Disturbance
from ptc_controller.law import PrescribedTimeLaw, PrescribedTimeParams
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.pick_and_place import pick_and_place_reference


@dataclass(frozen=True)
class Scenario:
    """Everything that defines one offline run; defaults are the paper's Sec. 6.

    Attributes:
        law: controller parameters (T = 6, k + theta = 5, eta = 0.005, alpha = 2, zeta = 0.4).
        disturbance: D(t) = 0.1 sin(5 t) [+ bias] on every joint, Nm.
        mismatch: plant versus the controller's estimate (exact by default).
        initial_offset_deg: q(0) = q_r(0) + offset on every joint (dq(0) = 0).
        dt_s: plant and controller period, s.
        delay_ticks: ticks between sampling a state and applying its answer (>= 0).
        duration_s: length of the run; None runs to the end of the reference.
    """

    law: PrescribedTimeParams = PrescribedTimeParams()
    disturbance: Disturbance = Disturbance()
    mismatch: ModelMismatch = ModelMismatch()
    initial_offset_deg: float = 20.0
    dt_s: float = 1e-3
    delay_ticks: int = 1
    duration_s: float | None = None

    def __post_init__(self) -> None:
        if not (self.dt_s > 0.0 and np.isfinite(self.dt_s)):
            raise ValueError(f"dt_s must be > 0, got {self.dt_s}")
        if not isinstance(self.delay_ticks, int) or self.delay_ticks < 0:
            raise ValueError(f"delay_ticks must be an integer >= 0, got {self.delay_ticks}")
        if self.duration_s is not None and not (self.duration_s > 0.0):
            raise ValueError(f"duration_s must be > 0, got {self.duration_s}")
        if not np.isfinite(self.initial_offset_deg):
            raise ValueError("initial_offset_deg must be finite")

    def describe(self) -> dict:
        """JSON-ready description (the ``params`` of the summary)."""
        law = dataclasses.asdict(self.law)
        law["schedule"] = self.law.schedule.value
        return {
            "law": law,
            "disturbance": dataclasses.asdict(self.disturbance),
            "mismatch": dataclasses.asdict(self.mismatch),
            "initial_offset_deg": self.initial_offset_deg,
            "dt_s": self.dt_s,
            "delay_ticks": self.delay_ticks,
        }


@dataclass
class OfflineResult:
    """A finished offline run: the series, and how long it took."""

    run: RunData
    wall_time_s: float
    plant_limit_hits: int

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second of the loop itself."""
        simulated = self.run.time_s[-1] - self.run.time_s[0] + self.run.params["dt_s"]
        return float(simulated / self.wall_time_s)


def run_offline(
    scenario: Scenario,
    reference: PiecewiseQuintic | None = None,
    estimate: ArmModel | None = None,
    q0: np.ndarray | None = None,
) -> OfflineResult:
    """Run controller, plant and reference together; returns every tick.

    Args:
        scenario: parameters of the run.
        reference: the joint reference; the built-in pick-and-place if None.
        estimate: the controller's model (loaded from the default URDF if None).  The plant
            uses the same URDF with ``scenario.mismatch`` applied.
        q0: initial configuration; default q_r(0) + ``initial_offset_deg`` on every joint.
    """
    reference = reference or pick_and_place_reference()
    estimate = estimate or ArmModel()
    plant_model = estimate if scenario.mismatch.is_exact else estimate.with_mismatch(
        scenario.mismatch)
    law = PrescribedTimeLaw(scenario.law, estimate)
    duration = scenario.duration_s if scenario.duration_s is not None else reference.end_time_s
    num_ticks = int(round(duration / scenario.dt_s)) + 1
    times = np.arange(num_ticks) * scenario.dt_s
    q_r, dq_r, ddq_r = reference.sample_many(times)
    if q0 is None:
        q0 = q_r[0] + np.radians(scenario.initial_offset_deg)
    plant = ArmPlant(plant_model, scenario.dt_s, scenario.disturbance, q0, np.zeros(estimate.nv))

    num_joints = estimate.nv
    position = np.empty((num_ticks, num_joints))
    velocity = np.empty((num_ticks, num_joints))
    command = np.empty((num_ticks, num_joints))
    applied = np.empty((num_ticks, num_joints))
    mu1 = np.empty(num_ticks)
    z_norm = np.empty(num_ticks)
    w_norm = np.empty(num_ticks)
    psi = np.empty(num_ticks)
    # Torques in flight: answers computed but not yet applied (the robot holds G until then).
    in_flight = collections.deque([plant_model.gravity(plant.q)] * scenario.delay_ticks)
    compute = law.compute
    saturate = estimate.saturate
    step = plant.step

    started = time.perf_counter()
    for k in range(num_ticks):
        q, dq = plant.q, plant.dq
        position[k] = q
        velocity[k] = dq
        out = compute(times[k], q, dq, q_r[k], dq_r[k], ddq_r[k])
        torque = saturate(out.torque)
        command[k] = torque
        mu1[k] = out.mu1
        psi[k] = out.psi
        z_norm[k] = out.z @ out.z
        w_norm[k] = out.w @ out.w
        if in_flight:
            in_flight.append(torque)
            torque = in_flight.popleft()
        applied[k] = step(torque)
    wall_time = time.perf_counter() - started

    run = RunData(
        label="offline",
        joint_names=estimate.joint_names,
        time_s=times,
        position=position,
        velocity=velocity,
        reference_position=q_r,
        reference_velocity=dq_r,
        reference_acceleration=ddq_r,
        command_torque=command,
        applied_torque=applied,
        diagnostics={"mu1": mu1, "z_norm": np.sqrt(z_norm), "w_norm": np.sqrt(w_norm),
                     "psi": psi},
        torque_limit_nm=estimate.torque_limit.copy(),
        params=scenario.describe(),
    )
    return OfflineResult(run=run, wall_time_s=wall_time, plant_limit_hits=plant.limit_hits)
