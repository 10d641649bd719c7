r"""The clipped prescribed-time tracking law of the paper, eqs. (9)-(22) and (46).

Errors (8):  eps = q - q_r,  deps = dq - dq_r.
Scaling (9), (13), (46):  mu1(t) = T / (T - min(t, zeta T)),  mu = mu1^2.
Scaled state (11), (12), (14):
    w = mu eps,   z = dw/dt + alpha w = mu [ (alpha + 2 mu1 / T) eps + deps ].
Nonlinear damping (22):  psi(dq) = |dq|^2 + |dq| + 1.

Derived law.  By (17), dz/dt = mu [ dde - (...) w + (...) z ] with dde = M^-1(tau - C dq - G -
F - D) - ddq_r (18).  The Lyapunov derivative (27) holds, with its (M^-1 M_hat - I) ddq_r
term, only for

    tau = M_hat(q) [ ddq_r - (k + theta + eta psi^2) z ] + G_hat(q) + F_hat(dq),        (21*)

i.e. in error coordinates

    tau = -mu1^2 (k + theta + eta psi^2) M_hat [ (alpha + 2 mu1 / T) eps + deps ]
          + M_hat ddq_r + G_hat + F_hat.                                                 (42*)

The printed (21) has the feed-forward with the wrong sign (-M_hat ddq_r) and the printed
(42) scales it by mu1^2; both break exact tracking (see test_law.py).  The law leaves
C(q, dq) dq uncompensated on purpose: Assumption 1, (3), bounds it and the robustness
absorbs it.  With gain clipping (46) mu1 stops growing at t = zeta T and the law becomes a
PD with constant gains; the error settles to a neighbourhood of zero, not to zero.

Units: s, rad, rad/s, rad/s^2, Nm.  No ROS, no clock: time is an argument.
"""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ptc_controller.errors import LawParameterError, PrescribedTimeExpired, TaskTimeError
from ptc_msgs_util.arm_model import ArmModel, parallel_rows


class GainSchedule(enum.Enum):
    """How mu1(t) evolves (and, for the baselines, what else the law does)."""

    CLIPPED = "clipped"  #: eq. (46), the paper's practical law (default)
    UNCLIPPED = "unclipped"  #: eq. (9); grows without bound, refused at t >= T
    FIXED = "fixed"  #: mu1 = 1 for all t: a fixed-gain PD baseline, not the paper's law
    #: mu1 = 1 / (1 - zeta) from t = 0: the clipped law's gains past zeta T throughout, a
    #: fixed-gain PD with the same model, gravity and feed-forward (a baseline)
    HELD = "held"
    #: computed torque with the same model and the held gains: tau = M_hat (ddq_r - K z) +
    #: C_hat dq + G_hat + F_hat, no nonlinear damping (eta = 0) (a baseline)
    COMPUTED_TORQUE = "computed_torque"


#: The schedules whose mu1 is the clipped law's ceiling from t = 0.
HELD_GAIN_SCHEDULES = (GainSchedule.HELD, GainSchedule.COMPUTED_TORQUE)


class LawGains(NamedTuple):
    """The gains :func:`scaled_terms` reads, as the law applies them.

    eta is 0 for computed torque; floats for one state (B states: :class:`GainColumns`).
    """

    terminal_time_s: float
    k_plus_theta: float
    eta: float
    alpha: float


