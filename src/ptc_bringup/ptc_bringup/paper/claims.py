"""The paper's claims and the suite's findings, judged: verdict rules over measured numbers.

Each rule starts from the paper's own words (:data:`CLAIMS`: the quote, where it is, and the
predicate it is read as), then judges the run's numbers: "reproduced" when the predicate
holds as stated; "holds with caveat" only when a weaker form of the same statement, named
in the rule (:data:`CLAIMS`' ``weaker``), holds; "not reproduced" otherwise; "not measured"
when a figure it needs is NaN or a run is missing (never a pass).  Every function is pure:
the numbers in (thresholds as keyword arguments with the defaults below), a
:class:`Verdict` out whose sentence is computed from those numbers (the joint, the case,
the figure, the cause the numbers show).  A doctored threshold flips the verdict
(``test/bringup/test_paper.py``).

Thresholds that depend on the prescribed time scale with it: the paper's "after 2.5 s" is
``2.5 / 6 T`` (its T = 6 s), and every convergence figure is taken at the run's own T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ptc_bringup.paper.claim_words import (  # noqa: F401 - the rules' thresholds
    CLAIMS,
    CLOSELY_MATCH_SHARE,
    DH_AGREES_DEG,
    DH_AGREES_MM,
    INDEPENDENT_R,
    LOCKSTEP_AGREES_DEG,
    LOCKSTEP_CLOSE_DEG,
    NEIGHBOURHOOD_RATIO,
    PAPER_BIAS_NM,
    PAPER_MU_BAR_SQUARED,
    PAPER_RESIDUAL_DEG,
    PAPER_RESIDUAL_FROM_S,
    PAPER_TERMINAL_TIME_S,
    PAYLOAD_RESIDUAL_FACTOR,
    SAME_FACTOR,
    SIGNIFICANTLY_LOWER_SHARE,
    SMOOTH_STEP_SHARE,
    ZETA_NEAR_ONE,
    Claim,
)

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
CAVEAT = "holds with caveat"
NOT_MEASURED = "not measured"
VERDICTS = (REPRODUCED, CAVEAT, NOT_REPRODUCED, NOT_MEASURED)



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


def _unmeasured(**figures) -> Verdict | None:
    """"not measured" naming the figures that are NaN or missing (None: all are there)."""
    missing = [name for name, value in figures.items()
               if value is None or (isinstance(value, float) and not math.isfinite(value))
               or (isinstance(value, (list, tuple, dict)) and (not value or any(
                   v is None or not math.isfinite(v)
                   for v in (value.values() if isinstance(value, dict) else value))))]
    if not missing:
        return None
    return Verdict(NOT_MEASURED, f"no figure for {', '.join(missing)} (a run missing or ending "
                                 "before its time): nothing to judge")


@dataclass(frozen=True)
class JointErrors:
    """One case's per-joint |e_i| at a time, deg, and the joints' |e_i(0)|, deg."""

    case: str
    joints: tuple[str, ...]
    at_deg: tuple[float, ...]
    initial_deg: tuple[float, ...]

    def worst(self) -> tuple[float, str]:
        """The largest |e_i|, deg, and its joint."""
        j = max(range(len(self.at_deg)), key=lambda i: self.at_deg[i])
        return self.at_deg[j], self.joints[j]

    def worst_ratio(self) -> tuple[float, str]:
        """The largest |e_i| / |e_i(0)|, and its joint."""
        ratios = [a / i if i > 0 else math.inf for a, i in zip(self.at_deg, self.initial_deg,
                                                                strict=True)]
        j = max(range(len(ratios)), key=lambda i: ratios[i])
        return ratios[j], self.joints[j]


def convergence(cases: list[JointErrors], small_deg: float = PAPER_RESIDUAL_DEG,
                neighbourhood: float = NEIGHBOURHOOD_RATIO) -> Verdict:
    """Convergence by T to a small neighbourhood: each case's per-joint |e_i(T)|."""
    if not cases:
        return Verdict(NOT_MEASURED, "no case ran to T")
    if missing := _unmeasured(**{c.case: list(c.at_deg) for c in cases}):
        return missing
    worst_deg, joint, case = max((*c.worst(), c.case) for c in cases)
    ratio, ratio_joint, ratio_case = max((*c.worst_ratio(), c.case) for c in cases)
    figures = (f"the largest |e_i(T)| is {worst_deg:.3f} deg ({joint}, {case}); the largest "
               f"share of |e_i(0)| {_pct(ratio)} ({ratio_joint}, {ratio_case})")
    if worst_deg < small_deg:
        return Verdict(REPRODUCED, f"{figures}: every joint below the paper's "
                                   f"{small_deg:g} deg")
    if ratio <= neighbourhood:
        return Verdict(CAVEAT, f"{figures}: a neighbourhood (<= {_pct(neighbourhood)} of "
                               f"|e_i(0)|), but above the paper's small {small_deg:g} deg")
    return Verdict(NOT_REPRODUCED, f"{figures}: above {_pct(neighbourhood)} of |e_i(0)|")


