"""The closed loop without ROS: the cores the nodes run, driven tick by tick.

The controller is ``pt_controller``'s core (:class:`TrackingController`: task start, reference
at the state's time, the law, saturation, suppression of the robot's gravity compensation,
expiry of the unclipped law), the robot is ``baxter_sim``'s (:class:`SimulatedRightArm`:
zero-order hold, command timeout and position hold, its own gravity compensation, limits).

Tick k at t_k = k dt: the plant's true state x_k is sampled; the controller answers it with
the reference at t_k; the robot integrates [t_k, t_(k+1)) with the command that answered the
state ``delay_ticks`` earlier (one tick on the real loop: the command for x_k arrives during
[t_k, t_(k+1)) and is applied from t_(k+1)).  Until the first command arrives the robot holds
its pose, as it does at start-up.
"""

from __future__ import annotations

import collections
import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from ptc_baxter_sim.plant import ArmPlant, Disturbance
from ptc_baxter_sim.robot import SimulatedRightArm
from ptc_baxter_sim.simulated_gripper import SimulatedGripper
from ptc_bringup.errors import ScenarioError
from ptc_controller.law import PrescribedTimeLaw, PrescribedTimeParams
from ptc_controller.parameters import law_values
from ptc_controller.tracking import Command, TrackingController
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch
from ptc_msgs_util.gripper import GripperCommand, GripperEvent, check_event_order
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import GridSampledReference, PiecewiseQuintic
from ptc_trajectory.pick_and_place import pick_and_place_reference

NS_PER_S = 1_000_000_000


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
        gripper_events: the task's grips and releases (task time), sent by the controller.
        payload_mass_kg: the object's mass; the plant carries it from a grip to the release.
        payload_known: the controller's estimate includes it while gripping.
    """

    law: PrescribedTimeParams = PrescribedTimeParams()
    disturbance: Disturbance = Disturbance()
    mismatch: ModelMismatch = ModelMismatch()
    initial_offset_deg: float = 20.0
    dt_s: float = 1e-3
    delay_ticks: int = 1
    duration_s: float | None = None
    gripper_events: tuple[GripperEvent, ...] = ()
    payload_mass_kg: float = 0.0
    payload_known: bool = False

    def __post_init__(self) -> None:
        if not (self.dt_s > 0.0 and np.isfinite(self.dt_s)):
            raise ScenarioError(f"dt_s must be > 0, got {self.dt_s}")
        if not isinstance(self.delay_ticks, int) or self.delay_ticks < 0:
            raise ScenarioError(f"delay_ticks must be an integer >= 0, got {self.delay_ticks}")
        if self.duration_s is not None and not (self.duration_s > 0.0):
            raise ScenarioError(f"duration_s must be > 0, got {self.duration_s}")
        if not np.isfinite(self.initial_offset_deg):
            raise ScenarioError("initial_offset_deg must be finite")
        if not (np.isfinite(self.payload_mass_kg) and self.payload_mass_kg >= 0.0):
            raise ScenarioError(f"payload_mass_kg must be >= 0, got {self.payload_mass_kg}")
        check_event_order(list(self.gripper_events))

    def describe(self) -> dict:
        """JSON-ready description (the ``params`` of the summary)."""
        return {
            "law": law_values(self.law),  # by the controller's parameter names
            "disturbance": dataclasses.asdict(self.disturbance),
            "mismatch": dataclasses.asdict(self.mismatch),
            "initial_offset_deg": self.initial_offset_deg,
            "dt_s": self.dt_s,
            "delay_ticks": self.delay_ticks,
            "payload": {"mass_kg": self.payload_mass_kg, "known": self.payload_known},
            "gripper_events": [dataclasses.asdict(event) for event in self.gripper_events],
        }


@dataclass
class OfflineResult:
    """A finished offline run: the series, and how long it took."""

    run: RunData
    wall_time_s: float
    plant_limit_hits: int
    controller: TrackingController
    robot: SimulatedRightArm

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second of the loop itself."""
        simulated = self.run.time_s[-1] - self.run.time_s[0] + self.run.params["dt_s"]
        return float(simulated / self.wall_time_s)


def plant_model(scenario: Scenario, estimate: ArmModel) -> ArmModel:
    """The plant's model: the estimate's URDF with the scenario's mismatch."""
    return estimate if scenario.mismatch.is_exact else estimate.with_mismatch(scenario.mismatch)


@dataclass(frozen=True)
class TickGrid:
    """The ticks of a run: t_k = k dt from the task start, as stamps and as task time.

    Attributes:
        dt_ns: the step, ns.
        stamps_ns: each state's stamp, ns (task start 0), int64.
        times_s: the task time the controller gives each state, s.
        reference: the reference sampled at those times.
    """

    dt_ns: int
    stamps_ns: np.ndarray
    times_s: np.ndarray
    reference: GridSampledReference

    @staticmethod
    def count(scenario: Scenario, reference: PiecewiseQuintic) -> tuple[int, int]:
        """(step in ns, ticks) of the run: its duration (the reference's end if None) at dt."""
        duration = scenario.duration_s if scenario.duration_s is not None else \
            reference.end_time_s
        return int(round(scenario.dt_s * NS_PER_S)), int(round(duration / scenario.dt_s)) + 1

    @classmethod
    def end_s(cls, scenario: Scenario, reference: PiecewiseQuintic) -> float:
        """The task time of the run's last tick, s (without sampling the reference)."""
        dt_ns, num_ticks = cls.count(scenario, reference)
        return (num_ticks - 1) * dt_ns * 1e-9

    @classmethod
    def of(cls, scenario: Scenario, reference: PiecewiseQuintic) -> TickGrid:
        """The run's ticks: its duration (the reference's end if None) at ``dt_s``."""
        dt_ns, num_ticks = cls.count(scenario, reference)
        stamps = np.arange(num_ticks, dtype=np.int64) * dt_ns
        times = stamps * 1e-9
        return cls(dt_ns, stamps, times, GridSampledReference(reference, times))


