"""The demo's summary: the recording analysed (or the live statuses), and whether the loop held."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from ptc_bringup.analyze import summarize_recording
from ptc_bringup.demo.nodes import COMMANDER
from ptc_bringup.run_checks import failed_exit_code, run_problems, tracking_problems
from ptc_controller.parameters import LAW_PARAMETERS
from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.loop_summary import LoopSummary
from ptc_msgs_util.metrics import format_table, law_times
from ptc_msgs_util.parameters import defaults
from ptc_msgs_util.recording_sources import format_losses
from ptc_msgs_util.status import CONTROLLER_STATUS, ROBOT_STATUS, ControllerStatus, RobotLoopStatus


def format_live_table(summary: dict) -> str:
    """Per-joint figures of the controller's live status (no recording to analyse).

    ``summary``: its ``tracking`` (:meth:`RunningSummary.snapshot`) with ``joints``.
    """
    errors = summary["max_abs_error_deg"]

    def number(value, fmt: str) -> str:
        return "n/a" if value is None else format(value, fmt)

    lines = [f"{'joint':<10} {'max|e| >=zT':>12} {'max|e| >=T':>11} {'peak|tau|':>10} "
             f"{'sat %':>6}"]
    for j, name in enumerate(summary["joints"]):
        lines.append(f"{name:<10} {number(errors['after_zeta_T'][j], '.4f'):>12} "
                     f"{number(errors['after_T'][j], '.4f'):>11} "
                     f"{summary['peak_abs_torque_nm'][j]:>10.2f} "
                     f"{100 * summary['saturated_fraction'][j]:>6.2f}")
    lines.append("errors in deg, torques in Nm (the controller's live figures: no recording)")
    return "\n".join(lines)


def report_run(args, run_dir: Path, record: bool, statuses: dict, model: ArmModel) -> int:
    """Analyse the recording (or the live statuses) and print/write the summary.

    Exit code 1 when the loop did not hold (:func:`loop_problems`) or the run failed
    (:func:`~ptc_bringup.run_checks.run_problems`: a note after the table, ``problems`` in
    the summary) unless ``--allow-divergence``.
    """
    if record:
        from ptc_msgs_util.bag import BagReadError, read_run

        try:
            run_data = read_run(run_dir / "bag", label="ros demo",
                                law_defaults=defaults(LAW_PARAMETERS))
        except BagReadError as error:
            print(f"ptc demo: error: {error}", file=sys.stderr)
            return 1
        # The statuses the demo took live, from the nodes that report them (by publisher),
        # over the bag's (which holds whoever published a status of that name).
        statuses = {**run_data.extra.get("loop", {}), **statuses}
        recording = summarize_recording(run_data, args.settling_band_deg)
        summary = recording.to_dict()  # as `ptc analyze --json`
        print(format_table(recording.tracking))
    else:
        tracking = ControllerStatus.parse(statuses.get(CONTROLLER_STATUS, {})).tracking
        summary = {"joints": list(baxter.RIGHT_ARM_JOINTS), **tracking,
                   "torque_limit_nm": model.torque_limit.tolist(),
                   "note": "no recording: figures from the controller's live status"}
        if "max_abs_error_deg" in summary:
            print(format_live_table(summary))
    limit_hits = RobotLoopStatus.parse(statuses.get(ROBOT_STATUS, {})).limit_hits
    if record:
        failed = tracking_problems(recording.tracking, run_data, limit_hits)
        summary["notes"] = [*summary.get("notes", []), *failed]
    elif "max_abs_error_deg" in summary:  # no initial error: the bound alone
        failed = run_problems(summary["joints"], summary["max_abs_error_deg"]["after_zeta_T"],
                              summary["saturated_fraction"], None, limit_hits)
    else:
        failed = []
    summary["problems"] = failed
    for problem in failed:
        print(f"note: {problem}")
    loop = LoopSummary.from_statuses(statuses)
    summary["loop"] = loop.to_dict()
    print(loop.format())
    if record:
        print(f"recording: {summary['bag']}; "
              f"{format_losses(summary['lost_messages'], summary['foreign_messages'])}")
    run_dir.mkdir(parents=True, exist_ok=True)
    text = json.dumps(summary, indent=2) + "\n"
    (run_dir / "summary.json").write_text(text, encoding="utf-8")
    if args.json:
        Path(args.json).write_text(text, encoding="utf-8")
    if record and not args.no_plots:
        from ptc_msgs_util.plots import write_figures

        write_figures([run_data], run_dir / "plots", model, *law_times(run_data))
        print(f"figures: {run_dir / 'plots'}")
    print(f"summary: {run_dir / 'summary.json'}")
    problems = loop_problems(loop, args.min_fresh / 100.0)
    for problem in problems:
        print(f"ptc demo: error: {problem}", file=sys.stderr)
    if problems:
        return 1
    return failed_exit_code(failed, getattr(args, "allow_divergence", False), "demo")


def loop_problems(loop: LoopSummary, min_fresh_ratio: float) -> list[str]:
    """Why a finished demo failed its loop (empty: it held).

    The demo's controller must have held the arm: its command publisher's GID (its status)
    among the robot's lease holders, or, where a GID is not reported, a holder of its name
    (a node of its name refused then means another one, left over from an earlier run say,
    held it); nobody else may have held it at any moment (a takeover: one line naming who,
    and from when, :meth:`LoopSummary.takeovers`).  And at least ``min_fresh_ratio`` of the
    ticks applied a fresh command.
    """
    if loop.state_rate_hz is None:
        return ["the robot reported no loop statistics"]
    problems = []
    if loop.commander_policy not in (None, "off") and not _controller_held(loop):
        holders = [name for name in (loop.lease_holders or "").split(",") if name]
        refused = f"; commands refused: {loop.foreign_commanders}" \
            if loop.foreign_commanders else ""
        problems.append(f"the demo's controller ({COMMANDER}) never held the arm (the robot "
                        f"let {loop.commander_policy} command it; held by: "
                        f"{', '.join(holders) or 'nobody'}{refused})")
    problems += loop.takeovers()
    fresh = loop.fresh_command_ratio
    if fresh is None or math.isnan(fresh) or fresh < min_fresh_ratio:
        shown = "n/a" if fresh is None or math.isnan(fresh) else f"{100 * fresh:.2f} %"
        problems.append(f"fresh commands {shown} below the floor of {100 * min_fresh_ratio:g} "
                        f"% (--min-fresh): the loop did not hold")
    return problems


def _controller_held(loop: LoopSummary) -> bool:
    """Whether the demo's controller held the arm (see :func:`loop_problems`)."""
    if loop.controller_command_gid and loop.lease_holder_gids is not None:
        return loop.controller_command_gid in loop.lease_holder_gids.split(",")
    holders = (loop.lease_holders or "").split(",")
    return COMMANDER in holders and not refused_commands(loop.foreign_commanders).get(COMMANDER)


def refused_commands(foreign_commanders: str | None) -> dict[str, int]:
    """``/node: 510, /other: 3`` (the robot's ``foreign_commanders``) as a dict."""
    refused: dict[str, int] = {}
    for item in (foreign_commanders or "").split(","):
        name, _, count = item.strip().rpartition(": ")
        if name and count.isdigit():
            refused[name] = refused.get(name, 0) + int(count)
    return refused