def disturbance_rejection(zero_mean_at_t_deg: float, biased_at_t_deg: float,
                          residual_zero_mean_deg: float, residual_biased_deg: float,
                          offset_zero_mean_deg: float, offset_biased_deg: float,
                          offset_joint: str, same_factor: float = SAME_FACTOR) -> Verdict:
    """The bias leaves the behaviour "nearly identical" and the convergence unaffected.

    ``*_at_t_deg``: the largest joint's |e_i(T)|; ``residual_*``: the largest joint's max
    |e| after zeta T; ``offset_*``: the mean error after zeta T on ``offset_joint`` (the
    joint the bias deflects most), deg: a constant the bias adds shows there.
    """
    if missing := _unmeasured(zero_mean_at_T=zero_mean_at_t_deg, biased_at_T=biased_at_t_deg,
                              residual_zero_mean=residual_zero_mean_deg,
                              residual_biased=residual_biased_deg):
        return missing
    at_t = biased_at_t_deg / zero_mean_at_t_deg if zero_mean_at_t_deg > 0 else math.inf
    after = residual_biased_deg / residual_zero_mean_deg if residual_zero_mean_deg > 0 \
        else math.inf
    figures = (f"the bias makes the largest |e_i(T)| {at_t:.2f}x ({biased_at_t_deg:.3f} against "
               f"{zero_mean_at_t_deg:.3f} deg) and the residual after zeta T {after:.2f}x "
               f"({residual_biased_deg:.2f} against {residual_zero_mean_deg:.2f} deg)")
    cause = (f"; the mean error after zeta T on {offset_joint} moves from "
             f"{offset_zero_mean_deg:+.2f} to {offset_biased_deg:+.2f} deg: a constant "
             "deflection, which a law with no integral action past zeta T keeps"
             if abs(offset_biased_deg - offset_zero_mean_deg) > 0.1 * residual_biased_deg
             else "")
    if at_t <= same_factor and after <= same_factor:
        return Verdict(REPRODUCED, f"{figures} (rule: both <= {same_factor:g}x)")
    if at_t <= same_factor:
        return Verdict(CAVEAT, f"{figures}: convergence by T not affected, the behaviour "
                               f"after zeta T not identical{cause}")
    return Verdict(NOT_REPRODUCED, f"{figures}: not 'nearly identical' (rule: <= "
                                   f"{same_factor:g}x){cause}")


@dataclass(frozen=True)
class TorqueFigures:
    """The worst joint's torque figures over the cases, as shares of its limit."""

    peak_share: float
    peak_joint: str
    saturated_share: float
    saturated_joint: str
    step_share: float
    step_joint: str


