"""How far zeta can go at a control rate: the clipped law as a sampled-data PD (pure).

Past zeta T the gain is clipped at mu1 = 1 / (1 - zeta) (46) and the law (42*) is a PD with
constant gains.  With the estimate's inertia cancelling the arm's (the exact model: the
modes decouple, Coriolis and the disturbance left out), every joint's error obeys

    dde = -s (Kd de + Kp e),   Kd = g mu1^2,   Kp = g mu1^2 (alpha + 2 mu1 / T),

with g = k + theta + eta psi^2 (psi = 1 at rest) and s an eigenvalue of M^-1(q) M_hat(q)
(1 for an exact model; a mismatch spreads it).  Sampled every h seconds, the command held
over a period (zero-order hold) and applied ``delay_ticks`` periods after its state was
sampled (1 on the real loop), each mode is

    x_{k+1} = A x_k + B u_{k - d},   A = [[1, h], [0, 1]],  B = [h^2 / 2, h],
    u_k = -s (Kp e_k + Kd de_k),

stable iff the spectral radius of its augmented matrix (state plus the d commands in
flight) is below 1.  :func:`zeta_limit` bisects for the largest zeta that keeps every mode
stable (the gains, and the loop's phase loss, grow with zeta).  Pure: numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ptc_controller.errors import SampledDataError
from ptc_controller.law import PrescribedTimeParams


def clipped_gains(params: PrescribedTimeParams, zeta: float, psi: float = 1.0
                  ) -> tuple[float, float]:
    """(Kp, Kd) of the PD the law becomes past zeta T, 1/s^2 and 1/s."""
    mu1 = 1.0 / (1.0 - zeta)
    gain = params.k_plus_theta + params.eta * psi * psi
    kd = gain * mu1 * mu1
    return kd * (params.alpha + 2.0 * mu1 / params.terminal_time_s), kd


def spectral_radius(kp: float, kd: float, period_s: float, delay_ticks: int,
                    scale: float = 1.0) -> float:
    """Spectral radius of one mode's sampled loop (see the module docstring)."""
    h = period_s
    d = delay_ticks
    size = 2 + d
    matrix = np.zeros((size, size))
    matrix[0, :2] = (1.0, h)
    matrix[1, :2] = (0.0, 1.0)
    feedback = -scale * np.array([kp, kd])
    if d == 0:
        matrix[0, :2] += 0.5 * h * h * feedback
        matrix[1, :2] += h * feedback
    else:
        matrix[0, 2 + d - 1] = 0.5 * h * h  # the oldest command in flight acts now
        matrix[1, 2 + d - 1] = h
        matrix[2, :2] = feedback  # the newest command, from this state
        for slot in range(3, size):  # commands age by one period
            matrix[slot, slot - 1] = 1.0
    return float(np.abs(np.linalg.eigvals(matrix)).max())


def stable(params: PrescribedTimeParams, zeta: float, period_s: float, delay_ticks: int,
           scales: Sequence[float] = (1.0,)) -> bool:
    kp, kd = clipped_gains(params, zeta)
    return all(spectral_radius(kp, kd, period_s, delay_ticks, s) < 1.0 for s in scales)


def zeta_limit(params: PrescribedTimeParams, period_s: float, delay_ticks: int = 1,
               scales: Sequence[float] = (1.0,), tolerance: float = 1e-6) -> float:
    """The largest zeta in (0, 1) whose clipped PD is stable at this period and delay.

    Returns 1.0 if every zeta up to 1 - 1e-9 is stable, 0.0 if none is.
    """
    if not (math.isfinite(period_s) and period_s > 0.0):
        raise SampledDataError(f"the control period must be > 0 s, got {period_s}")
    if isinstance(delay_ticks, bool) or not isinstance(delay_ticks, int) or delay_ticks < 0:
        raise SampledDataError(f"delay_ticks must be an integer >= 0, got {delay_ticks}")
    low, high = 1e-9, 1.0 - 1e-9
    if stable(params, high, period_s, delay_ticks, scales):
        return 1.0
    if not stable(params, low, period_s, delay_ticks, scales):
        return 0.0
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if stable(params, middle, period_s, delay_ticks, scales):
            low = middle
        else:
            high = middle
    return low
