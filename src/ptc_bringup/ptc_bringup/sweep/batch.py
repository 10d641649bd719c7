"""Many offline runs at once: ``ptc simulate``'s closed loop, vectorised across runs.

The runs of a batch share what fixes the shape of a run and the plant's rigid bodies: the
reference (waypoint file), the length, the step dt, the command delay and the plant's
mismatch (one Pinocchio model: ``pin.ModelPool`` holds one model per thread, not per run).
Each run has its own law (T, k + theta, eta, alpha, zeta, schedule), disturbance and initial
state.  Per tick k, for all runs together (arrays (B, 7)):

- the controller (:class:`~ptc_controller.tracking.TrackingController`): mu1 of (9)/(46)
  or 1 (fixed), w (11), z (14), psi (22), then (21*) tau = M_hat (ddq_r - (k + theta +
  eta psi^2) z) + G_hat as one ``rneaInParallel`` with zero velocity, plus F_hat(dq);
  saturated; the unclipped law stops commanding at t >= T; a non-finite torque is not
  sent; gravity-compensation suppression every 100 ms;
- the robot (:class:`~ptc_baxter_sim.robot.SimulatedRightArm`): the command that answered
  the state ``delay_ticks`` earlier, its own gravity compensation unless suppressed, the
  0.2 s command timeout and the position-hold servo (before the first command too);
- the plant (:class:`~ptc_baxter_sim.plant.ArmPlant`): RK4 of (1) with four
  ``abaInParallel`` calls, torque saturation and the joint stops.  A run resting on a stop
  takes its step through its own :class:`ArmPlant` (the stop's reaction is per run).

Same operations in the same order as the single run, so a run of a batch equals
``run_offline`` of its scenario to ~1e-12 rad (the batched ABA differs from ``pin.aba`` in
the last bits); ``test_sweep.py`` holds it to 1e-9 rad.  No ROS, no clock but the wall time
of the whole batch.
"""

from __future__ import annotations

import collections
import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ptc_baxter_sim.plant import ArmPlant
from ptc_baxter_sim.robot import RobotConfig, hold_servo_torque
from ptc_baxter_sim.simulated_gripper import SimulatedGripper
from ptc_bringup.offline_loop import (
    NS_PER_S,
    Scenario,
    TickGrid,
    offline_run_data,
    plant_model,
)
from ptc_controller.law import GainSchedule, scaled_terms
from ptc_controller.tracking import TrackingPolicy
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.gripper import GripperCommand
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic

_TORQUE, _HOLD = 1, 0


@dataclass
class BatchRun:
    """One finished run of a batch: what ``ptc simulate`` reports of it.

    Attributes:
        run: the series (as :func:`~ptc_bringup.offline_loop.run_offline` gives them).
        plant_limit_hits: steps that ended on a joint stop.
        timeouts: the robot's command timeouts.
        expired: the unclipped law reached T and the controller stopped commanding.
    """

    run: RunData
    plant_limit_hits: int
    timeouts: int
    expired: bool


@dataclass
class BatchResult:
    """The runs of one batch, in the order given, and the batch's wall time."""

    runs: list[BatchRun]
    wall_time_s: float

    @property
    def simulated_s(self) -> float:
        """Simulated seconds of all runs together."""
        return float(sum(r.run.time_s[-1] - r.run.time_s[0] + r.run.params["dt_s"]
                         for r in self.runs))


def batch_key(scenario: Scenario) -> tuple:
    """What runs must share to be simulated in one batch (with the same reference)."""
    return (scenario.mismatch, scenario.dt_s, scenario.delay_ticks, scenario.duration_s)


def _column(values) -> np.ndarray:
    return np.asarray(values, dtype=float)[:, None]