def torques(figures: TorqueFigures, lower: float = SIGNIFICANTLY_LOWER_SHARE,
            smooth: float = SMOOTH_STEP_SHARE) -> Verdict:
    """Torques significantly lower than the limits, smooth, no chattering."""
    f = figures
    if missing := _unmeasured(peak=f.peak_share, saturated=f.saturated_share, step=f.step_share):
        return missing
    saturated = (f"{_pct(f.saturated_share)} of {f.saturated_joint}'s commands saturated"
                 if f.saturated_share else "never saturated")
    text = (f"peak {_pct(f.peak_share)} of {f.peak_joint}'s limit, {saturated}, largest "
            f"step {100 * f.step_share:.2f} % of the limit a tick ({f.step_joint})")
    bounded_smooth = f.saturated_share == 0.0 and f.step_share <= smooth
    if bounded_smooth and f.peak_share <= lower:
        return Verdict(REPRODUCED, f"{text} (rule: peak <= {_pct(lower)}, never saturated, "
                                   f"steps <= {_pct(smooth)})")
    if bounded_smooth:
        return Verdict(CAVEAT, f"{text}: bounded and smooth, but a peak above "
                               f"{_pct(lower)} of the limit is not 'significantly lower'")
    return Verdict(NOT_REPRODUCED, f"{text}: " + ("saturated" if f.saturated_share else
                                                  f"steps above {_pct(smooth)}"))


def residual(worst_deg: float, worst_joint: str, after_t_deg: float, after_t_joint: str,
             disturbance_free_deg: float, start_s: float,
             band_deg: float = PAPER_RESIDUAL_DEG) -> Verdict:
    """The paper's "less than 0.2 deg" from 2.5 s on.

    ``worst_deg``: the largest joint's max |e| from the (T-scaled) 2.5 s on, in the paper's
    case; ``after_t_deg``: the same from T on; ``disturbance_free_deg``: the first with
    D = 0 (what the uncompensated Coriolis and centripetal torques leave alone).
    """
    if missing := _unmeasured(from_2_5_s=worst_deg, from_T=after_t_deg,
                              disturbance_free=disturbance_free_deg):
        return missing
    share = 1.0 - disturbance_free_deg / worst_deg if worst_deg > 0 else 0.0
    figures = (f"{worst_joint} reaches {worst_deg:.3f} deg from {start_s:g} s on and "
               f"{after_t_deg:.3f} deg ({after_t_joint}) from T on; with D = 0, "
               f"{disturbance_free_deg:.3f} deg: the disturbance makes {_pct(share)} of it")
    if worst_deg < band_deg:
        return Verdict(REPRODUCED, f"{figures} (rule: < {band_deg:g} deg)")
    if after_t_deg < band_deg:
        return Verdict(CAVEAT, f"{figures}: the {band_deg:g} deg is reached, from T on, not "
                               f"from {start_s:g} s")
    return Verdict(NOT_REPRODUCED, f"{figures}: above {band_deg:g} deg even after T")


def theorem_gains(conditions_hold: bool | None, k_plus_theta: float, min_k_plus_theta: float,
                  ratio_at_t: float) -> Verdict:
    """The experiment's gains against Theorem 1's (23)-(24) (sufficient, not necessary)."""
    if conditions_hold is None or not math.isfinite(min_k_plus_theta):
        return Verdict(NOT_MEASURED, "lambda_M was not sampled: the bound is unknown")
    if conditions_hold:
        return Verdict(REPRODUCED, f"k + theta = {k_plus_theta:g} > the bound "
                                   f"{min_k_plus_theta:.3f}: (23)-(24) hold")
    anyway = (f"; the run converges anyway (|e(T)| {_pct(ratio_at_t)} of |e(0)|): the "
              "conditions are sufficient, not necessary" if math.isfinite(ratio_at_t)
              and ratio_at_t <= NEIGHBOURHOOD_RATIO else "")
    return Verdict(NOT_REPRODUCED, f"k + theta = {k_plus_theta:g} is below the bound "
                                   f"{min_k_plus_theta:.3f}: Theorem 1 does not cover the "
                                   f"experiment's gains{anyway}")


