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
    """D(t) = a sin(w t) + b on every joint, Nm (paper Sec. 6: a = 0.1, w = 5, b = 0 or 0.05)."""

    amplitude_nm: float = 0.1
    frequency_rad_s: float = 5.0
    bias_nm: float = 0.0

    def __post_init__(self) -> None:
        for name in ("amplitude_nm", "frequency_rad_s", "bias_nm"):
            if not math.isfinite(getattr(self, name)):
                raise PlantSetupError(f"{name} must be finite, got {getattr(self, name)}")

    def at(self, t_s: float) -> float:
        """D_i(t), the same on every joint, Nm."""
        return self.amplitude_nm * math.sin(self.frequency_rad_s * t_s) + self.bias_nm


NO_DISTURBANCE = Disturbance(0.0, 0.0, 0.0)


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

        For a batched loop that steps a run here only while it rests on a stop
        (:mod:`ptc_bringup.sweep.batch`); unlike :meth:`reset` it keeps the counters.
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
        self.payload_mass_kg = mass_kg

    @property
    def time_s(self) -> float:
        """Current plant time, s."""
        return self._t0_s + self.steps * self.dt_s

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

        RK4 on x = (q, dq) with f(x) = (dq, ABA(q, dq, sat(tau) - D(t) - F(dq))); written out
        by hand because numpy's per-call overhead, not arithmetic, is the cost here.  A joint
        resting on a stop and driven into it is held there for the step (inelastic stop).
        """
        applied = self.model.saturate(torque)
        dt = self.dt_s
        half = 0.5 * dt
        t = self.time_s
        disturbance = self.disturbance.at
        drive_start = applied - disturbance(t)
        drive_mid = applied - disturbance(t + half)
        drive_end = applied - disturbance(t + dt)
        friction = self.model.friction
        model = self._pin_model
        data1, data2, data3, data4 = self._stage_data
        aba = pin.aba
        q, v = self.q, self.dq
        a1 = aba(model, data1, q, v, drive_start - friction(v))
        if self._on_stop:
            locked = ((q <= self._lower) & (a1 < 0.0)) | ((q >= self._upper) & (a1 > 0.0))
            if locked.any():
                return self._step_with(self._stopped_acceleration(locked), applied,
                                       (drive_start, drive_mid, drive_end))
        v2 = v + half * a1
        a2 = aba(model, data2, q + half * v, v2, drive_mid - friction(v2))
        v3 = v + half * a2
        a3 = aba(model, data3, q + half * v2, v3, drive_mid - friction(v3))
        v4 = v + dt * a3
        a4 = aba(model, data4, q + dt * v3, v4, drive_end - friction(v4))
        sixth = dt / 6.0
        self._finish(q + sixth * (v + 2.0 * (v2 + v3) + v4),
                     v + sixth * (a1 + 2.0 * (a2 + a3) + a4), held=False)
        return applied

    def _step_with(self, acceleration, applied, drives) -> np.ndarray:
        """The same RK4 step with another acceleration function (a stop engaged)."""
        dt, half = self.dt_s, 0.5 * self.dt_s
        drive_start, drive_mid, drive_end = drives
        q, v = self.q, self.dq
        a1 = acceleration(q, v, drive_start)
        v2 = v + half * a1
        a2 = acceleration(q + half * v, v2, drive_mid)
        v3 = v + half * a2
        a3 = acceleration(q + half * v2, v3, drive_mid)
        v4 = v + dt * a3
        a4 = acceleration(q + dt * v3, v4, drive_end)
        sixth = dt / 6.0
        self._finish(q + sixth * (v + 2.0 * (v2 + v3) + v4),
                     v + sixth * (a1 + 2.0 * (a2 + a3) + a4), held=True)
        return applied

    def _finish(self, q_next: np.ndarray, v_next: np.ndarray, held: bool) -> None:
        """Apply the stops (clamp, outward speed lost) and commit the step.

        ``held``: a stop held a joint during this step; it is checked again next step.
        """
        clamped = np.minimum(np.maximum(q_next, self._lower), self._upper)
        # Byte comparison: exact, and far cheaper than a numpy reduction on seven values.
        hit = clamped.tobytes() != q_next.tobytes()
        self._on_stop = hit or held
        if hit:
            self.limit_hits += 1
            pushing_out = ((clamped > q_next) & (v_next < 0.0)) | (
                (clamped < q_next) & (v_next > 0.0))
            v_next = np.where(pushing_out, 0.0, v_next)
            q_next = clamped
        self.q = q_next
        self.dq = v_next
        self.steps += 1

    def _resting_on_stop(self, q: np.ndarray) -> bool:
        return bool(np.any(q <= self._lower) or np.any(q >= self._upper))
