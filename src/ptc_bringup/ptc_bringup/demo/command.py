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
import errno
import json
import random
import socket
import sys
import time
from pathlib import Path

from ptc_baxter_sim.parameters import PARAMETERS as ROBOT_PARAMETERS
from ptc_bringup import launcher
from ptc_bringup.demo.live_status import LIVE_LINE, STATUS_SOURCES, WAITING, LiveStatus
from ptc_bringup.demo.nodes import COMMANDER, demo_nodes, node_processes, run_plan
from ptc_bringup.demo.report import report_run
from ptc_bringup.launcher import Launch
from ptc_bringup.progress import progress_bar
from ptc_bringup.run_checks import add_allow_argument, short_run_warning
from ptc_bringup.scenario_args import add_scenario_arguments, prepare_run
from ptc_msgs_util import baxter, realtime
from ptc_msgs_util.metrics import DEFAULT_SETTLING_BAND_DEG
from ptc_msgs_util.status import (
    CONTROLLER_STATUS,
    RECORDER_STATUS,
    ROBOT_STATUS,
    ControllerStatus,
    RecorderStatus,
    RobotLoopStatus,
)

#: ``--min-fresh`` default, %: a demo alone gives 97-99.9 % here.
DEFAULT_MIN_FRESH_PERCENT = 90.0
#: ROS_DOMAIN_ID: Fast DDS's ports (7400 + 250 d + ...) fit below 65536 up to 232; ROS's
#: documentation recommends 0..101 (above, domains' ports meet Linux's ephemeral range).
DOMAIN_ID_MAX = 232
DOMAIN_ID_RECOMMENDED_MAX = 101
#: Where ``--live`` serves: the live_view node's defaults.
LIVE_HOST, LIVE_PORT = "127.0.0.1", 8765
#: Wall-clock allowance for start-up (discovery, model loading) before the loop must run.
STARTUP_TIMEOUT_S = 60.0
#: The robot may itself wait up to its ``startup_timeout_s`` for its readers and its
#: commander before the loop starts; on top of it, its own start (a loaded machine took 10 s
#: to import and load the model).  The run's wall budget counts both.
ROBOT_STARTUP_WAIT_S = next(spec.default for spec in ROBOT_PARAMETERS
                            if spec.name == "startup_timeout_s")
NODE_START_S = 30.0
PROGRESS_PERIOD_S = 1.0
#: Once the robot has finished, the demo takes the final statuses it still holds for so long.
FINAL_STATUS_S = 0.5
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
    ros.add_argument("--live", action="store_true",
                     help="also serve the run live to Foxglove (the live_view node: "
                          "ws://127.0.0.1:PORT; docs/live-view.md)")
    ros.add_argument("--live-port", type=int, default=LIVE_PORT, metavar="PORT",
                     help="TCP port of the live view (default %(default)s)")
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
    add_allow_argument(parser.add_argument_group("checks"))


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
    if args.live:
        problem = port_problem(LIVE_HOST, args.live_port)
        if problem:
            problems.append(f"--live-port {args.live_port}: {problem}")
    return problems


def port_problem(host: str, port: int) -> str | None:
    """Why the live view could not listen on ``host:port`` now (None: it could)."""
    if not 1 <= port <= 65535:
        return "a TCP port is 1..65535"
    with socket.socket() as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server binds
        try:
            probe.bind((host, port))
        except OSError as error:
            if error.errno == errno.EADDRINUSE:
                return f"ws://{host}:{port} is in use (another live view? choose another port)"
            return f"cannot listen on {host}:{port} ({error.strerror})"
    return None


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
    short = short_run_warning(duration, reference.end_time_s, scenario.law.terminal_time_s,
                              scenario.law.clip_time_s)
    if short:
        print(f"ptc demo: warning: {short}", file=sys.stderr)
    domain = args.domain_id if args.domain_id is not None else random.randint(1, 101)
    env = launcher.ros_environment(domain, localhost_only=not args.allow_network)
    run_info = json.dumps({"source": "ptc demo", "scenario": scenario.describe(),
                           "lockstep": args.lockstep, "duration_s": duration})
    try:
        nodes = node_processes(demo_nodes(args, scenario, q0, run_dir / "bag", duration, record,
                                  run_info), run_dir / "logs")
    except FileNotFoundError as error:
        print(f"ptc demo: error: {error}", file=sys.stderr)
        return 2
    print(f"ptc demo: ROS_DOMAIN_ID={domain}"
          f"{'' if args.allow_network else ', discovery on localhost only'}; "
          f"{'lock-step' if args.lockstep else 'real time'}, {duration:.1f} s of "
          f"pick-and-place from {scenario.initial_offset_deg} deg initial error; "
          f"output {run_dir}")
    if args.live:
        print(f"ptc demo: live view on ws://{LIVE_HOST}:{args.live_port} (Foxglove: open "
              "connection; docs/live-view.md)")
    launch = Launch(env)
    live = None
    outcome = 0
    try:
        live = LiveStatus(env)
        for node in nodes:
            if node.name == "baxter_sim" and record:
                _wait_for_recorder(live, launch)
            launch.start(node)
        outcome = _follow(launch, live, duration, args.lockstep)
        _note_scheduling(live.latest, args)
    except KeyboardInterrupt:
        print("\nptc demo: interrupted; stopping every node", file=sys.stderr)
        outcome = 130
    finally:
        launch.stop(["pt_controller", "pick_and_place", "baxter_sim", "recorder", "live_view"])
        launch.kill_all()
        if live is not None:
            live.close()
    for node in launch.nodes:
        if node.returncode() not in (0, None) and outcome == 0:
            print(f"ptc demo: {node.name} exited with code {node.returncode()} "
                  f"(log: {node.log_path})", file=sys.stderr)
            outcome = 1
    refused = live.refused() if live is not None else None
    if refused:
        print(f"ptc demo: note: its own view of /diagnostics refused: {refused}",
              file=sys.stderr)
    if outcome:
        return outcome
    return report_run(args, run_dir, record, live.latest if live else {}, model)