def model_error(mass_scale: float, errors: JointErrors, exact: JointErrors,
                saturated_share: float, small_deg: float = PAPER_RESIDUAL_DEG,
                neighbourhood: float = NEIGHBOURHOOD_RATIO) -> Verdict:
    """Convergence despite a mass-scale mismatch (per-joint |e_i(T)|, and the exact model's)."""
    if missing := _unmeasured(mismatched=list(errors.at_deg), exact=list(exact.at_deg),
                              saturated=saturated_share):
        return missing
    worst, joint = errors.worst()
    ratio, ratio_joint = errors.worst_ratio()
    exact_worst, _ = exact.worst()
    figures = (f"links x{mass_scale:g}: the largest |e_i(T)| {worst:.3f} deg ({joint}; exact "
               f"model {exact_worst:.3f}), {_pct(ratio)} of |e_i(0)| ({ratio_joint}), "
               f"saturated {_pct(saturated_share)}")
    if worst < small_deg and saturated_share == 0.0:
        return Verdict(REPRODUCED, f"{figures} (rule: < {small_deg:g} deg)")
    if ratio <= neighbourhood and saturated_share == 0.0:
        return Verdict(CAVEAT, f"{figures}: converges to a neighbourhood "
                               f"{worst / exact_worst if exact_worst > 0 else math.inf:.1f}x "
                               "the exact model's, not to the paper's small one")
    return Verdict(NOT_REPRODUCED, f"{figures}: " + ("saturated" if saturated_share else
                                                     f"above {_pct(neighbourhood)}"))


def sampled_zeta(zeta: float, limits: dict[float, float], loop_rate_hz: float,
                 near_one: float = ZETA_NEAR_ONE) -> Verdict:
    """The clipped gain at real control rates (rate Hz -> largest stable zeta)."""
    if missing := _unmeasured(stable_limits=limits):
        return missing
    loop_limit = limits.get(loop_rate_hz, min(limits.values()))
    shown = ", ".join(f"{rate:g} Hz < {limit:.4f}" for rate, limit in sorted(limits.items()))
    if zeta >= loop_limit:
        return Verdict(NOT_REPRODUCED, f"zeta = {zeta:g} is past the stable limit at the "
                                       f"loop's {loop_rate_hz:g} Hz ({shown})")
    unstable = [rate for rate, limit in limits.items() if zeta >= limit]
    ceiling = max(limits.values())
    if unstable:
        return Verdict(NOT_REPRODUCED, f"zeta = {zeta:g} is stable at {loop_rate_hz:g} Hz but "
                                       f"not at {', '.join(f'{r:g}' for r in sorted(unstable))}"
                                       f" Hz ({shown})")
    if ceiling < near_one:
        return Verdict(CAVEAT, f"zeta = {zeta:g} is stable at every rate ({shown}), but no "
                               f"zeta above {ceiling:.4f} is: 'zeta sufficiently close to 1' "
                               f"is not available at these rates (rule: >= {near_one:g})")
    return Verdict(REPRODUCED, f"zeta = {zeta:g} is stable at every rate and zeta up to "
                               f"{ceiling:.4f} is ({shown})")


def payload(mass_kg: float, carrying_deg: float, no_payload_deg: float,
            saturated_share: float, offset_deg: float,
            factor: float = PAYLOAD_RESIDUAL_FACTOR,
            neighbourhood: float = NEIGHBOURHOOD_RATIO) -> Verdict:
    """An unknown payload carried by the law's robustness alone.

    ``carrying_deg``: the largest joint's max |e| while the gripper holds it; compared with
    the run's residual after zeta T without a payload and with the initial offset.
    """
    if missing := _unmeasured(carrying=carrying_deg, without=no_payload_deg,
                              saturated=saturated_share):
        return missing
    ratio = carrying_deg / no_payload_deg if no_payload_deg > 0 else math.inf
    figures = (f"{mass_kg:g} kg unknown: {carrying_deg:.2f} deg while carrying, {ratio:.1f}x "
               f"the {no_payload_deg:.2f} deg without it, saturated {_pct(saturated_share)}")
    if saturated_share == 0.0 and ratio <= factor:
        return Verdict(REPRODUCED, f"{figures} (rule: <= {factor:g}x, never saturated)")
    if saturated_share == 0.0 and carrying_deg <= neighbourhood * offset_deg:
        return Verdict(CAVEAT, f"{figures}: above {factor:g}x, within "
                               f"{_pct(neighbourhood)} of the {offset_deg:g} deg offset")
    return Verdict(NOT_REPRODUCED, f"{figures}: " + ("saturated" if saturated_share else
                                                     f"above {_pct(neighbourhood)} of the "
                                                     f"{offset_deg:g} deg offset"))


