"""Theorem 1's gain conditions (23)-(24) with lambda_M of (25): do the gains satisfy them?

    rho k alpha^2 > 1 / (4 lambda_M^2)                                                  (23)
    theta >= (alpha + 4/T) / lambda_M + rho (alpha^2 + 4 alpha/T + 2/T^2)^2                (24)
    lambda_M = min_q lambda_min( (M^-1(q) M_hat(q) + M_hat(q) M^-1(q)) / 2 )              (25)

The law uses k + theta = S as one gain (Sec. 5), so the question is whether some split
S = k + theta and some rho > 0 satisfy both.  With A = (alpha + 4/T) / lambda_M and
b = alpha^2 + 4 alpha/T + 2/T^2, (23) asks rho > c / k with c = 1 / (4 lambda_M^2 alpha^2),
and (24) then asks S - k >= A + rho b^2 > A + c b^2 / k.  The right side k + A + c b^2 / k is
smallest at k* = b sqrt(c) = b / (2 lambda_M alpha), where it is

    S_min = A + 2 b sqrt(c) = (2 alpha + 8/T + 2 / (alpha T^2)) / lambda_M,

so the conditions hold for some split and rho if and only if S > S_min (strict: (23) is
strict), with k = k* and any rho in (c / k*, (S - k* - A) / b^2]; at S = S_min that interval
shrinks to rho* = c / k* = 1 / (2 lambda_M alpha b).  eta only has to be > 0.

lambda_M is estimated by sampling: the minimum over configurations drawn uniformly inside
the joint limits (the true minimum can only be lower), M from the plant (the mismatch),
M_hat the controller's estimate.  (23)-(24) are sufficient conditions, not necessary: gains
that fail them may still converge (the paper's own k + theta = 5 is below S_min = 5.36 with an
exact model, and its Sec. 6 runs converge).  Pure: numpy and the arm model.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ptc_controller.errors import GainCheckError
from ptc_controller.law import PrescribedTimeParams
from ptc_msgs_util.arm_model import ArmModel


def lambda_m_at(plant: ArmModel, estimate: ArmModel, q: np.ndarray) -> float:
    """lambda_min of sym(M^-1(q) M_hat(q)) at one configuration (the argument of (25))."""
    product = np.linalg.solve(plant.mass_matrix(q), estimate.mass_matrix(q))
    return float(np.linalg.eigvalsh(0.5 * (product + product.T)).min())


@dataclass(frozen=True)
class LambdaEstimate:
    """(25) by sampling: the smallest value seen and where."""

    lambda_m: float
    q_at_min: list[float]
    samples: int
    seed: int


def estimate_lambda_m(plant: ArmModel, estimate: ArmModel, samples: int = 2000,
                      seed: int = 0) -> LambdaEstimate:
    """lambda_M of (25) over ``samples`` configurations uniform inside the joint limits."""
    if samples < 1:
        raise GainCheckError(f"samples must be >= 1, got {samples}")
    rng = np.random.default_rng(seed)
    lowest, at = math.inf, None
    for q in rng.uniform(estimate.position_lower, estimate.position_upper,
                         (samples, estimate.nv)):
        value = lambda_m_at(plant, estimate, q)
        if value < lowest:
            lowest, at = value, q
    return LambdaEstimate(lowest, [float(x) for x in at], samples, seed)


@dataclass(frozen=True)
class GainCheck:
    """Whether (23)-(24) can hold for the law's S = k + theta, alpha and T.

    Attributes:
        lambda_m: lambda_M used (> 0 needed: sym(M^-1 M_hat) positive definite everywhere).
        conditions_hold: some split of S and some rho > 0 satisfy (23) and (24).
        min_k_plus_theta: S_min, the infimum of the S for which they can.
        k, theta: the split used (k = k*, which attains S_min; theta = S - k).
        rho: rho* = c / k*, the rho at S_min; with S > S_min any rho in ``rho_range`` works.
        rho_range: (lowest exclusive, highest inclusive) rho for this S with k = k*; None
            when the conditions cannot hold.
        margin_23: rho k alpha^2 - 1/(4 lambda_M^2) at rho = the middle of ``rho_range``
            (or rho*), > 0 needed.
        margin_24: theta - the right side of (24) there, >= 0 needed.
    """

    lambda_m: float
    conditions_hold: bool
    min_k_plus_theta: float
    k: float
    theta: float
    rho: float
    rho_range: tuple[float, float] | None
    margin_23: float
    margin_24: float

    def to_dict(self) -> dict:
        return asdict(self)


def check_gains(params: PrescribedTimeParams, lambda_m: float) -> GainCheck:
    """(23)-(24) for ``params`` (T, k + theta, alpha) and a lambda_M (see module docstring).

    lambda_M <= 0 (the symmetric part of M^-1 M_hat is not positive definite somewhere: the
    mismatch is too large for the proof's step (28)) gives a check that cannot hold, with
    an infinite bound and NaN for the rest.
    """
    if not math.isfinite(lambda_m):
        raise GainCheckError(f"lambda_M must be finite, got {lambda_m}")
    if lambda_m <= 0.0:
        nan = math.nan
        return GainCheck(lambda_m, False, math.inf, nan, nan, nan, None, nan, nan)
    alpha, terminal = params.alpha, params.terminal_time_s
    total = params.k_plus_theta
    a = (alpha + 4.0 / terminal) / lambda_m
    b = alpha * alpha + 4.0 * alpha / terminal + 2.0 / (terminal * terminal)
    c = 1.0 / (4.0 * lambda_m * lambda_m * alpha * alpha)
    k = b * math.sqrt(c)
    rho_star = c / k
    minimum = a + 2.0 * b * math.sqrt(c)
    theta = total - k
    holds = total > minimum
    rho_range = (rho_star, (theta - a) / (b * b)) if holds else None
    rho = 0.5 * (rho_range[0] + rho_range[1]) if rho_range else rho_star
    margin_23 = rho * k * alpha * alpha - 1.0 / (4.0 * lambda_m * lambda_m)
    margin_24 = theta - (a + rho * b * b)
    return GainCheck(lambda_m, holds, minimum, k, theta, rho_star, rho_range, margin_23,
                     margin_24)
