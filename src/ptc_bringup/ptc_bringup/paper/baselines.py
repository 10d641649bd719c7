"""What the prescribed-time law buys: the same scenario under the controllers it should beat.

A reviewer compares a new law with the ones a practitioner would use instead, on the same
scenario (reference, 20 deg offsets, disturbance, model):

- **held**: a fixed-gain PD with the same model, gravity and feed-forward, at the gains the
  clipped law reaches past zeta T, from t = 0 (``--gain-schedule held``): what the growing
  gain of [0, zeta T) adds;
- **computed torque** with the same model and those gains (``--gain-schedule
  computed_torque``: C_hat dq compensated, no nonlinear damping): the textbook law;
- **unclipped**: the law of (9) itself, to T (``--gain-schedule unclipped``; it is
  undefined at T, and Theorem 1 bounds its torques on [0, T) only).

Each row: the largest |e_i(T)|, the residual after zeta T, the peak torque, the largest
step and the saturated share (worst joint), and one computed sentence per baseline saying
what the clipped law gains or loses against it, or that it buys nothing there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ptc_bringup.paper import runs
from ptc_bringup.paper.runs import CaseRun
from ptc_bringup.paper.table import Table
from ptc_controller.law import GainSchedule

#: label, schedule, what it is.
BASELINES = (
    ("held gains (PD)", GainSchedule.HELD,
     "a fixed-gain PD: the clipped law's gains past zeta T from t = 0"),
    ("computed torque", GainSchedule.COMPUTED_TORQUE,
     "computed torque, the same model and held gains, C dq compensated"),
    ("unclipped (to T)", GainSchedule.UNCLIPPED, "the law of (9), run to T"),
)
#: A ratio within this of 1 is "the same".
SAME_WITHIN = 0.1


@dataclass(frozen=True)
class LawFigures:
    """One law's figures on the scenario (worst joint; NaN: not measured)."""

    label: str
    at_t_deg: float
    at_t_joint: str
    residual_deg: float
    peak_share: float
    step_share: float
    saturated_share: float

    @classmethod
    def of(cls, label: str, case: CaseRun, terminal_time_s: float,
           clip_time_s: float) -> LawFigures:
        at_t, joint = case.joint_errors_at(terminal_time_s).worst()
        residual, _ = case.worst_after(clip_time_s)
        torque = case.torque_figures()
        return cls(label, at_t, joint, residual, torque.peak_share, torque.step_share,
                   torque.saturated_share)

    def cells(self) -> tuple[str, ...]:
        def number(value: float, fmt: str) -> str:
            return format(value, fmt) if math.isfinite(value) else "n/a"

        return (self.label, f"{number(self.at_t_deg, '.3f')} ({self.at_t_joint})",
                number(self.residual_deg, ".3f"), number(100 * self.peak_share, ".1f"),
                number(100 * self.step_share, ".3f"), number(100 * self.saturated_share, ".2f"))


HEADER = ("law", "largest |e_i(T)|, deg", "max |e| after zeta T, deg", "peak |tau|, % of limit",
          "largest step, % of limit", "saturated, % of commands")


def _ratio_words(ours: float, theirs: float, what: str) -> str | None:
    if not (math.isfinite(ours) and math.isfinite(theirs)) or theirs <= 0:
        return None
    ratio = ours / theirs
    if abs(ratio - 1.0) <= SAME_WITHIN:
        return f"the same {what} ({ratio:.2f}x)"
    return f"{ratio:.2f}x the {what}"


def comparison(clipped: LawFigures, baseline: LawFigures) -> str:
    """What the clipped law gains or loses against ``baseline``, from the figures."""
    parts = [words for words in (
        _ratio_words(clipped.at_t_deg, baseline.at_t_deg, "error at T"),
        _ratio_words(clipped.residual_deg, baseline.residual_deg, "residual after zeta T"),
        _ratio_words(clipped.peak_share, baseline.peak_share, "peak torque"))
        if words is not None]
    if not parts:
        return f"against {baseline.label}: not measured"
    better = [clipped.at_t_deg < (1 - SAME_WITHIN) * baseline.at_t_deg,
              clipped.residual_deg < (1 - SAME_WITHIN) * baseline.residual_deg]
    verdict = ("it buys a smaller error" if any(better) else
               "it buys nothing in error here")
    saturated = (f"; {baseline.label} saturates {100 * baseline.saturated_share:.2f} % of "
                 "its commands" if baseline.saturated_share > 0 else "")
    return f"against {baseline.label}: the clipped law leaves {', '.join(parts)}: {verdict}" \
        f"{saturated}"


