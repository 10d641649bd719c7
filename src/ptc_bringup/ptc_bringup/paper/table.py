"""The report's rows: the claims and their verdicts.

Each row: what the paper says, what was measured, the command that measures it, and the
verdict :mod:`.claims` computes from those numbers.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ptc_bringup.paper import claims, figure_claims
from ptc_bringup.paper.runs import CaseRun, GainsResult, SweepResult, largest_difference
from ptc_msgs_util.metrics import largest_finite, max_abs_after

#: The keys of each object of ``claims.json``, in order.
CLAIM_KEYS = ("id", "claim", "paper", "measured", "verdict", "command")


@dataclass(frozen=True)
class Table:
    """A table of the report: its title, header, rows (text cells) and sentences under it."""

    title: str
    header: tuple[str, ...]
    rows: list[tuple[str, ...]]
    sentences: list[str]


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


def _combined(cases: list[CaseRun]) -> claims.TorqueFigures:
    """The worst of each torque figure over ``cases``."""
    figures = [case.torque_figures() for case in cases]

    def worst(value: str, joint: str) -> tuple[float, str]:
        finite = [f for f in figures if math.isfinite(getattr(f, value))]
        if not finite:
            return math.nan, "none"
        chosen = max(finite, key=lambda f: getattr(f, value))
        return getattr(chosen, value), getattr(chosen, joint)

    return claims.TorqueFigures(*worst("peak_share", "peak_joint"),
                                *worst("saturated_share", "saturated_joint"),
                                *worst("step_share", "step_joint"))


def _quoted(id_: str) -> str:
    """The row's "paper" cell: the quote, where, and the predicate it is judged by."""
    claim = claims.CLAIMS[id_]
    weaker = f" Weaker form (caveat): {claim.weaker}." if claim.weaker else ""
    return f"'{claim.quote}' ({claim.where}). Predicate: {claim.predicate}.{weaker}"


def paper_rows(zero_mean: CaseRun, biased: CaseRun, disturbance_free: CaseRun,
               gains: GainsResult, mismatched: CaseRun, mass_scale: float,
               offset_deg: float, terminal_time_s: float, exact: CaseRun | None = None
               ) -> list[Row]:
    """The rows of the paper's own claims (Sec. 6, Theorem 1)."""
    rows = []
    at_t = [case.joint_errors_at(terminal_time_s) for case in (zero_mean, biased)]
    rows.append(_row(
        "convergence_by_T", f"Convergence by T from {offset_deg:g} deg on every joint",
        _quoted("convergence_by_T"),
        "; ".join(f"{e.case}: largest |e_i(T)| {e.worst()[0]:.3f} deg ({e.worst()[1]}), "
                  f"|e(T)| = {100 * case.ratio_at_t:.2f} % of |e(0)| as a norm"
                  for e, case in zip(at_t, (zero_mean, biased), strict=True)) + ".",
        claims.convergence(at_t), f"{zero_mean.command} ; {biased.command}"))
    clip = zero_mean.summary.params["law"]["zeta"] * terminal_time_s
    res_zero, _ = zero_mean.worst_after(clip)
    res_bias, joint_bias = biased.worst_after(clip)
    mean_zero, mean_biased = zero_mean.mean_error_after(clip), biased.mean_error_after(clip)
    offsets = mean_biased - mean_zero
    moved = int(np.nanargmax(np.abs(offsets))) if np.isfinite(offsets).any() else 0
    rows.append(_row(
        "disturbances_rejected", "Both disturbances rejected",
        _quoted("disturbances_rejected"),
        f"largest |e_i(T)|: {at_t[0].worst()[0]:.3f} deg ({zero_mean.label}), "
        f"{at_t[1].worst()[0]:.3f} deg ({biased.label}); max |e| after zeta T: {res_zero:.2f} "
        f"deg, {res_bias:.2f} deg ({joint_bias}).",
        claims.disturbance_rejection(
            at_t[0].worst()[0], at_t[1].worst()[0], res_zero, res_bias,
            float(mean_zero[moved]), float(mean_biased[moved]), zero_mean.run.joint_names[moved]),
        f"{zero_mean.command} ; {biased.command}"))
    torque = _combined([zero_mean, biased])
    rows.append(_row(
        "torques_bounded_smooth", "Torques bounded and smooth", _quoted("torques_bounded_smooth"),
        f"both cases: peak |tau| {100 * torque.peak_share:.1f} % of {torque.peak_joint}'s "
        f"limit, saturated {100 * torque.saturated_share:.2f} % of ticks, largest step "
        f"{100 * torque.step_share:.3f} % of the limit.",
        claims.torques(torque), f"{zero_mean.command} ; {biased.command}"))
    start = claims.residual_start_s(terminal_time_s)
    worst, joint = zero_mean.worst_after(start)
    after_t, after_t_joint = zero_mean.worst_after(terminal_time_s)
    free, _ = disturbance_free.worst_after(start)
    rows.append(_row(
        "residual_below_0.2deg", f"Residual < 0.2 deg after {start:g} s",
        _quoted("residual_below_0.2deg") + " (its reference, Ref. [33], is not published, so "
        "ours is the suite's pick-and-place)",
        f"max |e| from {start:g} s on: {worst:.3f} deg ({joint}); from T on: {after_t:.3f} "
        f"deg ({after_t_joint}); with D = 0: {free:.3f} deg.",
        claims.residual(worst, joint, after_t, after_t_joint, free, start),
        f"{zero_mean.command} --settling-band-deg 0.2 ; {disturbance_free.command}"))
    check = gains.check
    rows.append(_row(
        "theorem1_gains", "The gains satisfy Theorem 1", _quoted("theorem1_gains"),
        f"lambda_M = {gains.lambda_m:.4f} (sampled); (23)-(24) need k + theta > "
        f"{check.min_k_plus_theta:.3f}; hold: {check.conditions_hold}.",
        claims.theorem_gains(check.conditions_hold, gains.k_plus_theta,
                             check.min_k_plus_theta, zero_mean.ratio_at_t), gains.command))
    mismatched_at_t = mismatched.joint_errors_at(terminal_time_s)
    exact_at_t = (exact or zero_mean).joint_errors_at(terminal_time_s)
    rows.append(_row(
        "model_error_robustness", "Robust to model error", _quoted("model_error_robustness"),
        f"plant links x{mass_scale:g}: largest |e_i(T)| {mismatched_at_t.worst()[0]:.3f} deg "
        f"({mismatched_at_t.worst()[1]}), |e(T)| = {100 * mismatched.ratio_at_t:.2f} % of "
        f"|e(0)| as a norm (exact model: {exact_at_t.worst()[0]:.3f} deg).",
        claims.model_error(mass_scale, mismatched_at_t, exact_at_t,
                           mismatched.torque_figures().saturated_share), mismatched.command))
    return rows


