"""``ptc analyze``: the summary, figures and series of recorded runs (bags), without ROS.

Reads rosbag2 (MCAP, sqlite3) bags and ROS 1 ``.bag`` files (a real Baxter's: joints by
name, ``baxter_core_msgs/JointCommand`` torques); see ``ptc_msgs_util.bag.run``.  A run
directory (``ptc demo --output DIR``) is read through its ``bag/``.  A bag without a
reference (a real robot's) needs ``--waypoints FILE`` and ``--task-start S``.
The law's parameters come from the bag (the controller's ``/ptc/parameters`` record, with
its mid-run changes), else ``--terminal-time``, ``--zeta``, ... or ``--params FILE`` (which
also override the bag's), else the controller's defaults, said to be assumed; the summary
says where each value came from.

``--json`` writes, for one bag, the same object as ``ptc simulate --json`` (less the loop's
real-time factor and plant limit hits, which only a simulation knows) plus ``bag``, ``label``,
``loop`` (as ``ptc demo --json``), ``statuses`` (the last /diagnostics status of each node),
``lost_messages`` (per topic: of the suite's own publisher, never negative),
``foreign_messages`` (per topic, what other publishers' messages it holds),
``unanswered_states`` and ``notes``; for several bags, a list of those objects in the order
given.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ptc_bringup.bag_args import BAG_HELP, bag_argument
from ptc_bringup.scenario_args import flag_error
from ptc_controller.parameters import LAW_PARAMETERS, law_params
from ptc_msgs_util.bag import BagReadError, read_run
from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.loop_summary import LoopSummary
from ptc_msgs_util.metrics import (
    DEFAULT_SETTLING_BAND_DEG,
    TrackingSummary,
    format_table,
    law_times,
    summarize,
)
from ptc_msgs_util.parameters import defaults, load_parameter_file
from ptc_msgs_util.recording_sources import format_losses
from ptc_msgs_util.run_data import RunData
from ptc_trajectory.errors import WaypointFileError
from ptc_trajectory.waypoints import load_waypoints


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bags", nargs="+", metavar="BAG", help=BAG_HELP)
    source = parser.add_argument_group("reference (for bags that record none)")
    source.add_argument("--waypoints", metavar="FILE",
                        help="the task's waypoint YAML (see ptc simulate --waypoints)")
    source.add_argument("--task-start", type=float, metavar="S",
                        help="task start, s after the first joint state (overrides the bag's)")
    law = parser.add_argument_group(
        "the law's parameters (for bags that record none, e.g. a real robot's; they override "
        "the bag's)")
    for flag, name, kind, help_text in LAW_FLAGS:
        law.add_argument(flag, dest=name, type=kind, default=None, metavar=name.upper(),
                         help=help_text)
    law.add_argument("--params", metavar="FILE", dest="params_file",
                     help="the controller's ROS 2 parameter file (its pt_controller entry, "
                          "else the first with law parameters); flags win over it")
    out = parser.add_argument_group("output")
    out.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    out.add_argument("--plots", metavar="DIR",
                     help="write the paper's figures as PNG (several bags overlay)")
    out.add_argument("--csv", metavar="DIR", help="write each bag's aligned series as CSV")
    out.add_argument("--settling-band-deg", type=float, default=DEFAULT_SETTLING_BAND_DEG,
                     help="band of the settling time, deg (default %(default)s)")


#: The law's flags: as ``ptc simulate``'s, without defaults (unset: the bag's value).
LAW_FLAGS = (
    ("--terminal-time", "terminal_time_s", float, "prescribed time T, s"),
    ("--k-theta", "k_plus_theta", float, "k + theta"),
    ("--eta", "eta", float, "nonlinear damping gain eta"),
    ("--alpha", "alpha", float, "alpha of z = dw/dt + alpha w"),
    ("--zeta", "zeta", float, "gain clipping point, mu1 <= 1/(1 - zeta)"),
    ("--gain-schedule", "gain_schedule", str, "clipped, unclipped or fixed"),
)


def law_overrides(args: argparse.Namespace) -> dict[str, tuple[Any, str]]:
    """Name -> (value, source) of the law's parameters the user gave; ValueError if bad.

    From ``--params FILE`` (the ``pt_controller`` entry, else the first entry with a law
    parameter), then the flags on top.  Each value is checked as the node would check it.
    """
    names = [name for _, name, _, _ in LAW_FLAGS]
    given: dict[str, tuple[Any, str]] = {}
    if args.params_file:
        nodes = load_parameter_file(args.params_file)
        with_law = [key for key, values in nodes.items() if set(values) & set(names)]
        if not with_law:
            raise ParameterError(f"{args.params_file}: no node entry sets a law parameter "
                                 f"({', '.join(names)})")
        key = next((key for key in with_law if key.rsplit("/", 1)[-1] == "pt_controller"),
                   with_law[0])
        given.update({name: (value, f"--params {args.params_file} ({key})")
                      for name, value in nodes[key].items() if name in names})
    for flag, name, _, _ in LAW_FLAGS:
        if getattr(args, name, None) is not None:
            given[name] = (getattr(args, name), flag)
    law_params({**defaults(LAW_PARAMETERS), **{name: v for name, (v, _) in given.items()}})
    return given


@dataclass(frozen=True)
class RecordingSummary:
    """What the analysis of one recorded run finds.

    The run's per-joint figures, the robot's loop statistics, and what the recording says
    about itself.
    """

    run: RunData
    tracking: TrackingSummary
    loop: LoopSummary

    def to_dict(self) -> dict:
        """The ``--json`` document."""
        extra = self.run.extra
        return {**self.tracking.to_dict(), "bag": extra["bag"], "label": self.run.label,
                "loop": self.loop.to_dict(), "statuses": extra["loop"],
                "lost_messages": extra["lost_messages"],
                "foreign_messages": extra.get("foreign_messages", {}),
                "unanswered_states": extra["unanswered_states"],
                "skipped": extra.get("skipped", {}), "notes": extra["notes"]}


def summarize_recording(run: RunData, settling_band_deg: float) -> RecordingSummary:
    """The summary of one recorded run."""
    return RecordingSummary(run, summarize(run, *law_times(run), settling_band_deg),
                            LoopSummary.from_statuses(run.extra["loop"]))


def csv_columns(run: RunData) -> tuple[list[str], np.ndarray]:
    """Header and (N, columns) values of the aligned series: t, q, dq, q_r, ..., channels."""
    blocks = [
        ("q", run.position), ("dq", run.velocity), ("q_r", run.reference_position),
        ("dq_r", run.reference_velocity), ("ddq_r", run.reference_acceleration),
        ("error", run.error), ("tau_cmd", run.command_torque),
        ("tau_measured", run.applied_torque),
    ]
    header = ["time_s"] + [f"{prefix}_{joint}" for prefix, _ in blocks
                           for joint in run.joint_names]
    header += list(run.diagnostics)
    values = np.column_stack([run.time_s] + [values for _, values in blocks]
                             + list(run.diagnostics.values()))
    return header, values


def write_csv(run: RunData, path: Path) -> Path:
    """Write the aligned series (rad, rad/s, rad/s^2, Nm; NaN where unknown) to ``path``."""
    header, values = csv_columns(run)
    np.savetxt(path, values, fmt="%.10g", delimiter=",", header=",".join(header), comments="")
    return path


def _labels(bags: list[str]) -> list[str]:
    """Legend names: the bags' names, or their paths where names repeat."""
    names = [Path(bag).stem if Path(bag).is_file() else Path(bag.rstrip("/")).name
             for bag in bags]
    return [name if names.count(name) == 1 else bag for name, bag in zip(names, bags, strict=True)]


