"""Simulated dynamics of Baxter's right arm: eq. (1) integrated at a fixed step.

    M(q) ddq + C(q, dq) dq + G(q) + F(dq) + D(t) = sat(tau)                              (1)

Forward dynamics by Pinocchio's ABA; classical RK4 with the torque held over the step (a
zero-order hold, like a motor driver between two commands); torques saturated at the joint
limits; position limits as inelastic hard stops.  The plant model may differ from the
controller's estimate (``ArmModel(mismatch=...)``).  No ROS, no clock: time is state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ptc_baxter_sim.errors import PlantSetupError
from ptc_msgs_util.arm_model import ArmModel


@dataclass(frozen=True)
class Disturbance:
    """D(t) = a sin(w t + phi) + b on every joint, Nm.

    The paper's Sec. 6: a = 0.1, w = 5, b = 0 or 0.05, phi = 0; a sweep may vary phi (the
    disturbance's phase at the task's start, rad).
    """

    amplitude_nm: float = 0.1
    frequency_rad_s: float = 5.0
    bias_nm: float = 0.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        for name in ("amplitude_nm", "frequency_rad_s", "bias_nm", "phase_rad"):
            if not math.isfinite(getattr(self, name)):
                raise PlantSetupError(f"{name} must be finite, got {getattr(self, name)}")

    def at(self, t_s: float) -> float:
        """D_i(t), the same on every joint, Nm."""
        return self.amplitude_nm * math.sin(self.frequency_rad_s * t_s + self.phase_rad) + \
            self.bias_nm


NO_DISTURBANCE = Disturbance(0.0, 0.0, 0.0)


class DisturbanceColumns:
    """The disturbances of B arms, D_b(t) as a (B, 1) column (broadcast over their joints)."""

    def __init__(self, disturbances: list[Disturbance]) -> None:
        def column(name):
            return np.array([getattr(d, name) for d in disturbances], dtype=float)[:, None]

        self.amplitude_nm = column("amplitude_nm")
        self.frequency_rad_s = column("frequency_rad_s")
        self.bias_nm = column("bias_nm")
        self.phase_rad = column("phase_rad")

    def at(self, t_s: float) -> np.ndarray:
        """D_b(t) of :meth:`Disturbance.at` for every arm (numpy's sin equals math.sin)."""
        return self.amplitude_nm * np.sin(self.frequency_rad_s * t_s + self.phase_rad) + \
            self.bias_nm


def rk4_step(stages, q: np.ndarray, v: np.ndarray, dt: float, drives, a1=None):
    """One classical RK4 step of x = (q, dq), f(x) = (dq, ddq(q, dq, drive)).

    ``stages`` are four functions (q, dq, drive) -> ddq, one per RK4 stage (ABA returns a
    view into its workspace: a stage's result must outlive the next stage's call);
    ``drives`` the torque at the start, middle and end of the step (a zero-order hold of the
    motors' torque minus D(t)); ``a1`` the first stage's result if already known.
    Elementwise: one arm (7-vectors) or B arms ((B, 7), each stage answering for all).
    Returns (q, dq) at the end of the step, before the joint stops.
    """
    drive_start, drive_mid, drive_end = drives
    stage1, stage2, stage3, stage4 = stages
    half = 0.5 * dt
    if a1 is None:
        a1 = stage1(q, v, drive_start)
    v2 = v + half * a1
    a2 = stage2(q + half * v, v2, drive_mid)
    v3 = v + half * a2
    a3 = stage3(q + half * v2, v3, drive_mid)
    v4 = v + dt * a3
    a4 = stage4(q + dt * v3, v4, drive_end)
    sixth = dt / 6.0
    return q + sixth * (v + 2.0 * (v2 + v3) + v4), v + sixth * (a1 + 2.0 * (a2 + a3) + a4)


def apply_stops(q_next: np.ndarray, v_next: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    """The position limits as inelastic stops: q clamped, a clamped joint's outward speed lost.

    Returns (q, dq, hit): ``hit`` whether the arm (a bool) or each of B arms ((B,) bools)
    ended the step on a stop.
    """
    clamped = np.minimum(np.maximum(q_next, lower), upper)
    if q_next.ndim == 1:
        # Byte comparison: exact, and far cheaper than a numpy reduction on seven values.
        hit = clamped.tobytes() != q_next.tobytes()
        if not hit:
            return q_next, v_next, False
    else:
        hit = (clamped != q_next).any(axis=1)
        if not hit.any():
            return q_next, v_next, hit
    pushing_out = ((clamped > q_next) & (v_next < 0.0)) | ((clamped < q_next) & (v_next > 0.0))
    return clamped, np.where(pushing_out, 0.0, v_next), hit


class ArmPlant:
    """The right arm integrated at ``dt_s`` with RK4 (four ABA calls per step).

    Args:
        model: the plant's rigid-body model (true dynamics).
        dt_s: integration step, s (Baxter's motor loop: 1e-3).
        disturbance: D(t) of eq. (1).
        q0, dq0: initial state, rad and rad/s.
        t0_s: initial time, s.
    """

    def __init__(
        self,
        model: ArmModel,
        dt_s: float = 1e-3,
        disturbance: Disturbance = Disturbance(),
        q0: np.ndarray | None = None,
        dq0: np.ndarray | None = None,
        t0_s: float = 0.0,
    ) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise PlantSetupError(f"dt_s must be > 0, got {dt_s}")
        self.model = model
        self.dt_s = float(dt_s)
        self.disturbance = disturbance
        self._pin_model = model.pin_model
        self._payload_models: dict[float, object] = {0.0: model.pin_model}
        #: The point mass carried at the gripper frame now, kg (see :meth:`set_payload`).
        self.payload_mass_kg = 0.0
        self._stage_data = [model.new_data() for _ in range(4)]  # ABA returns views into these
        self._aba_stages = self._stages_on(self._pin_model)
        self._lower = model.position_lower
        self._upper = model.position_upper
        self.q = np.zeros(model.nv)
        self.dq = np.zeros(model.nv)
        self._t0_s = float(t0_s)
        #: Steps taken since the last reset; time is t0 + steps dt (no drift from summing dt).
        self.steps = 0
        #: Number of steps that ended on a position limit (hard stop engaged).
        self.limit_hits = 0
        self._on_stop = False
        self.reset(q0 if q0 is not None else np.zeros(model.nv),
                   dq0 if dq0 is not None else np.zeros(model.nv), t0_s)

    def reset(self, q0: np.ndarray, dq0: np.ndarray, t0_s: float = 0.0) -> None:
        q0 = np.asarray(q0, dtype=float)
        dq0 = np.asarray(dq0, dtype=float)
        if q0.shape != (self.model.nv,) or dq0.shape != (self.model.nv,):
            raise PlantSetupError(f"state must have {self.model.nv} joints")
        if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(dq0))):
            raise PlantSetupError("initial state must be finite")
        self.q = q0.copy()
        self.dq = dq0.copy()
        self._t0_s = float(t0_s)
        self.steps = 0
        self.limit_hits = 0
        self._on_stop = self._resting_on_stop(self.q)

    def restore(self, q: np.ndarray, dq: np.ndarray, steps: int, on_stop: bool) -> None:
        """Put the plant in a state it had: ``steps`` steps after t0, resting on a stop or not.

        For a loop that keeps the state of many arms itself and steps one here only while
        it rests on a stop; unlike :meth:`reset` it keeps the counters.
        """
        self.q, self.dq = np.array(q, dtype=float), np.array(dq, dtype=float)
        self.steps = int(steps)
        self._on_stop = bool(on_stop)

    @property
    def on_stop(self) -> bool:
        """A joint ended the last step on a stop (or rests on one): checked next step."""
        return self._on_stop

    def set_payload(self, mass_kg: float) -> None:
        """Carry ``mass_kg`` at the gripper frame from the next step on (0: nothing).

        Only the dynamics change (ABA on the model with the mass,
        :meth:`ArmModel.with_payload`); ``self.model``, which the robot's own gravity
        compensation and hold servo use, stays the arm without it, as the real robot's
        model knows nothing of what the gripper holds.
        """
        mass_kg = float(mass_kg)
        if mass_kg not in self._payload_models:
            self._payload_models[mass_kg] = self.model.with_payload(
                self.model.payload_mass_kg + mass_kg).pin_model
        self._pin_model = self._payload_models[mass_kg]
        self._aba_stages = self._stages_on(self._pin_model)
        self.payload_mass_kg = mass_kg

    @property
    def time_s(self) -> float:
        """Current plant time, s."""
        return self._t0_s + self.steps * self.dt_s

    def _stages_on(self, pin_model):
        """The four RK4 stages' ddq = ABA(q, dq, drive - F(dq)), each on its own workspace."""
        friction, aba = self.model.friction, pin.aba

        def stage_on(data):
            return lambda q, v, drive: aba(pin_model, data, q, v, drive - friction(v))

        return tuple(stage_on(data) for data in self._stage_data)

    def _stopped_acceleration(self, locked: np.ndarray):
        """f(q, dq, drive) with the ``locked`` joints held by their stops (ddq = 0 there).

        The stop supplies whatever reaction torque keeps those joints still, so the free
        joints obey M_ff ddq_f = (drive - F - C dq - G)_f.  Only used while a stop is engaged.
        """
        model, data, free = self._pin_model, self._stage_data[0], ~locked

        def acceleration(q, v, drive):
            mass = pin.crba(model, data, q)
            mass = np.triu(mass) + np.triu(mass, 1).T
            bias = pin.rnea(model, data, q, v, np.zeros_like(v))  # C dq + G
            result = np.zeros_like(v)
            rhs = (drive - self.model.friction(v) - bias)[free]
            result[free] = np.linalg.solve(mass[np.ix_(free, free)], rhs)
            return result

        return acceleration

    def step(self, torque: np.ndarray) -> np.ndarray:
        """Advance one step with ``torque`` held; returns the torque actually applied, Nm.

        :func:`rk4_step` on x = (q, dq) with f(x) = (dq, ABA(q, dq, sat(tau) - D(t) - F(dq))),
        then :func:`apply_stops`.  A joint resting on a stop and driven into it is held there
        for the step (inelastic stop).
        """
        applied = self.model.saturate(torque)
        dt = self.dt_s
        t = self.time_s
        disturbance = self.disturbance.at
        drives = (applied - disturbance(t), applied - disturbance(t + 0.5 * dt),
                  applied - disturbance(t + dt))
        q, v = self.q, self.dq
        stages = self._aba_stages
        a1 = stages[0](q, v, drives[0])
        held = False
        if self._on_stop:
            locked = ((q <= self._lower) & (a1 < 0.0)) | ((q >= self._upper) & (a1 > 0.0))
            if locked.any():
                stages, a1, held = (self._stopped_acceleration(locked),) * 4, None, True
        self._finish(*rk4_step(stages, q, v, dt, drives, a1), held=held)
        return applied

    def _finish(self, q_next: np.ndarray, v_next: np.ndarray, held: bool) -> None:
        """Apply the stops (clamp, outward speed lost) and commit the step.

        ``held``: a stop held a joint during this step; it is checked again next step.
        """
        q_next, v_next, hit = apply_stops(q_next, v_next, self._lower, self._upper)
        self._on_stop = hit or held
        if hit:
            self.limit_hits += 1
        self.q = q_next
        self.dq = v_next
        self.steps += 1

    def _resting_on_stop(self, q: np.ndarray) -> bool:
        return bool(np.any(q <= self._lower) or np.any(q >= self._upper))
