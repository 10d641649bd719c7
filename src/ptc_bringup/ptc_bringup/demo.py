"""``ptc demo``: the closed-loop pick-and-place over ROS 2, recorded and analysed.

Starts the recorder, ``pick_and_place``, ``pt_controller`` and ``baxter_sim`` as separate
processes on a private ROS domain with discovery kept on this machine, runs the reference
from the paper's initial condition (20 deg on every joint) to its end, stops every node in
order, then analyses the bag: the per-joint table of ``ptc simulate``, the loop statistics
and the lost-message counts.  Writes ``bags/demo-<time>/`` (``bag/``, ``logs/``,
``summary.json``, ``plots/``).  A node that dies ends the demo with exit code 1; Ctrl-C stops
everything (no process is left behind).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ptc_baxter_sim.parameters import PARAMETERS as ROBOT_PARAMETERS
from ptc_baxter_sim.parameters import plant_values
from ptc_bringup import launcher
from ptc_bringup.analyze import summarize_recording
from ptc_bringup.launcher import Launch, NodeProcess, find_executable
from ptc_bringup.offline_loop import Scenario
from ptc_bringup.scenario_args import add_scenario_arguments, prepare_run
from ptc_controller import default_config_path
from ptc_controller.parameters import LAW_PARAMETERS, law_values
from ptc_controller.parameters import PARAMETERS as CONTROLLER_PARAMETERS
from ptc_msgs_util import baxter, realtime
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.metrics import DEFAULT_SETTLING_BAND_DEG, format_table, law_times
from ptc_msgs_util.parameters import defaults, parameter_arguments
from ptc_msgs_util.recording_sources import format_losses
from ptc_msgs_util.ros.dds_profile import DISCOVERY_RANGE_VARIABLE, use_suite_dds_profile
from ptc_msgs_util.status import (
    CONTROLLER_STATUS,
    RECORDER_STATUS,
    ROBOT_STATUS,
    ControllerStatus,
    LoopSummary,
    RecorderStatus,
    RobotLoopStatus,
)

#: The node that commands the arm: the robot applies its commands only (``commander``).
COMMANDER = "/pt_controller"
#: ``--min-fresh`` default, %: a demo alone gives 97-99.9 % here.
DEFAULT_MIN_FRESH_PERCENT = 90.0
#: ROS_DOMAIN_ID: Fast DDS's ports (7400 + 250 d + ...) fit below 65536 up to 232; ROS's
#: documentation recommends 0..101 (above, domains' ports meet Linux's ephemeral range).
DOMAIN_ID_MAX = 232
DOMAIN_ID_RECOMMENDED_MAX = 101
#: Wall-clock allowance for start-up (discovery, model loading) before the loop must run.
STARTUP_TIMEOUT_S = 60.0
PROGRESS_PERIOD_S = 1.0
#: What the recorder must be matched to before the robot starts (the robot itself waits for
#: its own readers: controller and recorder).
RECORDED_FROM_THE_START = (baxter.TOPIC_JOINT_COMMAND, baxter.TOPIC_REFERENCE_SAMPLE,
                           baxter.TOPIC_CONTROLLER_DIAGNOSTICS, baxter.TOPIC_REFERENCE_TRAJECTORY)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser, offline=False)
    ros = parser.add_argument_group("ROS")
    ros.add_argument("--lockstep", action="store_true",
                     help="lock-step: the robot publishes /clock and steps only once the "
                          "command answering its last state arrived (deterministic)")
    ros.add_argument("--params", metavar="FILE", default=None,
                     help="controller parameter file (default: the installed "
                          "pt_controller.yaml); the law flags above override it")
    ros.add_argument("--command-type", choices=("joint_state", "baxter_core_msgs"),
                     default="joint_state", help="message type of the torque command")
    ros.add_argument("--domain-id", type=int, default=None,
                     help="ROS_DOMAIN_ID, 0..232 (ROS recommends 0..101; 215..232 may clash "
                          "with ephemeral ports; default: a random one in 1..101)")
    ros.add_argument("--allow-network", action="store_true",
                     help="let discovery leave this machine (off by default: never reach a "
                          "real robot by accident)")
    ros.add_argument("--realtime-priority", type=int, default=realtime.DEFAULT_PRIORITY,
                     help="the loop nodes' realtime_priority: SCHED_FIFO priority of the "
                          "robot and the controller in real time (0: off; default "
                          "%(default)s; lock-step never uses it)")
    ros.add_argument("--no-pin-cpus", dest="pin_cpus", action="store_false",
                     help="cpu_affinity:=none: do not give the robot and the controller a "
                          "core each")
    ros.add_argument("--commander", default=COMMANDER, metavar="NODE",
                     help="the only node the robot lets command the arm (its commander "
                          "parameter; default %(default)s, the demo's controller; '': the "
                          "first publisher of a valid command)")
    ros.add_argument("--min-fresh", type=float, default=DEFAULT_MIN_FRESH_PERCENT,
                     metavar="PERCENT",
                     help="fail (exit 1) when fewer of the robot's ticks than this applied a "
                          "command answering their state (default %(default)s %%)")
    out = parser.add_argument_group("output")
    out.add_argument("--no-record", action="store_true", help="do not record a bag")
    out.add_argument("--no-scene", action="store_true",
                     help="record without /robot_description, /tf_static and /tf (the 3-D "
                          "view; `ptc bag scene` adds them later)")
    out.add_argument("--output", metavar="DIR", default=None,
                     help="run directory (default bags/demo-<time>)")
    out.add_argument("--json", metavar="FILE", help="also write the summary here")
    out.add_argument("--no-plots", action="store_true", help="skip the figures")
    out.add_argument("--settling-band-deg", type=float, default=DEFAULT_SETTLING_BAND_DEG,
                     help="band of the settling time, deg (default %(default)s)")


@dataclass(frozen=True)
class NodeSpec:
    """One node of the demo as ``ros2 run``/launch would start it.

    Attributes:
        package, executable: ``ros2 run package executable``.
        parameters: the ``-p`` overrides, name -> value.
        params_file: a ``--params-file`` given before the overrides (None: none).
    """

    package: str
    executable: str
    parameters: dict[str, Any]
    params_file: str | None = None

    def ros_arguments(self) -> list[str]:
        """``--ros-args [--params-file F] -p name:=value ...`` (checked against the table)."""
        files = ["--params-file", self.params_file] if self.params_file else []
        return ["--ros-args", *files,
                *parameter_arguments(_parameter_table(self.executable), self.parameters)]


def _parameter_table(executable: str):
    """The parameter table of the node ``executable``.

    The recorder's and the trajectory's modules need rclpy: imported only when a demo
    starts, not by every ``ptc`` command.
    """
    if executable == "recorder":
        from ptc_msgs_util.ros import recorder
        return recorder.PARAMETERS
    if executable == "pick_and_place":
        from ptc_trajectory import node as trajectory
        return trajectory.PARAMETERS
    return {"pt_controller": CONTROLLER_PARAMETERS, "baxter_sim": ROBOT_PARAMETERS}[executable]


def demo_nodes(args: argparse.Namespace, scenario: Scenario, q0: np.ndarray, bag_dir: Path,
               duration_s: float, record: bool, run_info: str) -> list[NodeSpec]:
    """The four nodes and their parameters, in start order (the robot last).

    The one place the demo's parameters are made; the launch file
    (``pick_and_place.launch.py``) starts the same list.  Real-time settings are the loop
    nodes' own parameters (``realtime_priority``, ``cpu_affinity``); in lock-step the nodes
    do not apply them (simulated time: the loop would outrun the recorder).
    """
    realtime = {"realtime_priority": args.realtime_priority,
                "cpu_affinity": "auto" if args.pin_cpus else "none"}
    nodes = []
    if record:
        nodes.append(NodeSpec("ptc_msgs_util", "recorder", {
            "output_dir": str(bag_dir), "command_type": args.command_type,
            "run_info": run_info, "scene": not getattr(args, "no_scene", False)}))
    waypoints = {"waypoints_file": str(Path(args.waypoints).resolve())} if args.waypoints else {}
    nodes.append(NodeSpec("ptc_trajectory", "pick_and_place", waypoints))
    nodes.append(NodeSpec("ptc_controller", "pt_controller", {
        **law_values(scenario.law), "command_type": args.command_type, **realtime,
        "payload_known": scenario.payload_known, "payload_mass_kg": scenario.payload_mass_kg,
        **({"use_sim_time": True} if args.lockstep else {})},
        params_file=str(args.params or default_config_path())))
    nodes.append(NodeSpec("ptc_baxter_sim", "baxter_sim", {
        "initial_positions": [round(float(x), 9) for x in q0],
        **plant_values(scenario.disturbance, scenario.mismatch),
        "clock_mode": "lockstep" if args.lockstep else "wall",
        "command_type": args.command_type, "duration_s": duration_s,
        "payload_mass_kg": scenario.payload_mass_kg,
        "commander": getattr(args, "commander", COMMANDER),
        "wait_for_subscribers": 2 if record else 1, **realtime}))
    return nodes


def run_plan(scenario: Scenario, reference) -> tuple[float, np.ndarray]:
    """The run's length, s (the scenario's, else the reference's end) and q0, rad.

    q0 is the reference's start plus the scenario's initial offset on every joint.
    """
    return (scenario.duration_s or reference.end_time_s,
            reference.sample(0.0).position + math.radians(scenario.initial_offset_deg))


def _nodes(specs: list[NodeSpec], logs: Path) -> list[NodeProcess]:
    """The specs as processes, each with its log file."""
    return [NodeProcess(spec.executable,
                        [find_executable(spec.package, spec.executable), *spec.ros_arguments()],
                        logs / f"{spec.executable}.log") for spec in specs]


class Progress:
    """Follows /diagnostics to print one line a second (a light node of this process)."""

    def __init__(self, env: dict[str, str]) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        from ptc_msgs_util.ros import qos

        self._rclpy = rclpy
        # This process joins like a suite node: the nodes' discovery range, the suite profile.
        if DISCOVERY_RANGE_VARIABLE in env:
            os.environ[DISCOVERY_RANGE_VARIABLE] = env[DISCOVERY_RANGE_VARIABLE]
        use_suite_dds_profile()
        self._context = rclpy.Context()
        # No rclpy signal handlers: Ctrl-C must reach the launcher as KeyboardInterrupt.
        rclpy.init(context=self._context, domain_id=int(env["ROS_DOMAIN_ID"]),
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("ptc_demo", context=self._context)
        self.latest: dict[str, dict[str, str]] = {}
        self.node.create_subscription(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS, self._on_status,
                                      qos.CONTROL)
        self._executor = rclpy.executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)

    def _on_status(self, message) -> None:
        for status in message.status:
            self.latest[status.name] = {kv.key: kv.value for kv in status.values}

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self._executor.spin_once(timeout_sec=max(0.0, deadline - time.monotonic()))

    def line(self, duration_s: float) -> str:
        if ROBOT_STATUS not in self.latest:
            return "waiting for the simulated robot ..."
        robot = RobotLoopStatus.parse(self.latest[ROBOT_STATUS])
        controller = ControllerStatus.parse(self.latest.get(CONTROLLER_STATUS, {}))
        window = controller.tracking.get("window_max_abs_error_deg")
        error = f"max|e| {window:6.2f} deg" if window is not None else "max|e|    n/a"

        def number(value: float | None, fmt: str) -> str:
            return format(value if value is not None else math.nan, fmt)

        return (f"t = {number(robot.plant_time_s, '6.2f')} / {duration_s:.2f} s | "
                f"{robot.mode or '?':6s} | {controller.state or '?':10s} | {error} | "
                f"fresh {number(robot.fresh_command_ratio, '7.2%')} | "
                f"rtt p99 {number(robot.round_trip_p99_ms, '.2f')} ms")

    def close(self) -> None:
        self._executor.shutdown()
        self.node.destroy_node()
        self._rclpy.shutdown(context=self._context)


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


def start_up_problems(args: argparse.Namespace) -> list[str]:
    """What is wrong with the demo's own flags, found before any node starts."""
    problems = []
    if args.domain_id is not None and not 0 <= args.domain_id <= DOMAIN_ID_MAX:
        problems.append(f"--domain-id {args.domain_id}: a ROS domain is 0..{DOMAIN_ID_MAX} "
                        f"(Fast DDS's ports for it must fit below 65536); ROS recommends "
                        f"0..{DOMAIN_ID_RECOMMENDED_MAX}")
    if not 0 <= args.realtime_priority <= 99:
        problems.append(f"--realtime-priority {args.realtime_priority}: 0 (off) or 1..99")
    if not 0.0 <= args.min_fresh <= 100.0:
        problems.append(f"--min-fresh {args.min_fresh}: a percentage, 0..100")
    return problems