def _note_scheduling(statuses: dict, args: argparse.Namespace) -> None:
    """Say so when a loop node could not get its real-time priority (its log has why)."""
    if args.lockstep or not args.realtime_priority:
        return
    robot = RobotLoopStatus.parse(statuses.get(ROBOT_STATUS, {})).scheduling
    controller = ControllerStatus.parse(statuses.get(CONTROLLER_STATUS, {})).scheduling
    for name, scheduling in (("baxter_sim", robot), ("pt_controller", controller)):
        if scheduling is not None and not scheduling.startswith("SCHED_FIFO"):
            print(f"ptc demo: note: {name} ran without SCHED_FIFO ({scheduling}); see its log")


def _wait_for_recorder(live: LiveStatus, launch: Launch) -> None:
    """Wait until the recorder has matched the publishers of the topics it records.

    The robot, started next, closes the loop at once, and a volatile reader matched later
    would miss the first messages.
    """
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    waiting = set(RECORDED_FROM_THE_START)
    while time.monotonic() < deadline and not launch.dead():
        matched = RecorderStatus.parse(live.latest.get(RECORDER_STATUS, {})).publishers
        waiting = {topic for topic in RECORDED_FROM_THE_START if matched.get(topic, 0) < 1}
        if not waiting:
            return
        live.spin(0.1)
    print(f"ptc demo: note: the recorder has no publisher of {sorted(waiting)} yet; the "
          "recording may miss their first messages", file=sys.stderr)


def _follow(launch: Launch, live: LiveStatus, duration_s: float, lockstep: bool) -> int:
    """Show the run's progress until the robot finishes it; 1 if a node dies first."""
    started = time.monotonic()
    wall_budget = NODE_START_S + ROBOT_STARTUP_WAIT_S + duration_s * (10.0 if lockstep else 1.5)
    robot = next(n for n in launch.nodes if n.name == "baxter_sim")
    with progress_bar(sys.stdout, total=duration_s, bar_format=LIVE_LINE, desc=WAITING) as bar:
        while True:
            live.spin(PROGRESS_PERIOD_S)
            bar.n, fields = live.progress(duration_s)
            bar.set_description_str(fields)
            if robot.returncode() == 0:
                live.spin(FINAL_STATUS_S)  # the final statuses it sent before it left
                return 0
            dead = launch.dead()
            if dead or time.monotonic() - started > wall_budget:
                break
    if dead:
        for node in dead:
            print(f"ptc demo: {node.name} died (exit code {node.returncode()}); "
                  f"log: {node.log_path}", file=sys.stderr)
            print("".join(node.log_path.read_text(errors="replace").splitlines(True)[-10:]),
                  file=sys.stderr)
        return 1
    print(f"ptc demo: the run did not finish within {wall_budget:.0f} s; what each node "
          "said last:", file=sys.stderr)
    for node in launch.nodes:
        print(_last_words(node, live.latest), file=sys.stderr)
    return 1


#: A node's log lines quoted when the run did not finish (its latest warnings or errors).
LAST_WORDS_LINES = 3
STATUS_SOURCES_BY_NODE = {node: status for status, node in STATUS_SOURCES.items()}


def _last_words(node, statuses: dict) -> str:
    """A node's latest status message (or that none came) and its log's last warnings."""
    status = STATUS_SOURCES_BY_NODE.get(f"/{node.name}")
    said = statuses.get(status, {}) if status else {}
    state = ("no status on /diagnostics" if status and not said else
             ", ".join(f"{key} {said[key]}" for key in ("mode", "state", "plant_time_s")
                       if key in said) or "status seen")
    try:
        lines = node.log_path.read_text(errors="replace").splitlines()
    except OSError:
        lines = []
    warnings = [line for line in lines if "[WARN]" in line or "[ERROR]" in line]
    quoted = "".join(f"\n    {line[:300]}" for line in warnings[-LAST_WORDS_LINES:])
    return f"  {node.name}: {state} (log: {node.log_path}){quoted}"
