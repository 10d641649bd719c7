r"""Checks a reviewer of the paper asks for: Table 1 vs the URDF, the 2.78, joint 7's torque.

Pure functions of a run's series (:class:`~ptc_msgs_util.run_data.RunData`) or of the arm
model: numbers in, a frozen dataclass out with the numbers and a one-line description
computed from them.  A NaN, an empty or too short series gives ``measured = False`` and a
"not measured" description, never a pass.

- :func:`dh_check` (from :mod:`.dh`): Table 1's DH parameters against the URDF's geometry.
- :func:`mu1_peak`: the largest mu1 of a run against the law's (46) and the paper's 2.78.
  The paper's words (Sec. 6): "Note that mu1_bar^2, which is employed in lieu of mu1^2 in
  (42), which would without clipping go to infinity, is as low as 2.78."  So 2.78 is the
  *square* of the clipped gain, mu = mu1^2 (13) at its bound mu1_bar = 1 / (1 - zeta) (45):
  (1 / 0.6)^2 = 2.7778 for zeta = 0.4; mu1 itself peaks at 1.6667, from t = zeta T = 2.4 s.
- :func:`torque_spectrum_at`: a joint's torque at the disturbance's frequency.  The paper's
  words (Sec. 6, about Fig. 6): "oscillation can be observed throughout the procedure, which
  is most noticeable in joint 7.  Both the peak-to-peak difference in this observed
  oscillation, as well as its frequency closely match that of the applied torque
  disturbance D(t) = 0.1 sin(5t)".  After zeta T the law is a PD with constant gains,
  Kd = K mu1_bar^2, Kp = Kd (alpha + 2 mu1_bar / T), K = k + theta + eta (psi = 1).  With an
  exact model the error obeys e'' + Kd e' + Kp e = -M^-1 D, so the PD part of the torque
  passes D through the scalar H(s) = (Kd s + Kp) / (s^2 + Kd s + Kp) on every joint alike
  (|H(5j)| = 1.11: 0.111 Nm, ``pd_amplitude_nm``).  But the law's G_hat(q) and F_hat(dq)
  follow the oscillation D causes in q and dq, adding -(dG/dq + B s) H0(s) M^-1 D,
  H0 = 1 / (s^2 + Kd s + Kp), B the URDF's viscous damping: on the wrist, where M^-1 D is
  large, the friction compensation B de/dt cancels part of H D (``expected_amplitude_nm``,
  this linearisation at the window's configurations; Coriolis terms left out).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ptc_bringup.errors import PaperCheckError
from ptc_bringup.paper.dh import (
    DH_QUOTE,
    DH_WHERE,
    PAPER_TABLE_1,
    DHCheck,
    DHJoint,
    DHRow,
    dh_check,
)
from ptc_msgs_util.arm_model import ArmModel

#: The checks, one entry for all three (the DH check lives in :mod:`.dh`).
__all__ = ["DH_QUOTE", "DH_WHERE", "PAPER_TABLE_1", "DHCheck", "DHJoint", "DHRow", "Mu1Peak",
           "TorqueSpectrum", "dh_check", "mu1_peak", "torque_spectrum_at"]

#: The paper's Sec. 6 parameters (T = 6, k + theta = 5, eta = 0.005, alpha = 2, zeta = 0.4),
#: by the names the runs record them under (``params["law"]``).
PAPER_LAW = {"terminal_time_s": 6.0, "k_plus_theta": 5.0, "eta": 0.005, "alpha": 2.0,
             "zeta": 0.4, "gain_schedule": "clipped"}
#: The paper's number and what it is.
PAPER_MU_BAR_SQUARED = 2.78
MU1_WHERE = "Sec. 6 (parameters), eqs. (13), (45), (46)"
MU1_QUOTE = ("Note that mu1_bar^2, which is employed in lieu of mu1^2 in (42), which would "
             "without clipping go to infinity, is as low as 2.78.")
#: D(t) = 0.1 sin(5 t), Nm, rad/s (Sec. 6).
PAPER_DISTURBANCE_AMPLITUDE_NM = 0.1
PAPER_DISTURBANCE_FREQUENCY_RAD_S = 5.0
TORQUE_WHERE = "Sec. 6, Fig. 6"
TORQUE_QUOTE = ("oscillation can be observed throughout the procedure, which is most "
                "noticeable in joint 7. Both the peak-to-peak difference in this observed "
                "oscillation, as well as its frequency closely match that of the applied "
                "torque disturbance D(t) = 0.1 sin(5t)")
#: The comparison frequencies of :func:`torque_spectrum_at`, as multiples of the one judged.
NEIGHBOUR_FACTORS = (0.5, 1.5, 2.0)
#: A window must hold this many periods of the frequency judged.
MIN_PERIODS = 2.0


def _law(run) -> tuple[dict, bool]:
    """The run's recorded law parameters (the paper's where it records none), and which."""
    recorded = run.params.get("law") if isinstance(run.params, Mapping) else None
    if isinstance(recorded, Mapping) and all(k in recorded for k in ("terminal_time_s",
                                                                     "zeta")):
        return {**PAPER_LAW, **recorded}, True
    return dict(PAPER_LAW), False


def clipped_mu1(t_s: float, law: Mapping) -> float:
    """mu1(t) of (46) (clipped), (9) (unclipped, inf from T on) or 1 (fixed), from ``law``."""
    period, zeta = float(law["terminal_time_s"]), float(law["zeta"])
    schedule = law.get("gain_schedule", "clipped")
    if schedule == "fixed":
        return 1.0
    if schedule == "unclipped":
        return period / (period - t_s) if t_s < period else math.inf
    return period / (period - min(t_s, zeta * period))


@dataclass(frozen=True)
class Mu1Peak:
    """The run's largest mu1 against the law's and the paper's.

    Attributes:
        peak_mu1: the largest recorded mu1; ``peak_mu`` its square (the gain of (42)).
        peak_time_s: when the run first reached it.
        analytic_mu1: mu1 of (46) at the run's last answered instant (its largest: mu1 only
            grows), with the run's T and zeta; ``analytic_mu`` its square.
        mu1_bar: the bound 1 / (1 - zeta) (45); ``clip_time_s`` zeta T, when it is reached.
        paper_value: the paper's 2.78, which is mu1_bar^2 (see the module).
        law_recorded: False: the run records no law, the paper's T and zeta were used.
        rounds_to_paper: peak_mu at the paper's two decimals equals its number.
    """

    peak_mu1: float
    peak_mu: float
    peak_time_s: float
    analytic_mu1: float
    analytic_mu: float
    mu1_bar: float
    clip_time_s: float
    paper_value: float
    law_recorded: bool
    rounds_to_paper: bool
    measured: bool
    description: str

    @property
    def difference_to_analytic(self) -> float:
        """peak_mu1 - analytic_mu1 (NaN: not measured)."""
        return self.peak_mu1 - self.analytic_mu1


def mu1_peak(run, paper_value: float = PAPER_MU_BAR_SQUARED) -> Mu1Peak:
    """The largest mu1 of ``run`` (its ``mu1`` diagnostic) against (46) and the paper."""
    law, recorded = _law(run)
    period, zeta = float(law["terminal_time_s"]), float(law["zeta"])
    mu1_bar = 1.0 / (1.0 - zeta)
    mu1 = np.asarray(run.mu1, dtype=float)
    time_s = np.asarray(run.time_s, dtype=float)
    finite = np.isfinite(mu1) & np.isfinite(time_s) if mu1.shape == time_s.shape else \
        np.zeros(0, dtype=bool)
    source = "" if recorded else " (the run records no law: the paper's T, zeta)"
    if not finite.any():
        return Mu1Peak(math.nan, math.nan, math.nan, math.nan, math.nan, mu1_bar,
                       zeta * period, paper_value, recorded, False, False,
                       f"not measured: the run reports no finite mu1 in {mu1.size} samples; "
                       f"(45) bounds it by {mu1_bar:.4f}, mu1_bar^2 = {mu1_bar ** 2:.4f} "
                       f"vs the paper's {paper_value:g}{source}")
    peak = float(mu1[finite].max())
    first = int(np.flatnonzero(finite & (mu1 >= peak))[0])
    last_time = float(time_s[finite][-1])
    analytic = clipped_mu1(last_time, law)
    rounds = round(peak * peak, 2) == round(paper_value, 2)
    description = (
        f"mu1 peaks at {peak:.4f} (mu1^2 = {peak * peak:.4f}) from t = {time_s[first]:.3f} s; "
        f"(46) gives {analytic:.4f} (mu1^2 = {analytic * analytic:.4f}) by t = "
        f"{last_time:.3f} s, bound 1/(1 - zeta) = {mu1_bar:.4f} from zeta T = "
        f"{zeta * period:.3f} s; the paper's {paper_value:g} is mu1_bar^2 = "
        f"{mu1_bar ** 2:.4f}, the run's mu1^2 {'rounds' if rounds else 'does not round'} "
        f"to it (difference {peak * peak - paper_value:+.4f}){source}")
    return Mu1Peak(peak, peak * peak, float(time_s[first]), analytic, analytic * analytic,
                   mu1_bar, zeta * period, paper_value, recorded, rounds, True, description)


@dataclass(frozen=True)
class TorqueSpectrum:
    """A joint's torque at one frequency over a window, and the comparisons.

    Attributes:
        joint: the paper's joint number (1..7); ``joint_name`` the run's name for it.
        series: "command" (the law's tau, what Fig. 6 plots) or "applied"; "... - baseline"
            when a run without the disturbance was subtracted.
        frequency_rad_s: the frequency judged; window_start_s, window_end_s, samples: the
            window and its finite samples.
        amplitude_nm: the sinusoid's amplitude there, Nm (see :func:`torque_spectrum_at`).
        neighbour_frequencies_rad_s, neighbour_amplitudes_nm: the same at the comparison
            frequencies (fitted together with it).
        ac_rms_nm: RMS of the torque minus its slow trend (everything that oscillates),
            with the fit's Hann weights.
        sinusoid_share: amplitude / sqrt(2) / ac_rms: the share of the AC RMS it carries.
        disturbance_amplitude_nm: the run's recorded D amplitude (NaN: none recorded).
        pd_amplitude_nm: |H(j w)| times it (module docstring); expected_amplitude_nm: the
            linearised closed loop's, with the gravity and friction compensation.  Both NaN
            unless the window is after zeta T of a clipped (or a fixed) law and w is D's.
    """

    joint: int
    joint_name: str
    series: str
    frequency_rad_s: float
    window_start_s: float
    window_end_s: float
    samples: int
    amplitude_nm: float
    neighbour_frequencies_rad_s: tuple[float, ...]
    neighbour_amplitudes_nm: tuple[float, ...]
    ac_rms_nm: float
    sinusoid_share: float
    disturbance_amplitude_nm: float
    pd_amplitude_nm: float
    expected_amplitude_nm: float
    measured: bool
    description: str

    @property
    def peak_to_peak_nm(self) -> float:
        return 2.0 * self.amplitude_nm


def pd_gains(law: Mapping, mu1: float) -> tuple[float, float]:
    """(Kd, Kp) of the law at a constant mu1 (module docstring), 1/s and 1/s^2."""
    kd = (float(law["k_plus_theta"]) + float(law["eta"])) * mu1 * mu1  # psi = 1 at rest
    return kd, kd * (float(law["alpha"]) + 2.0 * mu1 / float(law["terminal_time_s"]))


def pd_transfer_gain(frequency_rad_s: float, law: Mapping, mu1: float) -> float:
    """|H(j w)|: D to the PD part of the law's torque (module docstring)."""
    kd, kp = pd_gains(law, mu1)
    s = 1j * frequency_rad_s
    return float(abs((kd * s + kp) / (s * s + kd * s + kp)))


def linearised_amplitudes(model, positions: np.ndarray, amplitude_nm: float,
                          frequency_rad_s: float, law: Mapping, mu1: float) -> np.ndarray:
    """Mean |tau_D| per joint of [H I - (dG/dq + B s) H0 M^-1] D over ``positions``, Nm."""
    kd, kp = pd_gains(law, mu1)
    s = 1j * frequency_rad_s
    h0 = 1.0 / (s * s + kd * s + kp)
    d = np.full(model.nv, amplitude_nm)
    data = model.new_data()
    stiffness = [pin.computeGeneralizedGravityDerivatives(model.pin_model, data, q)
                 + s * np.diag(model.viscous_friction) for q in positions]
    return np.mean([np.abs((kd * s + kp) * h0 * d - k @ (h0 * np.linalg.solve(
        model.mass_matrix(q), d))) for q, k in zip(positions, stiffness, strict=True)], axis=0)


def _joint_index(run, joint: int | str) -> int:
    if isinstance(joint, str):
        if joint not in run.joint_names:
            raise PaperCheckError(f"the run has no joint {joint!r}: {run.joint_names}")
        return run.joint_names.index(joint)
    if not 1 <= joint <= len(run.joint_names):
        raise PaperCheckError(f"joint numbers are 1..{len(run.joint_names)} (the paper's), "
                         f"got {joint}")
    return joint - 1


def _fit(t: np.ndarray, y: np.ndarray, frequencies: list[float], degree: int):
    """Sinusoids' amplitudes at ``frequencies`` over a polynomial trend; RMS minus the trend.

    Least squares weighted by a Hann window (its low side lobes keep the task's own torque
    at other frequencies out of the amplitude); the RMS with the same weights, so a pure
    sinusoid's amplitude / sqrt(2) is its RMS.
    """
    x = 2.0 * (t - t[0]) / (t[-1] - t[0]) - 1.0
    hann = 0.5 * (1.0 + np.cos(np.pi * x))
    root = np.sqrt(hann)
    trend = np.polynomial.legendre.legvander(x, degree)
    waves = [f(w * t) for w in frequencies for f in (np.cos, np.sin)]
    design = np.column_stack([trend, *waves])
    coefficients = np.linalg.lstsq(design * root[:, None], y * root, rcond=None)[0]
    pairs = coefficients[degree + 1:].reshape(-1, 2)
    detrended = y - trend @ np.linalg.lstsq(trend * root[:, None], y * root, rcond=None)[0]
    rms = math.sqrt(float(hann @ detrended ** 2 / hann.sum()))
    return np.hypot(pairs[:, 0], pairs[:, 1]), rms


def _disturbance(run) -> tuple[float, float]:
    """The run's recorded D amplitude and frequency (NaN: none recorded)."""
    recorded = run.params.get("disturbance") if isinstance(run.params, Mapping) else None
    if not isinstance(recorded, Mapping):
        return math.nan, math.nan
    return (float(recorded.get("amplitude_nm", math.nan)),
            float(recorded.get("frequency_rad_s", math.nan)))


def _torque(run, series: str, index: int) -> np.ndarray:
    torque = np.asarray(run.command_torque if series == "command" else run.applied_torque,
                        dtype=float)
    ok = torque.ndim == 2 and torque.shape[0] == np.asarray(run.time_s).size
    return torque[:, index] if ok else np.full(np.asarray(run.time_s).size, np.nan)


def torque_spectrum_at(run, joint: int | str = 7,
                       frequency_rad_s: float = PAPER_DISTURBANCE_FREQUENCY_RAD_S, *,
                       start_s: float | None = None, end_s: float | None = None,
                       series: str = "command", baseline=None, model=None,
                       neighbour_factors: tuple[float, ...] = NEIGHBOUR_FACTORS,
                       detrend_degree: int = 3) -> TorqueSpectrum:
    """The amplitude of a joint's torque at ``frequency_rad_s`` over a window.

    A least-squares fit over the window (Hann-weighted) of a degree-``detrend_degree``
    polynomial (the torque that follows the task's slow motion) plus sinusoids at the
    frequency and at ``neighbour_factors`` times it (those nearer than one DFT bin,
    2 pi / window, are dropped).

    Args:
        run: the run (:class:`~ptc_msgs_util.run_data.RunData`).
        joint: the paper's joint number (1..7) or the run's joint name.
        frequency_rad_s: the frequency judged (the paper's D: 5 rad/s).
        start_s: the window's start; default zeta T of the run's law (the gain is constant
            from there), the paper's 2.4 s if the run records none.
        end_s: the window's end; default the run's end.
        series: "command" (the law's torque) or "applied" (the robot's).
        baseline: a run on the same ticks without the disturbance, subtracted (the part
            of the torque D causes); None: the run's torque itself.
        model: the :class:`~ptc_msgs_util.arm_model.ArmModel` of the expected amplitude
            (None: the default URDF's, loaded only when the expectation applies).
        neighbour_factors: the comparison frequencies, as multiples of ``frequency_rad_s``.
        detrend_degree: the degree of the trend fitted with the sinusoids.
    """
    index = _joint_index(run, joint)
    if series not in ("command", "applied"):
        raise PaperCheckError(f"series is 'command' or 'applied', got {series!r}")
    law, recorded = _law(run)
    clip_s = float(law["zeta"]) * float(law["terminal_time_s"])
    start = clip_s if start_s is None else float(start_s)
    time_s = np.asarray(run.time_s, dtype=float)
    end = (float(time_s[-1]) if time_s.size else math.nan) if end_s is None else float(end_s)
    column = _torque(run, series, index)
    label = series
    if baseline is not None:
        label = f"{series} - baseline"
        other = np.asarray(baseline.time_s, dtype=float)
        same = other.shape == time_s.shape and np.allclose(other, time_s, atol=1e-9)
        column = column - _torque(baseline, series, index) if same else column * np.nan
    d_amplitude, d_frequency = _disturbance(run)
    keep = ((time_s >= start - 1e-9) & (time_s <= end + 1e-9) & np.isfinite(time_s)
            & np.isfinite(column))
    t, y = time_s[keep], column[keep]
    name = run.joint_names[index]
    span = float(t[-1] - t[0]) if t.size else 0.0
    frequencies = [frequency_rad_s] + [
        frequency_rad_s * f for f in neighbour_factors
        if span and abs(frequency_rad_s * (f - 1.0)) >= 2.0 * math.pi / span]
    head = f"joint {index + 1} ({name}) {label} torque"
    if not (frequency_rad_s > 0 and math.isfinite(frequency_rad_s)) \
            or t.size <= detrend_degree + 1 + 2 * len(frequencies) \
            or span * frequency_rad_s < MIN_PERIODS * 2.0 * math.pi:
        return TorqueSpectrum(index + 1, name, label, frequency_rad_s, start, end,
                              int(t.size), math.nan, (), (), math.nan, math.nan, d_amplitude,
                              math.nan, math.nan, False,
                              f"not measured: {head} has {t.size} finite samples over "
                              f"{span:.3f} s in [{start:.3f}, {end:.3f}] s, fewer than "
                              f"{MIN_PERIODS:g} periods of {frequency_rad_s:g} rad/s")
    amplitudes, ac_rms = _fit(t, y, frequencies, detrend_degree)
    share = float(amplitudes[0] / math.sqrt(2.0) / ac_rms) if ac_rms > 0 else math.nan
    schedule = law.get("gain_schedule", "clipped")
    pd_amplitude = expected = math.nan
    if math.isclose(frequency_rad_s, d_frequency) and np.isfinite(d_amplitude) and (
            schedule == "fixed" or (schedule == "clipped" and start >= clip_s - 1e-9)):
        mu1 = clipped_mu1(start, law)
        pd_amplitude = abs(d_amplitude) * pd_transfer_gain(frequency_rad_s, law, mu1)
        model = ArmModel() if model is None else model
        positions = np.asarray(run.position, dtype=float)[keep]
        step = max(1, positions.shape[0] // 100)
        expected = float(linearised_amplitudes(model, positions[::step], abs(d_amplitude),
                                               frequency_rad_s, law, mu1)[index])
    neighbours = ", ".join(f"{w:g}: {a:.4f}" for w, a in zip(frequencies[1:], amplitudes[1:],
                                                                 strict=True))
    description = (
        f"{head} over [{t[0]:.2f}, {t[-1]:.2f}] s: {amplitudes[0]:.4f} Nm at "
        f"{frequency_rad_s:g} rad/s (peak-to-peak {2 * amplitudes[0]:.4f}); recorded D "
        f"{d_amplitude:g} Nm at {d_frequency:g} rad/s, of which the clipped PD passes "
        f"{pd_amplitude:.4f} Nm and the linearised loop {expected:.4f} Nm; neighbours "
        f"(rad/s: Nm) {neighbours or 'none'}; it carries {100 * share:.0f} % of the AC RMS "
        f"{ac_rms:.4f} Nm"
        + ("" if recorded else " (the run records no law: window from the paper's zeta T)"))
    return TorqueSpectrum(index + 1, name, label, frequency_rad_s, float(t[0]), float(t[-1]),
                          int(t.size), float(amplitudes[0]), tuple(frequencies[1:]),
                          tuple(float(a) for a in amplitudes[1:]), ac_rms, share,
                          d_amplitude, pd_amplitude, expected, True, description)