def run(args: argparse.Namespace) -> int:
    problems = start_up_problems(args)
    if problems:
        for problem in problems:
            print(f"ptc demo: error: {problem}", file=sys.stderr)
        return 2
    if args.domain_id is not None and args.domain_id > DOMAIN_ID_RECOMMENDED_MAX:
        print(f"ptc demo: note: ROS_DOMAIN_ID {args.domain_id} is outside the range ROS "
              f"recommends (0..{DOMAIN_ID_RECOMMENDED_MAX}): its ports may clash with "
              "ephemeral ones", file=sys.stderr)
    prepared = prepare_run(args, "demo")
    if prepared is None:
        return 2
    scenario, model, reference = prepared
    record = not args.no_record
    run_dir = Path(args.output or f"bags/demo-{time.strftime('%Y%m%d-%H%M%S')}").resolve()
    if run_dir.exists():
        print(f"ptc demo: error: {run_dir} exists; runs are never overwritten", file=sys.stderr)
        return 2
    duration, q0 = run_plan(scenario, reference)
    domain = args.domain_id if args.domain_id is not None else random.randint(1, 101)
    env = launcher.ros_environment(domain, localhost_only=not args.allow_network)
    run_info = json.dumps({"source": "ptc demo", "scenario": scenario.describe(),
                           "lockstep": args.lockstep, "duration_s": duration})
    try:
        nodes = _nodes(demo_nodes(args, scenario, q0, run_dir / "bag", duration, record,
                                  run_info), run_dir / "logs")
    except FileNotFoundError as error:
        print(f"ptc demo: error: {error}", file=sys.stderr)
        return 2
    print(f"ptc demo: ROS_DOMAIN_ID={domain}"
          f"{'' if args.allow_network else ', discovery on localhost only'}; "
          f"{'lock-step' if args.lockstep else 'real time'}, {duration:.1f} s of "
          f"pick-and-place from {scenario.initial_offset_deg} deg initial error; "
          f"output {run_dir}")
    launch = Launch(env)
    progress = None
    outcome = 0
    try:
        progress = Progress(env)
        for node in nodes:
            if node.name == "baxter_sim" and record:
                _wait_for_recorder(progress, launch)
            launch.start(node)
        outcome = _follow(launch, progress, duration, args.lockstep)
        _note_scheduling(progress.latest, args)
    except KeyboardInterrupt:
        print("\nptc demo: interrupted; stopping every node", file=sys.stderr)
        outcome = 130
    finally:
        launch.stop(["pt_controller", "pick_and_place", "baxter_sim", "recorder"])
        launch.kill_all()
        if progress is not None:
            progress.close()
    for node in launch.nodes:
        if node.returncode() not in (0, None) and outcome == 0:
            print(f"ptc demo: {node.name} exited with code {node.returncode()} "
                  f"(log: {node.log_path})", file=sys.stderr)
            outcome = 1
    if outcome:
        return outcome
    return _report(args, run_dir, record, progress.latest if progress else {}, model)


