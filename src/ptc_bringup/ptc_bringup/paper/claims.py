"""The paper's claims and the suite's findings, judged: verdict rules over measured numbers.

Every function here is pure: it takes the numbers a run measured (and its thresholds, as
keyword arguments with the defaults below) and returns a :class:`Verdict`, the verdict and
one sentence saying why, computed from those numbers.  Nothing is written in: a doctored
threshold flips the verdict (``test/bringup/test_paper.py``).

Thresholds that depend on the prescribed time scale with it: the paper's "after 2.5 s" is
``2.5 / 6 T`` (its T = 6 s), and every convergence figure is taken at the run's own T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
CAVEAT = "holds with caveat"
VERDICTS = (REPRODUCED, NOT_REPRODUCED, CAVEAT)

#: The paper's Sec. 6: its T, and the time from which it reports "< 0.2 deg".
PAPER_TERMINAL_TIME_S = 6.0
PAPER_RESIDUAL_FROM_S = 2.5
PAPER_RESIDUAL_DEG = 0.2
#: The second disturbance case's bias, Nm (the paper's Fig. 7).
PAPER_BIAS_NM = 0.05

#: Convergence by T: |e(T)| / |e(0)| at most this is "to a small neighbourhood of zero".
CONVERGED_RATIO = 0.05
#: ... at most this is still convergence, to a neighbourhood that is not small.
BOUNDED_RATIO = 0.2
#: Disturbance with nonzero mean "not negatively affected": its residual after zeta T at
#: most this many times the zero-mean case's.
SAME_RESIDUAL_FACTOR = 1.5
#: Smooth torques: the largest step between two ticks, as a share of the joint's limit.
SMOOTH_STEP_SHARE = 0.01
ROUGH_STEP_SHARE = 0.05
#: Bounded torques: share of commands at the limit (0: never saturated).
SATURATED_SHARE_CAVEAT = 0.01
#: The residual claim with a caveat: within this factor of the paper's 0.2 deg.
RESIDUAL_CAVEAT_FACTOR = 2.0
#: A zeta "sufficiently close to 1" (Sec. 5) needs a stable zeta at least this large.
ZETA_NEAR_ONE = 0.99
#: An unknown payload carried well: the error while carrying at most this many times the
#: run's residual after zeta T without it.
PAYLOAD_RESIDUAL_FACTOR = 2.0
#: ROS lock-step against the offline loop, deg (measured < 0.001; the suite's tolerance).
LOCKSTEP_AGREES_DEG = 0.01
LOCKSTEP_CLOSE_DEG = 0.1


@dataclass(frozen=True)
class Verdict:
    """A verdict in :data:`VERDICTS` and the one sentence why."""

    verdict: str
    why: str


def residual_start_s(terminal_time_s: float) -> float:
    """The paper's "after 2.5 s" for a run of prescribed time T (2.5 s at its T = 6 s)."""
    return PAPER_RESIDUAL_FROM_S * terminal_time_s / PAPER_TERMINAL_TIME_S


def _pct(ratio: float) -> str:
    return f"{100 * ratio:.1f} %"


def convergence(ratios_at_t: dict[str, float], converged: float = CONVERGED_RATIO,
                bounded: float = BOUNDED_RATIO) -> Verdict:
    """Convergence by T: |e(T)| / |e(0)| of every case (name -> ratio)."""
    worst_case = max(ratios_at_t, key=ratios_at_t.get)
    worst = ratios_at_t[worst_case]
    if not math.isfinite(worst):
        return Verdict(NOT_REPRODUCED, f"no error at T was measured for {worst_case}")
    if worst <= converged:
        return Verdict(REPRODUCED, f"|e(T)| is at most {_pct(worst)} of |e(0)| in every case "
                                   f"(rule: <= {_pct(converged)})")
    if worst <= bounded:
        return Verdict(CAVEAT, f"|e(T)| falls to {_pct(worst)} of |e(0)| ({worst_case}): "
                               f"convergence, to a neighbourhood above the {_pct(converged)} "
                               "the rule calls small")
    return Verdict(NOT_REPRODUCED, f"|e(T)| is still {_pct(worst)} of |e(0)| ({worst_case}), "
                                   f"above {_pct(bounded)}")


