"""The report's rows: the claims and their verdicts.

Each row: what the paper says, what was measured, the command that measures it, and the
verdict :mod:`.claims` computes from those numbers.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ptc_bringup.paper import claims
from ptc_bringup.paper.runs import CaseRun, GainsResult, SweepResult, largest_difference
from ptc_msgs_util.metrics import largest_finite

#: The keys of each object of ``claims.json``, in order.
CLAIM_KEYS = ("id", "claim", "paper", "measured", "verdict", "command")


@dataclass(frozen=True)
class Row:
    """One row of the table (``why``: the verdict's sentence, shown beside it)."""

    id: str
    claim: str
    paper: str
    measured: str
    verdict: str
    command: str
    why: str
    source: str = "paper"  # "paper" or "suite": the paper's claim or the suite's finding

    def to_json(self) -> dict:
        """The ``claims.json`` object: exactly :data:`CLAIM_KEYS`.

        The verdict's sentence closes ``measured`` ("Verdict: ...").
        """
        document = asdict(self)
        document["measured"] = f"{self.measured} Verdict: {self.why}"
        return {key: document[key] for key in CLAIM_KEYS}


def _row(id_: str, claim: str, paper: str, measured: str, verdict: claims.Verdict,
         command: str, source: str = "paper") -> Row:
    return Row(id_, claim, paper, measured, verdict.verdict, command, verdict.why, source)


def paper_rows(zero_mean: CaseRun, biased: CaseRun, disturbance_free: CaseRun,
               gains: GainsResult, mismatched: CaseRun, mass_scale: float,
               offset_deg: float, terminal_time_s: float) -> list[Row]:
    """The rows of the paper's own claims (Sec. 6, Theorem 1)."""
    rows = []
    ratios = {zero_mean.label: zero_mean.ratio_at_t, biased.label: biased.ratio_at_t}
    rows.append(_row(
        "convergence_by_T", f"Convergence by T from {offset_deg:g} deg on every joint",
        "all tracking errors converge to a small neighbourhood of zero by the prescribed T "
        "(6 s), despite 20 deg initial error on each joint (Sec. 6, Figs. 4-5, 7)",
        "; ".join(f"{label}: |e(T)| = {100 * r:.2f} % of |e(0)|" for label, r in
                  ratios.items()) + ".",
        claims.convergence(ratios), f"{zero_mean.command} ; {biased.command}"))
    clip = zero_mean.summary.params["law"]["zeta"] * terminal_time_s
    res_zero, _ = zero_mean.worst_after(clip)
    res_bias, joint_bias = biased.worst_after(clip)
    rows.append(_row(
        "disturbances_rejected", "Both disturbances rejected",
        "D = 0.1 sin 5t is absorbed; with D = 0.1 sin 5t + 0.05 the errors behave 'nearly "
        "identically': convergence 'not negatively affected' by a nonzero mean (Fig. 7)",
        f"max |e| after zeta T: {res_zero:.2f} deg ({zero_mean.label}), {res_bias:.2f} deg "
        f"({biased.label}, {joint_bias}).",
        claims.disturbance_rejection(zero_mean.ratio_at_t, biased.ratio_at_t, res_zero,
                                     res_bias), f"{zero_mean.command} ; {biased.command}"))
    shares = [case.shares() for case in (zero_mean, biased)]
    peak, saturated, step = (max(values) for values in zip(*shares, strict=True))
    rows.append(_row(
        "torques_bounded_smooth", "Torques bounded and smooth",
        "torques significantly lower than Baxter's 50 Nm (joints 1-4) and 15 Nm (5-7); the "
        "simulated torques are smooth and show no chattering (Fig. 6)",
        f"both cases: peak |tau| {100 * peak:.1f} % of the limit, saturated "
        f"{100 * saturated:.2f} % of ticks, largest step {100 * step:.3f} % of the limit.",
        claims.torques(peak, saturated, step), f"{zero_mean.command} ; {biased.command}"))
    start = claims.residual_start_s(terminal_time_s)
    worst, joint = zero_mean.worst_after(start)
    free, _ = disturbance_free.worst_after(start)
    rows.append(_row(
        "residual_below_0.2deg", f"Residual < 0.2 deg after {start:g} s",
        "'From 2.5 s onward, the residual tracking errors, mostly resulting from the "
        "sinusoidal torque disturbance, are attenuated to ... less than 0.2 deg' (Sec. 6, "
        "Fig. 5, the simulation and the experiment; its reference, Ref. [33], is not "
        "published, so ours is the suite's pick-and-place)",
        f"max |e| from {start:g} s on: {worst:.3f} deg ({joint}); with D = 0: {free:.3f} deg.",
        claims.residual(worst, joint, free),
        f"{zero_mean.command} --settling-band-deg 0.2 ; {disturbance_free.command}"))
    check = gains.check
    rows.append(_row(
        "theorem1_gains", "The gains satisfy Theorem 1",
        "Theorem 1: with (23)-(24) the closed loop is FT-ISS+C and the torques bounded; the "
        "experiment uses T = 6, k + theta = 5, eta = 0.005, alpha = 2",
        f"lambda_M = {gains.lambda_m:.4f} (sampled); (23)-(24) need k + theta > "
        f"{check.min_k_plus_theta:.3f}; hold: {check.conditions_hold}.",
        claims.theorem_gains(check.conditions_hold, gains.k_plus_theta,
                             check.min_k_plus_theta, zero_mean.ratio_at_t), gains.command))
    mis_res = largest_finite(mismatched.summary.max_abs_error_after_t_deg)
    exact_res = largest_finite(zero_mean.summary.max_abs_error_after_t_deg)
    rows.append(_row(
        "model_error_robustness", "Robust to model error",
        "the model's M, G, F are estimates; under Assumption 1 (bounded model error) the "
        "loop is FT-ISS: the errors converge despite the uncertainty (Secs. 2, 4)",
        f"plant links x{mass_scale:g}: |e(T)| = {100 * mismatched.ratio_at_t:.2f} % of |e(0)|, "
        f"max |e| after T {mis_res:.2f} deg (exact: {exact_res:.2f}).",
        claims.model_error(mass_scale, mismatched.ratio_at_t, mis_res, exact_res,
                           mismatched.shares()[1]), mismatched.command))
    return rows


def suite_rows(zeta: float, limits: dict[float, float], limits_command: str,
               loop_rate_hz: float, no_payload: CaseRun, payload: CaseRun | None,
               payload_kg: float, offset_deg: float, sweep: SweepResult,
               ros_pairs: list[tuple[CaseRun | None, CaseRun]]) -> list[Row]:
    """The suite's own findings: sampled-data zeta, unknown payload, spread, ROS loop."""
    rows = [_row(
        "sampled_data_zeta", "The clipped gain at real control rates",
        "gain clipping exists because of 'a finite controller frequency'; 'a zeta "
        "sufficiently close to 1' makes the neighbourhood negligible (Sec. 5); zeta = 0.4 used",
        "largest stable zeta: " + ", ".join(f"{rate:g} Hz {limit:.4f}"
                                            for rate, limit in sorted(limits.items()))
        + f"; zeta here {zeta:g}.",
        claims.sampled_zeta(zeta, limits, loop_rate_hz), limits_command, "suite")]
    if payload is not None:
        carrying = largest_finite(payload.summary.max_abs_error_carrying_deg or [])
        clip = no_payload.summary.params["law"]["zeta"] * \
            no_payload.summary.params["law"]["terminal_time_s"]
        without, _ = no_payload.worst_after(clip)
        rows.append(_row(
            "unknown_payload", f"An unknown {payload_kg:g} kg payload",
            "not tested in the paper (no payload); Assumption 1's bounded model error would "
            "cover one the estimate lacks",
            f"max |e| while carrying {carrying:.2f} deg; without payload, after zeta T, "
            f"{without:.2f} deg; saturated {100 * payload.shares()[1]:.2f} %.",
            claims.payload(payload_kg, carrying, without, payload.shares()[1], offset_deg),
            payload.command, "suite"))
    finite = sorted(r for r in sweep.ratios_at_t if r == r)
    spread = (f"{len(sweep.ratios_at_t)} runs, T in [{min(sweep.terminal_times_s):.2f}, "
              f"{max(sweep.terminal_times_s):.2f}] s: |e(T)| / |e(0)| median "
              f"{100 * finite[len(finite) // 2]:.2f} %, worst {100 * finite[-1]:.2f} %."
              if finite else f"{len(sweep.ratios_at_t)} runs, none reached T.")
    rows.append(_row(
        "monte_carlo_T", "The prescribed time holds whatever T",
        "the settling time is assigned by the designer and independent of the initial "
        "conditions (abstract); Sec. 6 tries one T",
        spread, claims.monte_carlo(sweep.ratios_at_t), sweep.command, "suite"))
    if ros_pairs:
        difference = max(math.nan if ros is None else
                         largest_difference(ros.summary, offline.summary)
                         for ros, offline in ros_pairs)
        rows.append(_row(
            "ros_lockstep_matches_offline", "The ROS loop gives the offline loop's numbers",
            "the paper's results come from an ODE simulation and the robot; here the same "
            "claims are measured offline and over ROS 2 (lock-step)",
            f"{len(ros_pairs)} lock-step run(s): largest per-joint difference of max |e| "
            f"after zeta T {difference:.1e} deg.",
            claims.lockstep(difference),
            " ; ".join(ros.command for ros, _ in ros_pairs if ros is not None) or "ptc demo",
            "suite"))
    return rows