def offline_run_data(scenario: Scenario, estimate: ArmModel, ticks: TickGrid,
                     position: np.ndarray, velocity: np.ndarray, command: np.ndarray,
                     applied: np.ndarray, diagnostics: dict[str, np.ndarray],
                     carrying: np.ndarray) -> RunData:
    """An offline run's series as :class:`RunData` (``carrying`` kept if the task grips)."""
    grid = ticks.reference
    return RunData(
        label="offline",
        joint_names=estimate.joint_names,
        time_s=ticks.times_s,
        position=position,
        velocity=velocity,
        reference_position=grid.position,
        reference_velocity=grid.velocity,
        reference_acceleration=grid.acceleration,
        command_torque=command,
        applied_torque=applied,
        diagnostics=diagnostics,
        torque_limit_nm=estimate.torque_limit.copy(),
        params=scenario.describe(),
        carrying=carrying if scenario.gripper_events else None,
    )


def deliver(command: Command, t_s: float, arm: SimulatedRightArm, gripper: SimulatedGripper,
            q: np.ndarray, sequence: int) -> int:
    """What the robot does with a command arriving at ``t_s`` with the arm at ``q``.

    Its gripper events first (the node sends them before the torque; a grip or release
    changes what the plant carries), then the suppression request, then the torque.
    Returns the sequence number of the last gripper command.
    """
    for event in command.gripper:
        sequence += 1
        if gripper.apply(GripperCommand(event.action, None, "offline", sequence),
                         arm.model.end_effector_position(q)):
            arm.plant.set_payload(gripper.carried_mass_kg)
    if command.suppress_gravity:
        arm.suppress_gravity_compensation(t_s)
    arm.command_torque(t_s, command.torque)
    return sequence


def run_offline(
    scenario: Scenario,
    reference: PiecewiseQuintic | None = None,
    estimate: ArmModel | None = None,
    q0: np.ndarray | None = None,
    controller: TrackingController | None = None,
) -> OfflineResult:
    """Run controller, robot and reference together; returns every tick.

    Args:
        scenario: parameters of the run.
        reference: the joint reference; the built-in pick-and-place if None.
        estimate: the controller's model (loaded from the default URDF if None).  The plant
            uses the same URDF with ``scenario.mismatch`` applied.
        q0: initial configuration; default q_r(0) + ``initial_offset_deg`` on every joint.
        controller: the controller to run (its reference is set here); by default the
            prescribed-time law of ``scenario.law`` on ``estimate``.
    """
    reference = reference or pick_and_place_reference()
    estimate = estimate or ArmModel()
    model = plant_model(scenario, estimate)
    if controller is None:
        controller = TrackingController(PrescribedTimeLaw(scenario.law, estimate))
    ticks = TickGrid.of(scenario, reference)
    dt_ns, stamps, times, grid = ticks.dt_ns, ticks.stamps_ns, ticks.times_s, ticks.reference
    num_ticks = stamps.size
    controller.set_reference(grid)
    if q0 is None:
        q0 = grid.position[0] + np.radians(scenario.initial_offset_deg)
    plant = ArmPlant(model, dt_ns / NS_PER_S, scenario.disturbance, q0,
                     np.zeros(estimate.nv))
    arm = SimulatedRightArm(plant)
    gripper = SimulatedGripper(scenario.payload_mass_kg)
    if scenario.gripper_events:
        controller.set_gripper_events(scenario.gripper_events)
    if scenario.payload_known and scenario.payload_mass_kg:
        controller.know_payload(estimate.with_payload(scenario.payload_mass_kg))
    carrying = np.zeros(num_ticks, dtype=bool)
    sequence = 0

    num_joints = estimate.nv
    position = np.empty((num_ticks, num_joints))
    velocity = np.empty((num_ticks, num_joints))
    command = np.full((num_ticks, num_joints), np.nan)
    applied = np.empty((num_ticks, num_joints))
    mu1, z_norm, w_norm, psi = (np.full(num_ticks, np.nan) for _ in range(4))
    # Answers computed but not yet delivered: the robot holds its pose until the first one.
    in_flight: collections.deque = collections.deque([None] * scenario.delay_ticks)
    answer_state = controller.answer

    started = time.perf_counter()
    for k, stamp in enumerate(stamps.tolist()):
        t = times[k]
        q, dq = plant.q, plant.dq
        position[k] = q
        velocity[k] = dq
        answer = answer_state(stamp, stamp, q, dq)
        if isinstance(answer, Command):
            command[k] = answer.torque
            mu1[k] = answer.law.mu1
            psi[k] = answer.law.psi
            z_norm[k] = answer.law.z @ answer.law.z
            w_norm[k] = answer.law.w @ answer.law.w
        in_flight.append(answer)
        delivered = in_flight.popleft()
        if isinstance(delivered, Command):
            sequence = deliver(delivered, t, arm, gripper, plant.q, sequence)
        carrying[k] = gripper.holding
        applied[k] = arm.step(t).applied_torque
    wall_time = time.perf_counter() - started

    run = offline_run_data(scenario, estimate, ticks, position, velocity, command, applied,
                           {"mu1": mu1, "z_norm": np.sqrt(z_norm), "w_norm": np.sqrt(w_norm),
                            "psi": psi}, carrying)
    return OfflineResult(run=run, wall_time_s=wall_time, plant_limit_hits=plant.limit_hits,
                         controller=controller, robot=arm)