def disturbance_rejection(ratio_zero_mean: float, ratio_biased: float,
                          residual_zero_mean_deg: float, residual_biased_deg: float,
                          converged: float = CONVERGED_RATIO,
                          same_factor: float = SAME_RESIDUAL_FACTOR) -> Verdict:
    """Both disturbances rejected, the biased one "not negatively affecting" convergence.

    Ratios: |e(T)| / |e(0)|; residuals: the largest joint's max |e| after zeta T, deg.
    """
    if max(ratio_zero_mean, ratio_biased) > converged:
        return Verdict(NOT_REPRODUCED, f"|e(T)| / |e(0)| is {_pct(ratio_zero_mean)} and "
                                       f"{_pct(ratio_biased)}: not both <= {_pct(converged)}")
    factor = residual_biased_deg / residual_zero_mean_deg if residual_zero_mean_deg > 0 \
        else math.inf
    if factor <= same_factor:
        return Verdict(REPRODUCED, f"both converge and the bias leaves {factor:.2f}x the "
                                   f"zero-mean residual (rule: <= {same_factor:g}x)")
    return Verdict(CAVEAT, f"both converge by T, but the bias leaves {factor:.2f}x the "
                           f"zero-mean residual ({residual_biased_deg:.2f} against "
                           f"{residual_zero_mean_deg:.2f} deg; rule: <= {same_factor:g}x): "
                           "past zeta T the clipped law is a PD with no integral action, "
                           "and a constant torque deflects Baxter's light wrist by M^-1 b / Kp")


def torques(peak_share: float, saturated_share: float, step_share: float,
            smooth: float = SMOOTH_STEP_SHARE, rough: float = ROUGH_STEP_SHARE,
            saturated_caveat: float = SATURATED_SHARE_CAVEAT) -> Verdict:
    """Bounded (within the limits) and smooth (no chattering) torques.

    Shares of the joint's limit, worst joint and case: ``peak_share`` the peak |tau|,
    ``saturated_share`` the commands at the limit, ``step_share`` the largest tick-to-tick
    step.
    """
    figures = (f"peak {_pct(peak_share)} of the limit, {_pct(saturated_share)} of commands "
               f"saturated, largest step {100 * step_share:.2f} % of the limit a tick")
    if saturated_share == 0.0 and step_share <= smooth:
        return Verdict(REPRODUCED, f"{figures} (rule: never saturated, steps <= "
                                   f"{_pct(smooth)})")
    if saturated_share <= saturated_caveat and step_share <= rough:
        return Verdict(CAVEAT, f"{figures}: within the rule's caveat band (<= "
                               f"{_pct(saturated_caveat)} saturated, steps <= {_pct(rough)})")
    return Verdict(NOT_REPRODUCED, f"{figures}: beyond {_pct(saturated_caveat)} saturated or "
                                   f"steps of {_pct(rough)}")