def baseline_cases(base, reference, model, argv: list[str]) -> list[tuple[str, CaseRun]]:
    """The baselines on ``base`` (the zero-mean scenario), each as ``ptc simulate`` runs it."""
    law = base.law
    cases = []
    for label, schedule, _ in BASELINES:
        changes = {"law": runs.variant(law, schedule=schedule)}
        flags = {"gain_schedule": schedule.value}
        if schedule is GainSchedule.UNCLIPPED:  # undefined at T: the run stops there
            changes["duration_s"] = law.terminal_time_s
            flags["duration"] = law.terminal_time_s
        cases.append((label, runs.offline_case(f"offline, {label}", runs.variant(
            base, **changes), reference, model, runs.with_flags(argv, **flags))))
    return cases


def baseline_table(clipped: CaseRun, cases: list[tuple[str, CaseRun]], terminal_time_s: float,
                   clip_time_s: float) -> Table:
    """The table and its sentences: the clipped law, then each baseline."""
    ours = LawFigures.of("clipped (the paper's)", clipped, terminal_time_s, clip_time_s)
    theirs = [LawFigures.of(label, case, terminal_time_s, clip_time_s) for label, case in cases]
    sentences = [comparison(ours, baseline) for baseline in theirs]
    sentences += [f"{label}: {what}; command: {case.command}"
                  for (label, _, what), (_, case) in zip(BASELINES, cases, strict=True)]
    return Table("Against the controllers it should beat (the zero-mean case)", HEADER,
                 [ours.cells(), *(figures.cells() for figures in theirs)], sentences)


def error_norm_figure(clipped: CaseRun, cases: list[tuple[str, CaseRun]], path: Path,
                      terminal_time_s: float, clip_time_s: float) -> Path:
    """|e(t)| (all joints' norm, deg, log scale) of the clipped law and each baseline."""
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(8, 4.5))
    # The clipped law last, dashed: it is the unclipped law before zeta T and the held-gain
    # PD after, so it lies on one of them everywhere.
    for label, case in [*cases, ("clipped (the paper's)", clipped)]:
        norm = np.degrees(np.linalg.norm(case.run.error, axis=1))
        clipped_law = case is clipped
        axis.semilogy(case.run.time_s, np.maximum(norm, 1e-4), label=label,
                      linewidth=1.0 if clipped_law else 1.4,
                      linestyle="--" if clipped_law else "-",
                      color="black" if clipped_law else None)
    for mark, name in ((clip_time_s, "zeta T"), (terminal_time_s, "T")):
        axis.axvline(mark, color="grey", linestyle="--", linewidth=0.8)
        axis.text(mark, axis.get_ylim()[1], f" {name}", va="top", fontsize=8)
    axis.set_xlabel("t, s")
    axis.set_ylabel("|e(t)|, deg (norm over the joints)")
    axis.set_title("The clipped law against its baselines, same scenario")
    axis.legend(fontsize=8)
    axis.grid(True, which="both", alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def torque_spectrum_figure(case: CaseRun, joint_index: int, start_s: float,
                           frequency_rad_s: float, path: Path) -> Path:
    """A joint's command torque amplitude spectrum after ``start_s``, D's frequency marked.

    Hann-windowed, the task's slow part (a cubic) removed: what Fig. 6's joint-7
    oscillation is made of.
    """
    import matplotlib.pyplot as plt

    after = case.run.time_s >= start_s - 1e-12
    t = case.run.time_s[after]
    tau = case.run.command_torque[after, joint_index]
    figure, axis = plt.subplots(figsize=(8, 4))
    if len(t) > 16:
        tau = tau - np.polyval(np.polyfit(t - t[0], tau, 3), t - t[0])  # the task's slow part
        window = np.hanning(len(t))
        spectrum = np.abs(np.fft.rfft(tau * window)) * 2.0 / window.sum()
        omega = 2.0 * np.pi * np.fft.rfftfreq(len(t), float(np.median(np.diff(t))))
        shown = omega <= 4.0 * frequency_rad_s
        axis.plot(omega[shown], spectrum[shown], linewidth=1.2)
    axis.axvline(frequency_rad_s, color="tab:red", linestyle="--", linewidth=0.9,
                 label=f"D's {frequency_rad_s:g} rad/s")
    axis.set_xlabel("omega, rad/s")
    axis.set_ylabel("amplitude, Nm")
    axis.set_title(f"{case.run.joint_names[joint_index]}'s command torque after zeta T: "
                   "amplitude spectrum")
    axis.legend(fontsize=8)
    axis.grid(True, alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