def _csv_name(label: str, taken: set[str]) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", label).strip("_") or "run"
    name, index = f"{stem}.csv", 1
    while name in taken:
        index += 1
        name = f"{stem}-{index}.csv"
    taken.add(name)
    return name


def _print_run(summary: RecordingSummary, read_time_s: float) -> None:
    run, tracking = summary.run, summary.tracking
    terminal, clip = law_times(run)
    print(f"{run.label} ({run.extra['bag']}): {tracking.samples} samples over "
          f"{tracking.duration_s:.3f} s, read in {read_time_s:.2f} s; T = {terminal:g} s, "
          f"zeta T = {clip:g} s")
    print(f"  reference: {run.extra['reference_source']}; task start: "
          f"{run.extra['task_start_source']}; commands: {run.extra['command_type']}")
    sources: dict[str, list[str]] = {}
    for name, source in run.params.get("law_sources", {}).items():
        sources.setdefault(source, []).append(f"{name} = {run.params['law'][name]}")
    for source, values in sources.items():
        print(f"  law: {', '.join(values)} from {source}")
    for note in run.extra["notes"]:
        print(f"  note: {note}")
    print(f"  {format_losses(run.extra['lost_messages'], run.extra['foreign_messages'])} "
          f"({run.extra['losses_source']})")
    print(f"  {summary.loop.format()}")
    print(format_table(tracking))


def run(args: argparse.Namespace) -> int:
    try:
        overrides = law_overrides(args)
        waypoints = load_waypoints(args.waypoints) if args.waypoints else None
        runs, read_times = [], []
        for bag, label in zip(args.bags, _labels(args.bags), strict=True):
            started = time.perf_counter()
            runs.append(read_run(bag_argument(bag, "analyze"), waypoints, args.task_start,
                                 label, law_defaults=defaults(LAW_PARAMETERS),
                                 law_overrides=overrides))
            read_times.append(time.perf_counter() - started)
    except (BagReadError, WaypointFileError, ValueError) as error:
        print(f"ptc analyze: error: {flag_error(error, args)}", file=sys.stderr)
        return 2
    summaries = [summarize_recording(recorded, args.settling_band_deg) for recorded in runs]
    takeovers = []
    for summary, read_time in zip(summaries, read_times, strict=True):
        _print_run(summary, read_time)
        takeovers += [f"{summary.run.label}: {line}" for line in summary.loop.takeovers()]
    try:
        if args.json:
            documents = [summary.to_dict() for summary in summaries]
            document = documents[0] if len(documents) == 1 else documents
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
            print(f"summary: {args.json}")
        if args.csv:
            out = Path(args.csv)
            out.mkdir(parents=True, exist_ok=True)
            taken: set[str] = set()
            files = [write_csv(recorded, out / _csv_name(recorded.label, taken))
                     for recorded in runs]
            print(f"series: {', '.join(str(f) for f in files)}")
        if args.plots:
            from ptc_msgs_util.plots import write_figures  # matplotlib only when asked for

            files = write_figures(runs, args.plots, None, *law_times(runs[0]))
            print(f"figures: {', '.join(str(f) for f in files)}")
    except OSError as error:
        print(f"ptc analyze: error: cannot write {error.filename}: {error.strerror}",
              file=sys.stderr)
        return 2
    for line in takeovers:  # the run was not the controller's alone: say so, and fail
        print(f"ptc analyze: error: {line}", file=sys.stderr)
    return 1 if takeovers else 0