def residual(worst_deg: float, worst_joint: str, disturbance_free_deg: float,
             band_deg: float = PAPER_RESIDUAL_DEG,
             caveat_factor: float = RESIDUAL_CAVEAT_FACTOR) -> Verdict:
    """The paper's "less than 0.2 deg" from 2.5 s on.

    ``worst_deg``: the largest joint's max |e| from the (T-scaled) 2.5 s on, in the paper's
    case; ``disturbance_free_deg``: the same with D = 0 (what the uncompensated Coriolis
    and centripetal torques leave alone).
    """
    if worst_deg <= band_deg:
        return Verdict(REPRODUCED, f"every joint stays within {worst_deg:.3f} deg "
                                   f"(rule: <= {band_deg:g} deg)")
    cause = (f"with D = 0 it is {disturbance_free_deg:.2f} deg (the Coriolis and centripetal "
             "torques the law leaves to its robustness), the rest is the disturbance on "
             "Baxter's light wrist (smallest eigenvalue of M ~ 0.0035 kg m^2)")
    if worst_deg <= caveat_factor * band_deg:
        return Verdict(CAVEAT, f"{worst_joint} reaches {worst_deg:.2f} deg, within "
                               f"{caveat_factor:g}x the {band_deg:g} deg; {cause}")
    return Verdict(NOT_REPRODUCED, f"{worst_joint} reaches {worst_deg:.2f} deg, above "
                                   f"{caveat_factor:g}x {band_deg:g} deg; {cause}")


def theorem_gains(conditions_hold: bool, k_plus_theta: float, min_k_plus_theta: float,
                  ratio_at_t: float, converged: float = CONVERGED_RATIO) -> Verdict:
    """The gains against Theorem 1's (23)-(24) (sufficient, not necessary)."""
    if conditions_hold:
        return Verdict(REPRODUCED, f"k + theta = {k_plus_theta:g} > the bound "
                                   f"{min_k_plus_theta:.3f}: (23)-(24) hold")
    if ratio_at_t <= converged:
        return Verdict(CAVEAT, f"k + theta = {k_plus_theta:g} is below the bound "
                               f"{min_k_plus_theta:.3f}, so Theorem 1 does not cover these "
                               f"gains, yet the run converges (|e(T)| {_pct(ratio_at_t)} of "
                               "|e(0)|): the conditions are sufficient, not necessary")
    return Verdict(NOT_REPRODUCED, f"k + theta = {k_plus_theta:g} is below the bound "
                                   f"{min_k_plus_theta:.3f} and the run does not converge")


def model_error(mass_scale: float, ratio_at_t: float, residual_deg: float,
                exact_residual_deg: float, saturated_share: float,
                converged: float = CONVERGED_RATIO, bounded: float = BOUNDED_RATIO) -> Verdict:
    """Robustness to a mass-scale mismatch (Assumption 1, Theorem 1's FT-ISS)."""
    figures = (f"links x{mass_scale:g}: |e(T)| {_pct(ratio_at_t)} of |e(0)|, residual after "
               f"T {residual_deg:.2f} deg (exact model {exact_residual_deg:.2f})")
    if ratio_at_t <= converged and saturated_share == 0.0:
        return Verdict(REPRODUCED, f"{figures} (rule: |e(T)| <= {_pct(converged)})")
    if ratio_at_t <= bounded:
        return Verdict(CAVEAT, f"{figures}: it converges, to a neighbourhood that grows with "
                               "the mismatch (ISS-like, as Assumption 1 allows); the gains "
                               "are scaled by the estimated inertia, so the light wrist's "
                               "stiffness leaves its unmodelled gravity")
    return Verdict(NOT_REPRODUCED, f"{figures}: above {_pct(bounded)}")


def sampled_zeta(zeta: float, limits: dict[float, float], loop_rate_hz: float,
                 near_one: float = ZETA_NEAR_ONE) -> Verdict:
    """The clipped gain at real control rates (rate Hz -> largest stable zeta)."""
    loop_limit = limits.get(loop_rate_hz, min(limits.values()))
    shown = ", ".join(f"{rate:g} Hz < {limit:.4f}" for rate, limit in sorted(limits.items()))
    if zeta >= loop_limit:
        return Verdict(NOT_REPRODUCED, f"zeta = {zeta:g} is past the stable limit at the "
                                       f"loop's {loop_rate_hz:g} Hz ({shown})")
    unstable = [rate for rate, limit in limits.items() if zeta >= limit]
    ceiling = max(limits.values())
    if unstable:
        return Verdict(CAVEAT, f"zeta = {zeta:g} is stable at {loop_rate_hz:g} Hz but not at "
                               f"{', '.join(f'{r:g}' for r in sorted(unstable))} Hz ({shown})")
    if ceiling < near_one:
        return Verdict(CAVEAT, f"zeta = {zeta:g} is stable at every rate ({shown}), but no "
                               f"zeta above {ceiling:.4f} is: the paper's 'zeta sufficiently "
                               f"close to 1' is not available at these rates (rule: a stable "
                               f"zeta >= {near_one:g})")
    return Verdict(REPRODUCED, f"zeta = {zeta:g} is stable at every rate and zeta up to "
                               f"{ceiling:.4f} is ({shown})")


