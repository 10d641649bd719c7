"""Figures like the paper's (Figs. 3-6 and mu1) from one or several runs.

Every figure overlays the given runs, with a legend by ``RunData.label``; the reference is
the one of the first run.  Angles are drawn in degrees, torques in Nm, paths in m.  Figures
are rendered with the non-interactive Agg backend and closed once saved.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ptc_msgs_util.arm_model import ArmModel  # noqa: E402
from ptc_msgs_util.metrics import intervals
from ptc_msgs_util.run_data import RunData  # noqa: E402

#: Resolution of the saved figures.
DPI = 120
#: Sampling step of the end-effector path (forward kinematics is per sample).
PATH_STEP_S = 0.02
#: Spacing of the reference circles of Fig. 3, as in the paper.
REFERENCE_MARKER_STEP_S = 1.0
#: Floor of |error| on the log plot, deg (avoids log(0)).
LOG_ERROR_FLOOR_DEG = 1e-6
_REFERENCE_STYLE = {"color": "k", "linestyle": "--", "linewidth": 1.0}


def _every(time_s: np.ndarray, step_s: float) -> np.ndarray:
    """Indices of the samples at least ``step_s`` apart, the first one included."""
    if time_s.size == 0:
        return np.zeros(0, dtype=int)
    slots = np.floor((time_s - time_s[0]) / step_s)
    return np.flatnonzero(np.r_[True, np.diff(slots) > 0])


def _mark_times(ax, terminal_time_s: float | None, clip_time_s: float | None) -> None:
    """Vertical dotted lines at T and zeta*T, labelled at the top of the axes."""
    for value, name, color in ((terminal_time_s, "T", "tab:gray"),
                               (clip_time_s, "ζT", "tab:purple")):
        if value is not None:
            ax.axvline(value, color=color, linestyle=":", linewidth=1.0)
            ax.text(value, 0.97, f" {name}", color=color, transform=ax.get_xaxis_transform(),
                    va="top", ha="left", fontsize=9, fontweight="bold",
                    bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.7, "pad": 1})


def _shade_carrying(ax, run: RunData) -> None:
    """Shade the intervals where the gripper held the object (first run's)."""
    if run.carrying is None:
        return
    for index, (start, end) in enumerate(intervals(run.time_s, run.carrying)):
        ax.axvspan(start, end, color="tab:orange", alpha=0.12, linewidth=0,
                   label="carrying" if index == 0 else None)


def _joint_grid(runs: list[RunData], title: str, ylabel: str, draw, path: Path,
                terminal_time_s: float | None, clip_time_s: float | None,
                logy: bool = False) -> Path:
    """A 4x2 grid with one subplot per joint (the 8th holds the legend), saved to ``path``.

    Args:
        runs: the runs overlaid.
        title: the figure's title.
        ylabel: the y axis label.
        draw: ``draw(ax, j)`` plots joint ``j`` of every run on ``ax``, with labels.
        path: the PNG written.
        terminal_time_s: T, drawn as a vertical line (None: none).
        clip_time_s: zeta T, drawn as a vertical line (None: none).
        logy: a logarithmic y axis.
    """
    fig, axes = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    flat = axes.ravel()
    for j, name in enumerate(runs[0].joint_names):
        ax = flat[j]
        draw(ax, j)
        _shade_carrying(ax, runs[0])
        _mark_times(ax, terminal_time_s, clip_time_s)
        if logy:
            ax.set_yscale("log")
        ax.set_title(name, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    for ax in flat[len(runs[0].joint_names):]:
        ax.axis("off")
    handles, labels = flat[0].get_legend_handles_labels()
    flat[-1].legend(handles, labels, loc="center")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
        ax.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(title)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    """Save ``fig`` to ``path`` and close it."""
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _finite_plot(ax, time_s: np.ndarray, values: np.ndarray, **style) -> None:
    """Plot ``values`` against time, skipping NaN samples."""
    mask = np.isfinite(values)
    ax.plot(time_s[mask], values[mask], **style)


def _end_effector_figure(runs: list[RunData], model: ArmModel, path: Path) -> Path:
    """Fig. 3: 3-D end-effector path of every run and of the reference."""
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    ref = runs[0]
    ref_line = model.end_effector_path(ref.reference_position[_every(ref.time_s, PATH_STEP_S)])
    ref_dots = model.end_effector_path(
        ref.reference_position[_every(ref.time_s, REFERENCE_MARKER_STEP_S)])
    ax.plot(*ref_line.T, color="k", linewidth=0.6)
    ax.plot(*ref_dots.T, "o", color="k", mfc="none", label="reference")
    for run in runs:
        q = run.position[_every(run.time_s, PATH_STEP_S)]
        xyz = model.end_effector_path(q[np.isfinite(q).all(axis=1)])
        ax.plot(*xyz.T, linewidth=1.5, label=run.label)
        if len(xyz):
            ax.scatter(*xyz[0], marker="^", s=30)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_aspect("equal")
    ax.set_title("End-effector path (start: triangle)")
    ax.legend()
    return _save(fig, path)


def _mu1_figure(runs: list[RunData], path: Path, terminal_time_s: float | None,
                clip_time_s: float | None) -> Path:
    """mu1(t) of every run that reports it."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    shown = [run for run in runs if np.isfinite(run.mu1).any()]
    for run in shown:
        _finite_plot(ax, run.time_s, run.mu1, label=run.label)
    if shown:
        ax.legend()
    else:
        ax.text(0.5, 0.5, "no run reports mu1", ha="center", transform=ax.transAxes)
    _mark_times(ax, terminal_time_s, clip_time_s)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("μ1")
    ax.set_title("Scaling gain μ1(t)")
    ax.grid(True, alpha=0.3)
    return _save(fig, path)


def write_figures(runs: list[RunData], out_dir: str | Path, model: ArmModel | None = None,
                  terminal_time_s: float | None = None,
                  clip_time_s: float | None = None) -> list[Path]:
    """Write the paper-style figures of ``runs`` as PNG files into ``out_dir``.

    Args:
        runs: the runs to overlay (at least one; the reference is the first run's).
        out_dir: output directory, created if missing.
        model: arm model for the end-effector path; ``None`` builds the default one.
        terminal_time_s: the prescribed time T, marked on time plots if given.
        clip_time_s: the clipping time zeta*T, marked on time plots if given.

    Returns:
        The paths of the written files.

    Raises:
        ValueError: if ``runs`` is empty.
    """
    if not runs:
        raise ValueError("write_figures needs at least one run")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = model if model is not None else ArmModel()
    marks = (terminal_time_s, clip_time_s)
    ref = runs[0]

    def joints(ax, j):
        for run in runs:
            _finite_plot(ax, run.time_s, np.degrees(run.position[:, j]), label=run.label)
        ax.plot(ref.time_s, np.degrees(ref.reference_position[:, j]), label="reference",
                **_REFERENCE_STYLE)

    def errors(ax, j):
        for run in runs:
            _finite_plot(ax, run.time_s, np.degrees(run.error[:, j]), label=run.label)

    def log_errors(ax, j):
        for run in runs:
            magnitude = np.maximum(np.abs(np.degrees(run.error[:, j])), LOG_ERROR_FLOOR_DEG)
            _finite_plot(ax, run.time_s, magnitude, label=run.label)

    def torques(ax, j):
        for run in runs:
            _finite_plot(ax, run.time_s, run.command_torque[:, j], label=run.label)
        limit = ref.torque_limit_nm[j]
        ax.axhline(limit, color="r", linestyle="--", linewidth=1.0, label="±limit")
        ax.axhline(-limit, color="r", linestyle="--", linewidth=1.0)

    return [
        _end_effector_figure(runs, model, out / "fig3_end_effector_path.png"),
        _joint_grid(runs, "Joint angles", "angle (deg)", joints,
                    out / "fig4_joints.png", *marks),
        _joint_grid(runs, "Tracking error q - q_r", "error (deg)", errors,
                    out / "fig5_errors.png", *marks),
        _joint_grid(runs, "Tracking error magnitude", "|error| (deg)", log_errors,
                    out / "fig5_errors_log.png", *marks, logy=True),
        _joint_grid(runs, "Command torque", "torque (Nm)", torques,
                    out / "fig6_torques.png", *marks),
        _mu1_figure(runs, out / "mu1.png", *marks),
    ]