def _note_scheduling(statuses: dict, args: argparse.Namespace) -> None:
    """Say so when a loop node could not get its real-time priority (its log has why)."""
    if args.lockstep or not args.realtime_priority:
        return
    robot = RobotLoopStatus.parse(statuses.get(ROBOT_STATUS, {})).scheduling
    controller = ControllerStatus.parse(statuses.get(CONTROLLER_STATUS, {})).scheduling
    for name, scheduling in (("baxter_sim", robot), ("pt_controller", controller)):
        if scheduling is not None and not scheduling.startswith("SCHED_FIFO"):
            print(f"ptc demo: note: {name} ran without SCHED_FIFO ({scheduling}); see its log")


def _wait_for_recorder(progress: Progress, launch: Launch) -> None:
    """Wait until the recorder has matched the publishers of the topics it records.

    The robot, started next, closes the loop at once, and a volatile reader matched later
    would miss the first messages.
    """
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    waiting = set(RECORDED_FROM_THE_START)
    while time.monotonic() < deadline and not launch.dead():
        matched = RecorderStatus.parse(progress.latest.get(RECORDER_STATUS, {})).publishers
        waiting = {topic for topic in RECORDED_FROM_THE_START if matched.get(topic, 0) < 1}
        if not waiting:
            return
        progress.spin(0.1)
    print(f"ptc demo: note: the recorder has no publisher of {sorted(waiting)} yet; the "
          "recording may miss their first messages", file=sys.stderr)