def suite_rows(zeta: float, limits: dict[float, float], limits_command: str,
               loop_rate_hz: float, no_payload: CaseRun, payload: CaseRun | None,
               payload_kg: float, offset_deg: float, sweep: SweepResult,
               ros_pairs: list[tuple[CaseRun | None, CaseRun]]) -> list[Row]:
    """The suite's own findings: sampled-data zeta, unknown payload, spread, ROS loop."""
    rows = [_row(
        "sampled_data_zeta", "The clipped gain at real control rates", _quoted("sampled_data_zeta"),
        "largest stable zeta: " + ", ".join(f"{rate:g} Hz {limit:.4f}"
                                            for rate, limit in sorted(limits.items()))
        + f"; zeta here {zeta:g}.",
        claims.sampled_zeta(zeta, limits, loop_rate_hz), limits_command, "suite")]
    if payload is not None:
        carrying = largest_finite(payload.summary.max_abs_error_carrying_deg or [])
        saturated = payload.torque_figures().saturated_share
        clip = no_payload.summary.params["law"]["zeta"] * \
            no_payload.summary.params["law"]["terminal_time_s"]
        without, _ = no_payload.worst_after(clip)
        rows.append(_row(
            "unknown_payload", f"An unknown {payload_kg:g} kg payload",
            _quoted("unknown_payload"),
            f"max |e| while carrying {carrying:.2f} deg; without payload, after zeta T, "
            f"{without:.2f} deg; saturated {100 * saturated:.2f} %.",
            claims.payload(payload_kg, carrying, without, saturated, offset_deg),
            payload.command, "suite"))
    finite = sorted(r for r in sweep.ratios_at_t if r == r)
    offsets = [o for o in sweep.offsets_deg if o == o]
    spread = (f"{len(sweep.ratios_at_t)} runs, T in [{min(sweep.terminal_times_s):.2f}, "
              f"{max(sweep.terminal_times_s):.2f}] s, offsets {min(offsets):.1f}-"
              f"{max(offsets):.1f} deg in random directions, random disturbance phase, "
              f"{len(set(sweep.tasks))} task(s): largest "
              f"|e_i(T)| / largest |e_i(0)| median {100 * finite[len(finite) // 2]:.2f} %, "
              f"worst {100 * finite[-1]:.2f} %."
              if finite and offsets else f"{len(sweep.ratios_at_t)} runs, none reached T.")
    rows.append(_row(
        "monte_carlo_T", "The prescribed time holds whatever T and start",
        _quoted("monte_carlo_T"), spread,
        claims.monte_carlo(sweep.errors_at_t_deg, sweep.offsets_deg), sweep.command, "suite"))
    if ros_pairs:
        difference = max(math.nan if ros is None else
                         largest_difference(ros.summary, offline.summary)
                         for ros, offline in ros_pairs)
        rows.append(_row(
            "ros_lockstep_matches_offline", "The ROS loop gives the offline loop's numbers",
            _quoted("ros_lockstep_matches_offline"),
            f"{len(ros_pairs)} lock-step run(s): largest per-joint difference of max |e| "
            f"after zeta T {difference:.1e} deg.",
            claims.lockstep(difference),
            " ; ".join(ros.command for ros, _ in ros_pairs if ros is not None) or "ptc demo",
            "suite"))
    return rows



