"""Many offline runs at once: :func:`~ptc_bringup.offline_loop.run_offline`, B runs a tick.

The runs of a batch share what fixes the shape of a run and the plant's rigid bodies: the
reference (waypoint file), the length, the step dt, the command delay and the plant's
mismatch (one Pinocchio model: ``pin.ModelPool`` holds one model per thread, not per run).
Each run has its own law (T, k + theta, eta, alpha, zeta, schedule), disturbance and initial
state.

Every run has its own controller and robot, the very objects the nodes and ``ptc simulate``
run (:class:`~ptc_controller.tracking.TrackingController`,
:class:`~ptc_baxter_sim.robot.SimulatedRightArm`): they decide (task time, expiry, the NaN
guard, suppression, gripper events; deliveries, timeouts, modes).  What is arithmetic on
(B, 7) arrays is done for all runs at once, by the functions the single run uses on
7-vectors: the law's (8)-(22) (:func:`~ptc_controller.law.scaled_terms`) and (21*) as one
``rneaInParallel``; the robot's G(q) as one ``rneaInParallel``; the plant's RK4 of (1)
(:func:`~ptc_baxter_sim.plant.rk4_step`) with one ``abaInParallel`` a stage, and its stops
(:func:`~ptc_baxter_sim.plant.apply_stops`).  A run resting on a stop takes its step
through its own :class:`~ptc_baxter_sim.plant.ArmPlant` (the stop's reaction is per run).

So a run of a batch equals ``run_offline`` of its scenario but for ``abaInParallel``, which
computes ABA in the world frame (``pin.aba``: the local frame), ~1e-12 rad apart;
``test_sweep.py`` holds it to 1e-9 rad.  No ROS, no clock but the wall time of the batch.
"""

from __future__ import annotations