@dataclass(frozen=True)
class PrescribedTimeParams:
    """Parameters of the law, Sec. 3 and (46); defaults are the paper's Sec. 6.

    Attributes:
        terminal_time_s: T > 0, the prescribed settling time, s.
        k_plus_theta: k + theta > 0, the scaled PD gain (treated as one parameter, Sec. 5).
        eta: eta > 0, gain of the nonlinear damping term psi^2.
        alpha: alpha > 0, ratio of proportional to derivative action in z = dw/dt + alpha w.
        zeta: 0 < zeta < 1, the clipping point: mu1 <= 1 / (1 - zeta) (46).
        schedule: clipped (46), unclipped (9), or a baseline: fixed (mu1 = 1), held
            (mu1 = 1 / (1 - zeta) throughout), computed_torque (held gains, C_hat dq, eta 0).
    """

    terminal_time_s: float = 6.0
    k_plus_theta: float = 5.0
    eta: float = 0.005
    alpha: float = 2.0
    zeta: float = 0.4
    schedule: GainSchedule = GainSchedule.CLIPPED

    def __post_init__(self) -> None:
        for name in ("terminal_time_s", "k_plus_theta", "eta", "alpha", "zeta"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not math.isfinite(value):
                raise LawParameterError(f"{name} must be a finite number, got {value!r}")
        for name in ("terminal_time_s", "k_plus_theta", "eta", "alpha"):
            if getattr(self, name) <= 0.0:
                raise LawParameterError(f"{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 < self.zeta < 1.0:
            raise LawParameterError(f"zeta must be in (0, 1), got {self.zeta}")
        if not isinstance(self.schedule, GainSchedule):
            raise LawParameterError(f"schedule must be a GainSchedule, got {self.schedule!r}")

    @property
    def mu1_max(self) -> float:
        """Upper bound of the clipped gain, 1 / (1 - zeta) (45)."""
        return 1.0 / (1.0 - self.zeta)

    @property
    def clip_time_s(self) -> float:
        """Zeta T: the time at which the clipped gain stops growing."""
        return self.zeta * self.terminal_time_s

    @property
    def compensates_coriolis(self) -> bool:
        """Whether the law adds C_hat(q, dq) dq (computed torque only; (21*) leaves it)."""
        return self.schedule is GainSchedule.COMPUTED_TORQUE

    def law_gains(self) -> LawGains:
        """The gains as applied: eta is 0 for computed torque (no nonlinear damping)."""
        return LawGains(self.terminal_time_s, self.k_plus_theta,
                        0.0 if self.compensates_coriolis else self.eta, self.alpha)


def scaling_gain_mu1(t_s: float, params: PrescribedTimeParams) -> float:
    """mu1(t): eq. (9), clipped by (46), or 1 for the fixed-gain baseline.

    Raises:
        TaskTimeError: t < 0 (the task has not started) or not finite.
        PrescribedTimeExpired: unclipped schedule at t >= T.
    """
    if not t_s >= 0.0 or not math.isfinite(t_s):
        raise TaskTimeError(f"task time must be finite and >= 0, got {t_s}")
    period = params.terminal_time_s
    if params.schedule is GainSchedule.CLIPPED:
        return period / (period - min(t_s, params.zeta * period))
    if params.schedule is GainSchedule.FIXED:
        return 1.0
    if params.schedule in HELD_GAIN_SCHEDULES:
        return params.mu1_max
    if t_s >= period:
        raise PrescribedTimeExpired(
            f"the unclipped law is undefined at t = {t_s} s >= T = {period} s; use gain clipping"
        )
    return period / (period - t_s)


class GainColumns(NamedTuple):
    """The gains of several runs' laws as (B, 1) columns (broadcast over (B, 7) states).

    Has the attributes :func:`scaled_terms` reads, as :class:`LawGains` does, and
    ``coriolis``: 1.0 where the law compensates C_hat dq (computed torque), else 0.0.
    """

    terminal_time_s: np.ndarray
    k_plus_theta: np.ndarray
    eta: np.ndarray
    alpha: np.ndarray
    coriolis: np.ndarray

    @classmethod
    def of(cls, params: list[PrescribedTimeParams]) -> GainColumns:
        applied = [p.law_gains() for p in params]
        columns = [np.array([getattr(g, name) for g in applied], dtype=float)[:, None]
                   for name in LawGains._fields]
        coriolis = np.array([float(p.compensates_coriolis) for p in params])[:, None]
        return cls(*columns, coriolis)


def scaled_terms(mu1, gains, error, velocity_error, speed, ddq_r):
    """The law's w (11), z (14), psi (22) and commanded acceleration of (21*), elementwise.

    One state (floats, 7-vectors; ``gains`` a :class:`PrescribedTimeParams`) or B states
    ((B, 1) ``mu1`` and ``speed``, (B, 7) errors; ``gains`` a :class:`GainColumns`): the same
    arithmetic.  ``error`` = eps = q - q_r (8), ``velocity_error`` = dq - dq_r, ``speed`` = |dq|.

    Returns:
        w = mu1^2 eps, z = mu1^2 [(alpha + 2 mu1 / T) eps + deps], psi = |dq|^2 + |dq| + 1,
        and ddq_r - (k + theta + eta psi^2) z.
    """
    mu = mu1 * mu1  # (13)
    w = mu * error  # (11)
    z = mu * ((gains.alpha + 2.0 * mu1 / gains.terminal_time_s) * error + velocity_error)  # (14)
    psi = speed * speed + speed + 1.0  # (22)
    gain = gains.k_plus_theta + gains.eta * psi * psi
    return w, z, psi, ddq_r - gain * z


class LawOutput(NamedTuple):
    """Torque and diagnostics of one evaluation.

    Attributes:
        torque: tau of (21*), Nm, before any saturation.
        mu1: the scaling gain used.
        w: scaled position error mu eps (11), rad.
        z: scaled error dw/dt + alpha w (12), rad/s.
        psi: nonlinear damping weight (22).
    """

    torque: np.ndarray
    mu1: float
    w: np.ndarray
    z: np.ndarray
    psi: float


class PrescribedTimeLaw:
    """tau(t, q, dq, q_r, dq_r, ddq_r) of (21*), with M_hat, G_hat, F_hat from ``estimate``.

    Args:
        params: validated law parameters.
        estimate: the controller's model of the arm (may differ from the plant).
    """

    def __init__(self, params: PrescribedTimeParams, estimate: ArmModel) -> None:
        self.params = params
        self.estimate = estimate
        self._model = estimate.pin_model
        self._data = estimate.new_data()
        self._zero_velocity = np.zeros(estimate.nv)
        self._gains = params.law_gains()
        self._coriolis = params.compensates_coriolis

    def compute(
        self,
        t_s: float,
        q: np.ndarray,
        dq: np.ndarray,
        q_r: np.ndarray,
        dq_r: np.ndarray,
        ddq_r: np.ndarray,
    ) -> LawOutput:
        """One evaluation of (21*) at task time ``t_s`` (seconds since the task started)."""
        mu1 = scaling_gain_mu1(t_s, self.params)
        w, z, psi, commanded_acceleration = scaled_terms(
            mu1, self._gains, q - q_r, dq - dq_r, math.sqrt(float(dq @ dq)),
            ddq_r)  # (8), (11)-(14), (22)
        # RNEA with zero velocity: M_hat(q) a + G_hat(q) in one pass; F_hat added after.
        # Computed torque: with dq, M_hat a + C_hat dq + G_hat.
        velocity = dq if self._coriolis else self._zero_velocity
        torque = pin.rnea(self._model, self._data, q, velocity, commanded_acceleration)
        torque = torque + self.estimate.friction(dq)
        return LawOutput(torque, mu1, w, z, psi)


class BatchLawOutput(NamedTuple):
    """:class:`LawOutput` of B states: torque, w, z (B, 7); mu1, psi (B, 1)."""

    torque: np.ndarray
    mu1: np.ndarray
    w: np.ndarray
    z: np.ndarray
    psi: np.ndarray


def evaluate_batch(gains: GainColumns, mu1: np.ndarray, estimate: ArmModel,
                   estimate_pool: pin.ModelPool, threads: int, q: np.ndarray, dq: np.ndarray,
                   q_r: np.ndarray, dq_r: np.ndarray, ddq_r: np.ndarray) -> BatchLawOutput:
    """:meth:`PrescribedTimeLaw.compute` for B states at once, mu1 known ((B, 1)).

    The same (8)-(22) (:func:`scaled_terms`), then (21*) for all rows in one
    ``rneaInParallel`` on ``estimate_pool`` (bit-equal to ``pin.rnea`` row by row).
    """
    speed = np.sqrt(np.vecdot(dq, dq))[:, None]  # |dq|, as dq @ dq to the last bit
    w, z, psi, commanded_acceleration = scaled_terms(mu1, gains, q - q_r, dq - dq_r, speed,
                                                     ddq_r)
    velocity = np.asfortranarray((dq * gains.coriolis).T)  # zero but for computed torque
    torque = parallel_rows(pin.rneaInParallel(threads, estimate_pool, q.T, velocity,
                                              commanded_acceleration.T))
    return BatchLawOutput(torque + estimate.friction(dq), mu1, w, z, psi)