def payload(mass_kg: float, carrying_deg: float, no_payload_deg: float,
            saturated_share: float, offset_deg: float,
            factor: float = PAYLOAD_RESIDUAL_FACTOR) -> Verdict:
    """An unknown payload carried by the law's robustness alone.

    ``carrying_deg``: the largest joint's max |e| while the gripper holds it; compared with
    the run's residual after zeta T without a payload and with the initial offset.
    """
    figures = (f"{mass_kg:g} kg unknown: {carrying_deg:.2f} deg while carrying, "
               f"{no_payload_deg:.2f} deg without it")
    if saturated_share == 0.0 and carrying_deg <= factor * no_payload_deg:
        return Verdict(REPRODUCED, f"{figures} (rule: <= {factor:g}x, never saturated)")
    if saturated_share == 0.0 and carrying_deg < offset_deg:
        return Verdict(CAVEAT, f"{figures}: above {factor:g}x, but bounded below the "
                               f"{offset_deg:g} deg initial error and never saturated; past "
                               "zeta T the gains no longer grow, so nothing shrinks the "
                               "weight's error before the release")
    return Verdict(NOT_REPRODUCED, f"{figures}: saturated or not below the {offset_deg:g} "
                                   "deg initial error")


def monte_carlo(ratios_at_t: list[float], converged: float = CONVERGED_RATIO) -> Verdict:
    """The prescribed time across random T (and offset directions): |e(T)| / |e(0)| each."""
    finite = sorted(r for r in ratios_at_t if math.isfinite(r))
    if not finite:
        return Verdict(NOT_REPRODUCED, "no run reached its T")
    median = finite[len(finite) // 2]
    worst = finite[-1]
    within = sum(r <= converged for r in finite)
    if worst <= converged and len(finite) == len(ratios_at_t):
        return Verdict(REPRODUCED, f"all {len(finite)} runs reach |e(T)| <= "
                                   f"{_pct(converged)} of |e(0)| (worst {_pct(worst)})")
    if median <= converged:
        return Verdict(CAVEAT, f"{within} of {len(ratios_at_t)} runs reach |e(T)| <= "
                               f"{_pct(converged)} (median {_pct(median)}, worst "
                               f"{_pct(worst)})")
    return Verdict(NOT_REPRODUCED, f"the median run leaves {_pct(median)} of |e(0)| at T")


def lockstep(max_difference_deg: float, agrees: float = LOCKSTEP_AGREES_DEG,
             close: float = LOCKSTEP_CLOSE_DEG) -> Verdict:
    """ROS lock-step runs against the offline loop: the largest per-joint difference."""
    if not math.isfinite(max_difference_deg):
        return Verdict(NOT_REPRODUCED, "the ROS run gave no figures to compare")
    if max_difference_deg <= agrees:
        return Verdict(REPRODUCED, f"the ROS loop lands within {max_difference_deg:.1e} deg "
                                   f"of the offline loop (rule: <= {agrees:g} deg)")
    if max_difference_deg <= close:
        return Verdict(CAVEAT, f"the ROS loop differs by up to {max_difference_deg:.1e} deg "
                               f"(<= {close:g} deg)")
    return Verdict(NOT_REPRODUCED, f"the ROS loop differs by {max_difference_deg:.3f} deg")
