"""Per-joint tracking and torque figures of a run: the numbers ``--json`` writes.

All errors are the true tracking error at every sample (eq. (8)), in degrees.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ptc_msgs_util.run_data import RunData

#: Default settling band: the paper's Sec. 6 claims residuals "< 0.2 deg after 2.5 s".
DEFAULT_SETTLING_BAND_DEG = 0.2
#: A command within this fraction of its limit counts as saturated.
SATURATION_TOLERANCE = 1e-6


def max_abs_after(time_s: np.ndarray, values: np.ndarray, start_s: float) -> list[float | None]:
    """Per column, max |value| over the samples at or after ``start_s`` (None: no sample)."""
    mask = time_s >= start_s
    if not mask.any():
        return [None] * values.shape[1]
    return [float(v) for v in np.abs(values[mask]).max(axis=0)]


def error_norm_at(run: RunData, t_s: float) -> float:
    """|q - q_r| over the joints at the first sample at or after ``t_s``, rad (NaN if none)."""
    index = int(np.searchsorted(run.time_s, t_s - 1e-12))
    if index >= run.num_samples:
        return math.nan
    return float(np.linalg.norm(run.error[index]))


def largest_finite(values) -> float:
    """The largest finite value of ``values`` (None, NaN skipped); NaN if there is none."""
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    return max(finite) if finite else math.nan


def settling_times(time_s: np.ndarray, error_deg: np.ndarray, band_deg: float
                   ) -> list[float | None]:
    """Per joint, the first time after which |e| stays inside ``band_deg`` (None if never)."""
    result: list[float | None] = []
    outside = np.abs(error_deg) > band_deg
    for j in range(error_deg.shape[1]):
        indices = np.flatnonzero(outside[:, j])
        if indices.size == 0:
            result.append(float(time_s[0]))
        elif indices[-1] == time_s.size - 1:
            result.append(None)
        else:
            result.append(float(time_s[indices[-1] + 1]))
    return result


def law_times(run: RunData) -> tuple[float, float]:
    """T and zeta T of the run's law, s, with the recorded mid-run changes of T and zeta.

    With T(t) and zeta(t) piecewise constant (``run.params["law"]`` at the task start, then
    ``run.params["law_changes"]``), the gain is clipped (46) from the first t with
    t >= zeta(t) T(t), and the prescribed time is reached at the first t with t >= T(t).
    Without changes these are zeta T and T.
    """
    law = run.params["law"]
    changes = [change for change in run.params.get("law_changes", ())
               if change["name"] in ("terminal_time_s", "zeta") and change["time_s"] > 0.0]
    segments = [(0.0, dict(law))]
    for change in sorted(changes, key=lambda change: change["time_s"]):
        segments.append((change["time_s"], {**segments[-1][1], change["name"]: change["value"]}))

    def first_time(at: Callable[[dict], float]) -> float:
        for index, (start, values) in enumerate(segments):
            candidate = max(start, at(values))
            end = segments[index + 1][0] if index + 1 < len(segments) else math.inf
            if candidate < end:
                return candidate
        return math.inf  # unreachable: the last segment never ends

    return (first_time(lambda values: values["terminal_time_s"]),
            first_time(lambda values: values["zeta"] * values["terminal_time_s"]))


@dataclass(frozen=True)
class TrackingSummary:
    """The per-joint figures of one run (lists in joint order; errors in deg, torques in Nm).

    Attributes:
        joints: the arm's joints.
        params: the run's law parameters and scenario, as recorded.
        duration_s: first to last sample, s.
        samples: number of samples.
        max_abs_error_after_zeta_t_deg: max |e| from zeta T on (None: the run ends before).
        max_abs_error_after_t_deg: max |e| from T on (None: the run ends before).
        settling_time_s: first time after which |e| stays inside the band (None: never).
        settling_band_deg: that band.
        peak_abs_torque_nm: max |tau| commanded.
        torque_limit_nm: the limits.
        saturated_fraction: share of commands at the limit.
        max_torque_step_nm: max |tau(k+1) - tau(k)|: chattering shows here.
        carry_intervals_s: [start, end] task times while the gripper held the object
            (empty: it never did, or the run has no gripper record).
        max_abs_error_carrying_deg, peak_abs_torque_carrying_nm: max |e| and max |tau|
            over those samples (None without them).
    """

    joints: list[str]
    params: dict
    duration_s: float
    samples: int
    max_abs_error_after_zeta_t_deg: list[float | None]
    max_abs_error_after_t_deg: list[float | None]
    settling_time_s: list[float | None]
    settling_band_deg: float
    peak_abs_torque_nm: list[float]
    torque_limit_nm: list[float]
    saturated_fraction: list[float]
    max_torque_step_nm: list[float]
    carry_intervals_s: list[list[float]] = dataclasses.field(default_factory=list)
    max_abs_error_carrying_deg: list[float] | None = None
    peak_abs_torque_carrying_nm: list[float] | None = None

    def to_dict(self) -> dict:
        """The JSON form (``ptc simulate --json``, ``ptc analyze --json``)."""
        return {
            "joints": self.joints, "params": self.params, "duration_s": self.duration_s,
            "samples": self.samples,
            "max_abs_error_deg": {"after_zeta_T": self.max_abs_error_after_zeta_t_deg,
                                  "after_T": self.max_abs_error_after_t_deg},
            "settling_time_s": self.settling_time_s,
            "settling_band_deg": self.settling_band_deg,
            "peak_abs_torque_nm": self.peak_abs_torque_nm,
            "torque_limit_nm": self.torque_limit_nm,
            "saturated_fraction": self.saturated_fraction,
            "max_torque_step_nm": self.max_torque_step_nm,
            "carrying": {"intervals_s": self.carry_intervals_s,
                         "max_abs_error_deg": self.max_abs_error_carrying_deg,
                         "peak_abs_torque_nm": self.peak_abs_torque_carrying_nm},
        }


def intervals(time_s: np.ndarray, flags: np.ndarray) -> list[list[float]]:
    """[first, last] times of each run of True samples in ``flags``."""
    padded = np.concatenate([[False], np.asarray(flags, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [[float(time_s[start]), float(time_s[end - 1])]
            for start, end in zip(edges[::2], edges[1::2], strict=True)]


def _carrying_figures(run: RunData, error_deg: np.ndarray, torque: np.ndarray
                      ) -> tuple[list[list[float]], list[float] | None, list[float] | None]:
    if run.carrying is None or not run.carrying.any():
        return [], None, None
    held = run.carrying
    torque_held = torque[held & ~np.isnan(torque).any(axis=1)]
    peak = [float(x) for x in np.abs(torque_held).max(axis=0)] if torque_held.size else None
    return (intervals(run.time_s, held),
            [float(x) for x in np.abs(error_deg[held]).max(axis=0)], peak)


def summarize(run: RunData, terminal_time_s: float, clip_time_s: float,
              settling_band_deg: float = DEFAULT_SETTLING_BAND_DEG) -> TrackingSummary:
    """The per-joint figures of one run.

    Args:
        run: the aligned series.
        terminal_time_s: T of the law; errors after T are reported separately.
        clip_time_s: zeta T, where the clipped gain stops growing.
        settling_band_deg: band of the settling time.
    """
    error_deg = np.degrees(run.error)
    torque = run.command_torque
    valid = ~np.isnan(torque).any(axis=1)
    torque_valid = torque[valid]
    limit = run.torque_limit_nm
    if torque_valid.size:
        peak = np.abs(torque_valid).max(axis=0)
        saturated = (np.abs(torque_valid) >= limit * (1.0 - SATURATION_TOLERANCE)).mean(axis=0)
        steps = np.abs(np.diff(torque_valid, axis=0))
        max_step = steps.max(axis=0) if steps.size else np.zeros(limit.size)
    else:
        peak = saturated = max_step = np.full(limit.size, math.nan)
    return TrackingSummary(
        joints=list(run.joint_names),
        params=run.params,
        duration_s=float(run.time_s[-1] - run.time_s[0]) if run.num_samples else 0.0,
        samples=run.num_samples,
        max_abs_error_after_zeta_t_deg=max_abs_after(run.time_s, error_deg, clip_time_s),
        max_abs_error_after_t_deg=max_abs_after(run.time_s, error_deg, terminal_time_s),
        settling_time_s=settling_times(run.time_s, error_deg, settling_band_deg),
        settling_band_deg=settling_band_deg,
        peak_abs_torque_nm=[float(x) for x in peak],
        torque_limit_nm=[float(x) for x in limit],
        saturated_fraction=[float(x) for x in saturated],
        max_torque_step_nm=[float(x) for x in max_step],
        **dict(zip(("carry_intervals_s", "max_abs_error_carrying_deg",
                    "peak_abs_torque_carrying_nm"),
                   _carrying_figures(run, error_deg, torque), strict=True)),
    )


def format_table(summary: TrackingSummary) -> str:
    """The per-joint table printed by ``ptc simulate``, ``ptc analyze`` and ``ptc demo``."""
    header = (f"{'joint':<10} {'max|e| >=zT':>12} {'max|e| >=T':>11} {'settle':>8} "
              f"{'peak|tau|':>10} {'limit':>6} {'sat %':>6} {'max dtau':>9}")
    lines = [header, "-" * len(header)]

    def number(value: float | None, fmt: str) -> str:
        return "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) \
            else format(value, fmt)

    for j, name in enumerate(summary.joints):
        lines.append(
            f"{name:<10} "
            f"{number(summary.max_abs_error_after_zeta_t_deg[j], '.4f'):>12} "
            f"{number(summary.max_abs_error_after_t_deg[j], '.4f'):>11} "
            f"{number(summary.settling_time_s[j], '.3f'):>8} "
            f"{number(summary.peak_abs_torque_nm[j], '.2f'):>10} "
            f"{summary.torque_limit_nm[j]:>6.0f} "
            f"{number(100.0 * summary.saturated_fraction[j], '.2f'):>6} "
            f"{number(summary.max_torque_step_nm[j], '.3f'):>9}"
        )
    lines.append(f"errors in deg; settle = time after which |e| < {summary.settling_band_deg} deg;"
                 " torques in Nm")
    if summary.max_abs_error_carrying_deg is not None:
        spans = ", ".join(f"{start:.2f}-{end:.2f} s" for start, end in summary.carry_intervals_s)
        lines.append(f"carrying the object ({spans}): max|e| deg / peak|tau| Nm per joint")
        peaks = summary.peak_abs_torque_carrying_nm or [math.nan] * len(summary.joints)
        lines += [f"  {name:<10} {error:>8.4f} {peak:>8.2f}" for name, error, peak in
                  zip(summary.joints, summary.max_abs_error_carrying_deg, peaks, strict=True)]
    return "\n".join(lines)


class RunningSummary:
    """The per-joint figures of :func:`summarize`, kept up to date one sample at a time.

    For a controller's live status: a few numpy operations per sample.
    """

    def __init__(self, torque_limit_nm: np.ndarray, terminal_time_s: float,
                 clip_time_s: float) -> None:
        self._limit = np.asarray(torque_limit_nm, dtype=float)
        self._terminal = terminal_time_s
        self._clip = clip_time_s
        joints = self._limit.size
        self._after_clip = np.zeros(joints)
        self._after_terminal = np.zeros(joints)
        self._peak_torque = np.zeros(joints)
        self._saturated = np.zeros(joints, dtype=np.int64)
        self._samples = 0
        self._reached = {"clip": False, "terminal": False}
        self._window_error = 0.0

    def update(self, t_s: float, error_rad: np.ndarray, torque_nm: np.ndarray) -> None:
        magnitude = np.abs(error_rad)
        if t_s >= self._clip:
            self._reached["clip"] = True
            np.maximum(self._after_clip, magnitude, out=self._after_clip)
            if t_s >= self._terminal:
                self._reached["terminal"] = True
                np.maximum(self._after_terminal, magnitude, out=self._after_terminal)
        torque = np.abs(torque_nm)
        np.maximum(self._peak_torque, torque, out=self._peak_torque)
        self._saturated += torque >= self._limit * (1.0 - SATURATION_TOLERANCE)
        self._samples += 1
        self._window_error = max(self._window_error, float(magnitude.max()))

    def snapshot(self) -> dict:
        """The figures so far (errors in deg); resets the window's max |error|."""
        window, self._window_error = self._window_error, 0.0
        samples = max(self._samples, 1)
        return {
            "samples": self._samples,
            "max_abs_error_deg": {  # None: the run has not reached that time (as summarize)
                "after_zeta_T": np.degrees(self._after_clip).tolist()
                if self._reached["clip"] else [None] * self._limit.size,
                "after_T": np.degrees(self._after_terminal).tolist()
                if self._reached["terminal"] else [None] * self._limit.size},
            "peak_abs_torque_nm": self._peak_torque.tolist(),
            "saturated_fraction": (self._saturated / samples).tolist(),
            "window_max_abs_error_deg": math.degrees(window),
        }