import collections
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ptc_baxter_sim.plant import ArmPlant, DisturbanceColumns, apply_stops, rk4_step
from ptc_baxter_sim.robot import SimulatedRightArm
from ptc_baxter_sim.simulated_gripper import SimulatedGripper
from ptc_bringup.errors import BatchError
from ptc_bringup.offline_loop import (
    NS_PER_S,
    Scenario,
    TickGrid,
    deliver,
    offline_run_data,
    plant_model,
)
from ptc_controller.law import (
    GainColumns,
    GainSchedule,
    LawOutput,
    PrescribedTimeExpired,
    PrescribedTimeLaw,
    evaluate_batch,
    scaling_gain_mu1,
)
from ptc_controller.tracking import Command, TaskStep, TrackingController
from ptc_msgs_util.arm_model import ArmModel, parallel_rows
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic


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
        BatchError: scenarios that cannot share a batch (the message says which field).
    """
    if not scenarios:
        raise BatchError("a batch needs at least one run")
    first = scenarios[0]
    for scenario in scenarios:
        if batch_key(scenario) != batch_key(first):
            raise BatchError("runs of a batch must share mismatch, dt_s, delay_ticks and "
                             f"duration_s: {batch_key(scenario)} != {batch_key(first)}")
        if scenario.payload_mass_kg:
            raise BatchError("a batch carries no payload (payload_mass_kg must be 0)")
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
        raise BatchError("initial configurations must be finite")

    # --- each run's controller, robot and gripper: the objects run_offline drives ----------
    controllers = [TrackingController(PrescribedTimeLaw(s.law, estimate)) for s in scenarios]
    for controller, scenario in zip(controllers, scenarios, strict=True):
        controller.set_reference(grid)
        if scenario.gripper_events:
            controller.set_gripper_events(scenario.gripper_events)
    arms = [SimulatedRightArm(ArmPlant(model, dt, s.disturbance, q0[i], np.zeros(nv)))
            for i, s in enumerate(scenarios)]
    grippers = [SimulatedGripper(s.payload_mass_kg) for s in scenarios]
    sequences = [0] * size
    # --- what is arithmetic, for all runs at once -------------------------------------------
    gains = GainColumns.of([s.law for s in scenarios])
    disturbance = DisturbanceColumns([s.disturbance for s in scenarios])
    estimate_pool = pin.ModelPool(estimate.pin_model, threads)
    plant_pool = pin.ModelPool(model.pin_model, threads)
    friction, zero = model.friction, np.zeros((nv, size), order="F")

    def forward_dynamics(q, v, drive):  # ddq of (1) for every arm: one abaInParallel
        return parallel_rows(pin.abaInParallel(threads, plant_pool, q.T, v.T,
                                               (drive - friction(v)).T))

    stages = (forward_dynamics,) * 4

    q, v = q0.copy(), np.zeros((size, nv))
    on_stop = np.array([arm.plant.on_stop for arm in arms])
    limit_hits = np.zeros(size, dtype=np.int64)
    position = np.empty((num_ticks, size, nv))
    velocity = np.empty((num_ticks, size, nv))
    command = np.full((num_ticks, size, nv), np.nan)
    applied = np.empty((num_ticks, size, nv))
    mu1_series, z_series, w_series, psi_series = (np.full((num_ticks, size), np.nan)
                                                  for _ in range(4))
    carrying = np.zeros((num_ticks, size), dtype=bool)
    in_flight: collections.deque = collections.deque([None] * first.delay_ticks)

    started = time.perf_counter()
    for k in range(num_ticks):
        t, stamp = times[k], int(stamps[k])
        position[k], velocity[k] = q, v
        # --- the controllers: each decides, the law (21*) answers all at once -------------
        answers: list = [None] * size
        rows, steps, mu1 = [], [], []
        for i, controller in enumerate(controllers):
            step = controller.begin(stamp, stamp)
            if type(step) is not TaskStep:
                answers[i] = step
                continue
            try:
                mu1.append(scaling_gain_mu1(step.task_time_s, controller.law.params))
            except PrescribedTimeExpired as error:
                answers[i] = controller.expire(error)
                continue
            rows.append(i)
            steps.append(step)
        if rows:
            every = len(rows) == size
            picked = slice(None) if every else rows
            out = evaluate_batch(
                gains if every else GainColumns(*(column[rows] for column in gains)),
                np.array(mu1)[:, None], estimate, estimate_pool, threads, q[picked], v[picked],
                *(np.array([getattr(s.reference, field) for s in steps])
                  for field in ("position", "velocity", "acceleration")))
            saturated = estimate.saturate(out.torque)
            sent = []
            outputs = map(LawOutput, out.torque, mu1, out.w, out.z, out.psi[:, 0].tolist())
            for j, (i, step, output, torque) in enumerate(zip(rows, steps, outputs, saturated,
                                                              strict=True)):
                answer = answers[i] = controllers[i].finish(step, output, torque)
                if type(answer) is Command:
                    sent.append(j)
            if sent:
                runs = [rows[j] for j in sent]
                command[k, runs] = saturated[sent]
                mu1_series[k, runs] = out.mu1[sent, 0]
                psi_series[k, runs] = out.psi[sent, 0]
                z_series[k, runs] = np.sqrt(np.vecdot(out.z[sent], out.z[sent]))
                w_series[k, runs] = np.sqrt(np.vecdot(out.w[sent], out.w[sent]))
        in_flight.append(answers)
        delivered = in_flight.popleft()
        # --- the robots: each takes its command and decides its mode ----------------------
        if delivered is not None:
            for i, answer in enumerate(delivered):
                if type(answer) is Command:
                    sequences[i] = deliver(answer, t, arms[i], grippers[i], q[i], sequences[i])
        carrying[k] = [gripper.holding for gripper in grippers]
        needs_gravity = [arm.begin_step(t, q_arm) for arm, q_arm in zip(arms, q, strict=True)]
        gravity = parallel_rows(pin.rneaInParallel(threads, plant_pool, q.T, zero, zero)) \
            if any(needs_gravity) else zero.T
        motor = np.array([arm.motor_torque(q_arm, v_arm, g_arm if needed else None)
                          for arm, q_arm, v_arm, g_arm, needed
                          in zip(arms, q, v, gravity, needs_gravity, strict=True)])
        applied[k] = model.saturate(motor)
        # --- the plants: ArmPlant.step for all at once --------------------------------------
        t_plant = k * dt
        drives = tuple(applied[k] - disturbance.at(t_plant + offset)
                       for offset in (0.0, 0.5 * dt, dt))
        q_next, v_next, hit = apply_stops(*rk4_step(stages, q, v, dt, drives),
                                          model.position_lower, model.position_upper)
        limit_hits += hit & ~on_stop
        next_on_stop = hit
        for i in np.flatnonzero(on_stop):  # resting on a stop: the run's own plant steps it
            plant = arms[i].plant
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
        runs.append(BatchRun(run, int(limit_hits[i]), int(arms[i].timeouts),
                             bool(scenario.law.schedule is GainSchedule.UNCLIPPED
                                  and not controllers[i].commanding)))
    return BatchResult(runs, wall_time)