def monte_carlo(errors_at_t_deg: list[float], offsets_deg: list[float],
                small_deg: float = PAPER_RESIDUAL_DEG, neighbourhood: float = NEIGHBOURHOOD_RATIO,
                independent_r: float = INDEPENDENT_R) -> Verdict:
    """Settling by T whatever T and start: each run's largest |e_i(T)| and offset, deg.

    Reproduced: every run below the paper's small 0.2 deg.  Caveat (independent of the
    start, not small): |e(T)| does not grow with the offset (correlation below
    ``independent_r``) and stays within ``neighbourhood`` of the largest offset drawn.
    """
    if not errors_at_t_deg or len(offsets_deg) != len(errors_at_t_deg):
        return Verdict(NOT_MEASURED, "no run, or runs without their offsets")
    if missing := _unmeasured(errors_at_T=list(errors_at_t_deg), offsets=list(offsets_deg)):
        return missing
    worst = max(errors_at_t_deg)
    at = errors_at_t_deg.index(worst)
    r = _correlation(offsets_deg, errors_at_t_deg)
    bound = neighbourhood * max(offsets_deg)
    figures = (f"{len(errors_at_t_deg)} runs, offsets {min(offsets_deg):.0f}-"
               f"{max(offsets_deg):.0f} deg: the largest |e_i(T)| is {worst:.3f} deg (a "
               f"{offsets_deg[at]:.1f} deg start), median "
               f"{sorted(errors_at_t_deg)[len(errors_at_t_deg) // 2]:.3f}; against the offset "
               f"r = {r:+.2f}")
    if worst < small_deg:
        return Verdict(REPRODUCED, f"{figures}: every run below the paper's {small_deg:g} deg")
    if abs(r) < independent_r and worst <= bound:
        return Verdict(CAVEAT, f"{figures}: independent of the start (|r| < "
                               f"{independent_r:g}, every run within {bound:.2f} deg = "
                               f"{_pct(neighbourhood)} of the largest offset), but not the "
                               f"paper's small {small_deg:g} deg")
    return Verdict(NOT_REPRODUCED, f"{figures}: " + (
        "it grows with the start" if abs(r) >= independent_r else
        f"above {_pct(neighbourhood)} of the largest offset ({bound:.2f} deg; the worst run "
        f"{worst - bound:+.2f} deg from it)"))


def _correlation(x_values: list[float], y_values: list[float]) -> float:
    """Pearson's r of two samples (0 when either is constant)."""
    x, y = (np.asarray(v, dtype=float) for v in (x_values, y_values))
    if len(x) < 3 or x.std() == 0 or y.std() == 0:
        return 0.0
    return float(np.corrcoef(x, y)[0, 1])


def lockstep(max_difference_deg: float, agrees: float = LOCKSTEP_AGREES_DEG,
             close: float = LOCKSTEP_CLOSE_DEG) -> Verdict:
    """ROS lock-step runs against the offline loop: the largest per-joint difference."""
    if missing := _unmeasured(ros_difference=max_difference_deg):
        return missing
    if max_difference_deg <= agrees:
        return Verdict(REPRODUCED, f"the ROS loop lands within {max_difference_deg:.1e} deg "
                                   f"of the offline loop (rule: <= {agrees:g} deg)")
    if max_difference_deg <= close:
        return Verdict(CAVEAT, f"the ROS loop differs by up to {max_difference_deg:.1e} deg "
                               f"(<= {close:g} deg)")
    return Verdict(NOT_REPRODUCED, f"the ROS loop differs by {max_difference_deg:.3f} deg")

