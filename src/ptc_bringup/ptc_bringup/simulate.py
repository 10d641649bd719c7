"""``ptc simulate``: the offline closed loop, its summary, figures and bag."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ptc_bringup.offline_loop import OfflineResult, TickGrid, run_offline
from ptc_bringup.run_checks import (
    add_allow_argument,
    failed_exit_code,
    short_run_warning,
    tracking_problems,
)
from ptc_bringup.scenario_args import add_scenario_arguments, prepare_run
from ptc_controller.law import GainSchedule
from ptc_msgs_util.bag import write_offline_bag
from ptc_msgs_util.metrics import (
    DEFAULT_SETTLING_BAND_DEG,
    TrackingSummary,
    format_table,
    law_times,
    summarize,
)
from ptc_msgs_util.robot_scene import RobotScene


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    out = parser.add_argument_group("output")
    out.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    out.add_argument("--plots", metavar="DIR", help="write the paper's figures as PNG")
    out.add_argument("--bag", metavar="DIR",
                     help="write the run as a rosbag2 MCAP bag in the ROS suite's layout")
    out.add_argument("--settling-band-deg", type=float, default=DEFAULT_SETTLING_BAND_DEG,
                     help="band of the settling time, deg (default %(default)s)")
    add_allow_argument(parser.add_argument_group("checks"))


def run_notes(result: OfflineResult) -> list[str]:
    """What a reader of the figures must know about the run (as ``ptc analyze``'s notes)."""
    controller = result.controller
    if controller.law.params.schedule is GainSchedule.UNCLIPPED and not controller.commanding:
        return [f"the unclipped law (9) is defined only for t < T = "
                f"{controller.law.params.terminal_time_s:g} s: the controller stopped commanding "
                "at T, as pt_controller does, and the robot held its position after its "
                "command timeout"]
    return []


def result_summary(result: OfflineResult, tracking: TrackingSummary) -> dict:
    """The ``--json`` document of an offline run.

    ``notes``: :func:`run_notes`, then why the run failed (:func:`tracking_problems`), also
    under ``problems``.
    """
    problems = tracking_problems(tracking, result.run, result.plant_limit_hits)
    return {**tracking.to_dict(), "real_time_factor": result.real_time_factor,
            "plant_limit_hits": result.plant_limit_hits,
            "notes": run_notes(result) + problems, "problems": problems}


def run(args: argparse.Namespace) -> int:
    if args.bag and Path(args.bag).exists():
        print(f"ptc simulate: error: {args.bag} exists; bags are never overwritten",
              file=sys.stderr)
        return 2
    prepared = prepare_run(args, "simulate")
    if prepared is None:
        return 2
    scenario, model, reference = prepared
    short = short_run_warning(TickGrid.end_s(scenario, reference), reference.end_time_s,
                              scenario.law.terminal_time_s, scenario.law.clip_time_s)
    if short:
        print(f"ptc simulate: warning: {short}", file=sys.stderr)
    result = run_offline(scenario, reference, model)
    tracking = summarize(result.run, *law_times(result.run), args.settling_band_deg)
    summary = result_summary(result, tracking)
    law = scenario.law
    print(f"offline loop: T = {law.terminal_time_s} s, k+theta = {law.k_plus_theta}, "
          f"eta = {law.eta}, alpha = {law.alpha}, zeta = {law.zeta} ({law.schedule.value}), "
          f"offset {scenario.initial_offset_deg} deg, D = {scenario.disturbance.amplitude_nm} "
          f"sin({scenario.disturbance.frequency_rad_s} t"
          f"{f' + {scenario.disturbance.phase_rad:g}' if scenario.disturbance.phase_rad else ''})"
          f" + {scenario.disturbance.bias_nm} Nm, "
          f"delay {scenario.delay_ticks} tick(s), dt = {scenario.dt_s * 1e3:g} ms")
    print(format_table(tracking))
    print(f"{summary['samples']} ticks in {result.wall_time_s:.2f} s: "
          f"{result.real_time_factor:.1f}x real time")
    for note in summary["notes"]:
        print(f"note: {note}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        print(f"summary: {args.json}")
    if args.plots:
        from ptc_msgs_util.plots import write_figures  # matplotlib only when asked for

        files = write_figures([result.run], args.plots, model, law.terminal_time_s,
                              law.clip_time_s)
        print(f"figures: {', '.join(str(f) for f in files)}")
    if args.bag:
        Path(args.bag).parent.mkdir(parents=True, exist_ok=True)
        counts = write_offline_bag(args.bag, result.run, reference,
                                   {"source": "ptc simulate", "scenario": scenario.describe(),
                                    "task_start_stamp_ns": 0},
                                   scene=RobotScene(model.urdf_path),
                                   gripper_events=scenario.gripper_events)
        print(f"bag: {args.bag} ({sum(counts.values())} messages)")
    return failed_exit_code(summary["problems"], args.allow_divergence, "simulate")