def run_batch(scenarios: list[Scenario], reference: PiecewiseQuintic, estimate: ArmModel,
              q0: np.ndarray | None = None, threads: int = 1) -> BatchResult:
    """Run ``scenarios`` together; each equals ``run_offline(scenario, reference, estimate)``.

    Args:
        scenarios: the runs; they must share :func:`batch_key` and carry no payload.
        reference: the joint reference of every run.
        estimate: the controller's model; the plant is it with the scenarios' mismatch.
        q0: initial configurations (B, 7), rad; default q_r(0) + the scenario's
            ``initial_offset_deg`` on every joint.
        threads: Pinocchio threads per batched call (1 where Ray spreads batches over cores).

    Raises:
        ValueError: scenarios that cannot share a batch (the message says which field).
    """
    if not scenarios:
        raise ValueError("a batch needs at least one run")
    first = scenarios[0]
    for scenario in scenarios:
        if batch_key(scenario) != batch_key(first):
            raise ValueError("runs of a batch must share mismatch, dt_s, delay_ticks and "
                             f"duration_s: {batch_key(scenario)} != {batch_key(first)}")
        if scenario.payload_mass_kg:
            raise ValueError("a batch carries no payload (payload_mass_kg must be 0)")
    size, nv = len(scenarios), estimate.nv
    model = plant_model(first, estimate)
    ticks = TickGrid.of(first, reference)
    stamps, times, grid = ticks.stamps_ns, ticks.times_s, ticks.reference
    num_ticks = stamps.size
    dt = ticks.dt_ns / NS_PER_S  # the plant's step, as ArmPlant keeps it
    if q0 is None:
        q0 = grid.position[0] + np.radians([[s.initial_offset_deg] for s in scenarios])
    q0 = np.array(np.broadcast_to(q0, (size, nv)), dtype=float)
    if not np.isfinite(q0).all():
        raise ValueError("initial configurations must be finite")

    # --- per-run parameters, (B, 1) columns -------------------------------------------------
    laws = [s.law for s in scenarios]
    period = _column([law.terminal_time_s for law in laws])
    clip_at = _column([law.zeta * law.terminal_time_s for law in laws])
    k_theta = _column([law.k_plus_theta for law in laws])
    eta = _column([law.eta for law in laws])
    alpha = _column([law.alpha for law in laws])
    clipped = np.array([law.schedule is GainSchedule.CLIPPED for law in laws])[:, None]
    fixed = np.array([law.schedule is GainSchedule.FIXED for law in laws])[:, None]
    unclipped = ~(clipped | fixed)
    amplitude = _column([s.disturbance.amplitude_nm for s in scenarios])
    frequency = _column([s.disturbance.frequency_rad_s for s in scenarios])
    bias = _column([s.disturbance.bias_nm for s in scenarios])

    estimate_pool = pin.ModelPool(estimate.pin_model, threads)
    plant_pool = pin.ModelPool(model.pin_model, threads)
    robot = RobotConfig()
    policy = TrackingPolicy()
    omega = robot.hold_frequency_rad_s
    lower, upper = model.position_lower, model.position_upper
    friction = model.friction

    # --- state --------------------------------------------------------------------------------
    q, v = q0.copy(), np.zeros((size, nv))
    commanding = np.ones(size, dtype=bool)
    last_suppression = np.full(size, -1, dtype=np.int64)  # -1: none yet
    mode = np.full(size, _HOLD)
    hold_position = q.copy()
    hold_inertia = np.array([np.diag(model.mass_matrix(row)) for row in q])
    command_hold = np.zeros((size, nv))
    command_time = np.full(size, -math.inf)
    suppressed_until = np.full(size, -math.inf)
    timeouts = np.zeros(size, dtype=np.int64)
    limit_hits = np.zeros(size, dtype=np.int64)
    on_stop = np.array([bool(np.any(row <= lower) or np.any(row >= upper)) for row in q])
    stop_plants: dict[int, ArmPlant] = {}
    grippers = [SimulatedGripper(0.0) for _ in scenarios]
    events = [s.gripper_events for s in scenarios]
    next_event = [0] * size
    next_event_time = np.array([e[0].time_s if e else math.inf for e in events])
    sequence = [0] * size
    zero = np.zeros((nv, size), order="F")

    position = np.empty((num_ticks, size, nv))
    velocity = np.empty((num_ticks, size, nv))
    command = np.full((num_ticks, size, nv), np.nan)
    applied = np.empty((num_ticks, size, nv))
    mu1_series, z_series, w_series, psi_series = (np.full((num_ticks, size), np.nan)
                                                  for _ in range(4))
    carrying = np.zeros((num_ticks, size), dtype=bool)
    holding_now = np.zeros(size, dtype=bool)
    in_flight: collections.deque = collections.deque([None] * first.delay_ticks)

    started = time.perf_counter()
    for k in range(num_ticks):
        t, stamp = times[k], int(stamps[k])
        position[k], velocity[k] = q, v
        # --- the controller: TrackingController.answer, for every run ---------------------
        asked = commanding.copy()
        expired_now = commanding & unclipped[:, 0] & (t >= period[:, 0])
        commanding &= ~expired_now
        # (9) / (46): T / (T - min(t, zeta T)) clipped, T / (T - t) unclipped before T
        remaining = np.where(clipped, period - np.minimum(t, clip_at),
                             np.where(unclipped & commanding[:, None], period - t, period))
        mu1 = np.where(fixed, 1.0, period / remaining)
        w, z, psi, acceleration = scaled_terms(
            mu1, alpha, period, k_theta, eta, q - grid.position[k], v - grid.velocity[k],
            np.sqrt(np.einsum("ij,ij->i", v, v))[:, None], grid.acceleration[k])  # (8)-(22)
        torque = pin.rneaInParallel(threads, estimate_pool, q.T, zero, acceleration.T).T
        torque = estimate.saturate(torque + estimate.friction(v))  # (21*), saturated
        answered = commanding & np.isfinite(torque.sum(axis=1))
        suppress = answered & ((last_suppression < 0)
                               | (stamp - last_suppression >= policy.suppression_period_ns))
        last_suppression[suppress] = stamp
        every = answered.all()
        rows = slice(None) if every else answered  # (a mask costs copies; all answer, mostly)
        command[k, rows] = torque if every else torque[answered]
        mu1_series[k, rows] = mu1[rows, 0]
        psi_series[k, rows] = psi[rows, 0]
        z_series[k, rows] = np.sqrt(np.einsum("ij,ij->i", z, z))[rows]
        w_series[k, rows] = np.sqrt(np.einsum("ij,ij->i", w, w))[rows]
        due = []  # the task's gripper events, consumed as the controller does, sent if answered
        for i in np.flatnonzero(asked & (next_event_time <= t)):
            run_events, sent = events[i], []
            while next_event[i] < len(run_events) and run_events[next_event[i]].time_s <= t:
                sent.append(run_events[next_event[i]])
                next_event[i] += 1
            next_event_time[i] = run_events[next_event[i]].time_s \
                if next_event[i] < len(run_events) else math.inf
            if sent and answered[i]:
                due.append((i, sent))
        in_flight.append((torque, answered, suppress, due))
        delivered = in_flight.popleft()
        # --- the robot: SimulatedRightArm, what it does with an arriving command ----------
        if delivered is not None:
            sent_torque, sent, sent_suppress, sent_events = delivered
            for i, run_events in sent_events:
                for event in run_events:
                    sequence[i] += 1
                    grippers[i].apply(GripperCommand(event.action, None, "offline", sequence[i]),
                                      model.end_effector_position(q[i]))
                holding_now[i] = grippers[i].holding
            suppressed_until[sent_suppress] = t + robot.gravity_suppression_window_s
            command_hold[sent] = sent_torque[sent]
            command_time[sent] = t
            mode[sent] = _TORQUE
        carrying[k] = holding_now
        timed_out = (mode == _TORQUE) & (t - command_time > robot.command_timeout_s)
        for i in np.flatnonzero(timed_out):
            timeouts[i] += 1
            mode[i] = _HOLD
            hold_position[i] = q[i]
            hold_inertia[i] = np.diag(model.mass_matrix(q[i]))
        holding = mode == _HOLD  # else TORQUE: a batch's arm is never disabled
        compensating = holding | ~(t < suppressed_until)
        motor = command_hold  # every run in torque mode, suppressed: the usual tick
        if compensating.any():
            gravity = pin.rneaInParallel(threads, plant_pool, q.T, zero, zero).T
            motor = command_hold + np.where(compensating[:, None], gravity, 0.0)
            if holding.any():
                servo = hold_servo_torque(hold_inertia, omega, hold_position, q, v)
                motor = np.where(holding[:, None], gravity + friction(v) + servo, motor)
        torque_applied = model.saturate(motor)
        applied[k] = torque_applied
        # --- the plant: ArmPlant.step ---------------------------------------------------------
        t_plant = k * dt
        half = 0.5 * dt
        drive_start = torque_applied - (amplitude * np.sin(frequency * t_plant) + bias)
        drive_mid = torque_applied - (amplitude * np.sin(frequency * (t_plant + half)) + bias)
        drive_end = torque_applied - (amplitude * np.sin(frequency * (t_plant + dt)) + bias)
        a1 = pin.abaInParallel(threads, plant_pool, q.T, v.T, (drive_start - friction(v)).T).T
        v2 = v + half * a1
        a2 = pin.abaInParallel(threads, plant_pool, (q + half * v).T, v2.T,
                               (drive_mid - friction(v2)).T).T
        v3 = v + half * a2
        a3 = pin.abaInParallel(threads, plant_pool, (q + half * v2).T, v3.T,
                               (drive_mid - friction(v3)).T).T
        v4 = v + dt * a3
        a4 = pin.abaInParallel(threads, plant_pool, (q + dt * v3).T, v4.T,
                               (drive_end - friction(v4)).T).T
        sixth = dt / 6.0
        q_next = q + sixth * (v + 2.0 * (v2 + v3) + v4)
        v_next = v + sixth * (a1 + 2.0 * (a2 + a3) + a4)
        clamped = np.minimum(np.maximum(q_next, lower), upper)
        hit = (clamped != q_next).any(axis=1)
        pushing_out = ((clamped > q_next) & (v_next < 0.0)) | ((clamped < q_next) & (v_next > 0.0))
        v_next = np.where(hit[:, None] & pushing_out, 0.0, v_next)
        q_next = np.where(hit[:, None], clamped, q_next)
        limit_hits += hit & ~on_stop
        next_on_stop = hit
        for i in np.flatnonzero(on_stop):  # resting on a stop: the run's own plant steps it
            plant = stop_plants.get(i)
            if plant is None:
                plant = stop_plants[i] = ArmPlant(model, dt, scenarios[i].disturbance,
                                                  q[i], v[i])
            plant.restore(q[i], v[i], k, True)
            hits_before = plant.limit_hits
            plant.step(motor[i])
            q_next[i], v_next[i] = plant.q, plant.dq
            limit_hits[i] += plant.limit_hits - hits_before
            next_on_stop[i] = plant.on_stop
        q, v, on_stop = q_next, v_next, next_on_stop
    wall_time = time.perf_counter() - started

    runs = []
    for i, scenario in enumerate(scenarios):
        run = offline_run_data(
            scenario, estimate, ticks, position[:, i].copy(), velocity[:, i].copy(),
            command[:, i].copy(), applied[:, i].copy(),
            {"mu1": mu1_series[:, i].copy(), "z_norm": z_series[:, i].copy(),
             "w_norm": w_series[:, i].copy(), "psi": psi_series[:, i].copy()},
            carrying[:, i].copy())
        runs.append(BatchRun(run, int(limit_hits[i]), int(timeouts[i]),
                             bool(scenario.law.schedule is GainSchedule.UNCLIPPED
                                  and not commanding[i])))
    return BatchResult(runs, wall_time)