def _follow(launch: Launch, progress: Progress, duration_s: float, lockstep: bool) -> int:
    """Print progress until the robot finishes its run; 1 if a node dies first."""
    started = time.monotonic()
    wall_budget = STARTUP_TIMEOUT_S + duration_s * (10.0 if lockstep else 1.5)
    robot = next(n for n in launch.nodes if n.name == "baxter_sim")
    while True:
        progress.spin(PROGRESS_PERIOD_S)
        if robot.returncode() == 0:
            print(progress.line(duration_s))
            return 0
        dead = launch.dead()
        if dead:
            for node in dead:
                print(f"ptc demo: {node.name} died (exit code {node.returncode()}); "
                      f"log: {node.log_path}", file=sys.stderr)
                print("".join(node.log_path.read_text(errors="replace").splitlines(True)[-10:]),
                      file=sys.stderr)
            return 1
        if time.monotonic() - started > wall_budget:
            print(f"ptc demo: the run did not finish within {wall_budget:.0f} s", file=sys.stderr)
            return 1
        print(progress.line(duration_s), flush=True)


def _report(args, run_dir: Path, record: bool, statuses: dict, model: ArmModel) -> int:
    """Analyse the recording (or the live statuses) and print/write the summary."""
    if record:
        from ptc_msgs_util.bag import BagReadError, read_run

        try:
            run_data = read_run(run_dir / "bag", label="ros demo",
                                law_defaults=defaults(LAW_PARAMETERS))
        except BagReadError as error:
            print(f"ptc demo: error: {error}", file=sys.stderr)
            return 1
        statuses = {**statuses, **run_data.extra.get("loop", {})}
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
    return 1 if problems else 0


def loop_problems(loop: LoopSummary, min_fresh_ratio: float) -> list[str]:
    """Why a finished demo failed its loop (empty: it held).

    The demo's controller must have held the arm: its command publisher's GID (its status)
    among the robot's lease holders, or, where a GID is not reported, a holder of its name
    (a node of its name refused then means another one, left over from an earlier run say,
    held it).  And at least ``min_fresh_ratio`` of the ticks applied a fresh command.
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