def check_rows(zero_mean: CaseRun, frequency_rad_s: float, dh, model) -> list[Row]:
    """mu1_bar^2 against the paper's 2.78, joint 7's torque oscillation, Table 1 vs the URDF.

    ``dh``: :func:`~ptc_bringup.paper.checks.dh_check`'s result (None: not run).
    """
    from ptc_bringup.paper import checks

    mu = checks.mu1_peak(zero_mean.run)
    rows = [_row("mu1_bar_squared_2.78", "mu1_bar^2 is as low as 2.78",
                 _quoted("mu1_bar_squared_2.78"), mu.description + ".",
                 figure_claims.mu1_value(mu.peak_mu, mu.analytic_mu), zero_mean.command)]
    spectrum = checks.torque_spectrum_at(zero_mean.run, 7, frequency_rad_s, model=model)
    rows.append(_row(
        "joint7_torque_oscillation", "Joint 7's torque oscillates like the disturbance",
        _quoted("joint7_torque_oscillation"), spectrum.description + ".",
        figure_claims.joint7_oscillation(spectrum.amplitude_nm, spectrum.disturbance_amplitude_nm,
                                  spectrum.neighbour_amplitudes_nm, spectrum.joint_name),
        zero_mean.command))
    if dh is not None:
        lengths = {f"{name}{row.joint}": getattr(row, f"{name}_diff_mm")
                   for row in dh.rows for name in ("a", "d")}
        angles = {f"{name}{row.joint}": getattr(row, f"{name}_diff_deg")
                  for row in dh.rows for name in ("alpha", "theta_offset")}
        rows.append(_row("table1_matches_urdf", "Table 1's kinematics are the plant's",
                         _quoted("table1_matches_urdf"), dh.description + ".",
                         figure_claims.table1(lengths, angles), "ptc paper (Table 1 check)",
                         "suite"))
    return rows


def dh_table(dh) -> Table:
    """Table 1 against the URDF, per joint (mm, deg)."""
    rows = [(str(r.joint), r.joint_name, f"{r.paper_a_mm:.3f} / {r.urdf_a_mm:.3f}",
             f"{r.paper_d_mm:.3f} / {r.urdf_d_mm:.3f}",
             f"{r.paper_alpha_deg:.2f} / {r.urdf_alpha_deg:.2f}",
             f"{r.paper_theta_offset_deg:.2f} / {r.urdf_theta_offset_deg:.2f}",
             f"{r.fk_position_error_mm:.3f}") for r in dh.rows]
    return Table("Table 1 (the paper's DH parameters) against the URDF",
                 ("joint", "URDF joint", "a, mm (paper / URDF)", "d, mm", "alpha, deg",
                  "theta offset, deg", "FK origin error, mm"), rows,
                 [f"{dh.description} (URDF {dh.urdf_path}, tool frame {dh.tool_frame}, "
                  f"{dh.configurations} random configurations)."])


def per_joint_table(zero_mean: CaseRun, biased: CaseRun, terminal_time_s: float,
                    clip_time_s: float) -> Table:
    """Per joint: |e_i(T)|, max |e_i| from the paper's 2.5 s and after zeta T, peak |tau|."""
    start = claims.residual_start_s(terminal_time_s)
    rows = []
    at_t = [case.joint_errors_at(terminal_time_s) for case in (zero_mean, biased)]
    after = {}
    for case in (zero_mean, biased):
        for t in (start, clip_time_s):
            after[(case.label, t)] = max_abs_after(case.run.time_s, np.degrees(case.run.error),
                                                   t - 1e-12)
    limits = zero_mean.summary.torque_limit_nm
    for j, joint in enumerate(zero_mean.run.joint_names):
        def cell(value) -> str:
            return "n/a" if value is None or not math.isfinite(value) else f"{value:.3f}"

        rows.append((joint, f"{at_t[0].initial_deg[j]:.1f}", cell(at_t[0].at_deg[j]),
                     cell(at_t[1].at_deg[j]), cell(after[(zero_mean.label, start)][j]),
                     cell(after[(zero_mean.label, clip_time_s)][j]),
                     cell(after[(biased.label, clip_time_s)][j]),
                     f"{100 * zero_mean.summary.peak_abs_torque_nm[j] / limits[j]:.1f}"))
    return Table("Per joint (the paper's Figs. 5-7 in numbers)",
                 ("joint", "|e_i(0)|, deg", "|e_i(T)|, deg", "|e_i(T)| biased",
                  f"max |e_i| from {start:g} s", "max |e_i| after zeta T",
                  "max |e_i| after zeta T, biased", "peak |tau|, % of limit"), rows,
                 [f"zero mean: {zero_mean.label}; biased: {biased.label}; the paper's small: "
                  f"{claims.PAPER_RESIDUAL_DEG:g} deg."])
