"""``ptc bench loop``: the ROS 1 kHz loop in real time beside baselines of the same run.

The cases (``--cases`` picks some; the naive baseline always runs): the naive rclpy echo
(timer + executors), two floors (the suite's own path with no work, a bare UDP echo), a
ping-pong (what bounds lock-step), ``ptc demo`` with and without the recorder, in company
(the visitors of :mod:`ptc_tools.visitors`: a slow reliable reader joining twice, a
best-effort reader, a participant joining every second), under a flood of malformed
messages, the four nodes started as ``ros2 run`` starts them (their own real-time defaults),
and lock-step.  Each prints its loop figures and CPU per tick per process.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ptc_bringup import launcher
from ptc_msgs_util.status import LoopSummary
from ptc_tools import visitors
from ptc_tools.process_cpu import cores_used, process_name

#: CPU is sampled from this long after the loop runs, for the run's length less this much.
CPU_WARMUP_S = 2.0
CPU_MARGIN_S = 4.0


def _cpu_window(seconds: float) -> float:
    return max(1.0, seconds - CPU_MARGIN_S)


def _echo_pair(prefix: str, seconds: float, env: dict[str, str] | None = None,
               port_from_echo: bool = False) -> dict:
    """Run ``naive_echo.py <prefix>echo`` and ``<prefix>robot``: the robot's loop, both CPUs.

    ``port_from_echo``: the echo prints the port it answers on, passed to the robot.
    """
    command = [sys.executable, "-m", "ptc_tools.naive_echo"]
    echo = subprocess.Popen([*command, f"{prefix}echo", str(seconds + 15)], env=env,
                            stdout=subprocess.PIPE if port_from_echo else subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, text=True)
    try:
        port = [echo.stdout.readline().strip()] if port_from_echo else []
        robot = subprocess.Popen([*command, f"{prefix}robot", str(seconds), *port], env=env,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(CPU_WARMUP_S + 1.0)  # its own start-up and the subscriber's match
        cores = cores_used([robot.pid, echo.pid], _cpu_window(seconds))
        output, errors = robot.communicate(timeout=seconds + 60)
        if robot.returncode:
            raise subprocess.CalledProcessError(robot.returncode, robot.args, output, errors)
    finally:
        echo.kill()
        echo.wait()
    return {"loop": json.loads(output),
            "cpu": {"echo publisher": cores.get(robot.pid), "echo answerer": cores.get(echo.pid)}}


def _naive_loop(seconds: float, lean: bool = False) -> dict:
    """The naive echo (or, ``lean``, the floor of the suite's own path): its loop and CPU."""
    env = launcher.ros_environment(random.randint(1, 101), localhost_only=True)
    return _echo_pair("lean-" if lean else "", seconds, env)


def _kernel_loop(seconds: float) -> dict:
    """The same two-process 1 kHz echo over a bare UDP socket: the kernel's floor, its CPU."""
    return _echo_pair("udp-", seconds, port_from_echo=True)


def _pingpong(seconds: float) -> dict:
    """Cycles a second of a bare two-process ping-pong through the suite's path.

    What bounds lock-step (a state out, its answer back, nothing computed): the suite's
    lean wait and raw publications, at normal priority as lock-step runs.
    """
    env = launcher.ros_environment(random.randint(1, 101), localhost_only=True)
    command = [sys.executable, "-m", "ptc_tools.naive_echo"]
    pong = subprocess.Popen([*command, "lean-pong", str(seconds + 15)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        result = subprocess.run([*command, "lean-ping", str(seconds)], env=env,
                                capture_output=True, text=True, timeout=seconds + 60,
                                check=True)
    finally:
        pong.kill()
        pong.wait()
    return {"pingpong": json.loads(result.stdout)}


def _cores_of(pids: list[int], seconds: float) -> dict[str, float]:
    """Cores used per process (by executable name) over the steady part of a run."""
    names = {pid: process_name(pid) for pid in pids}
    return {names[pid]: share for pid, share in cores_used(pids, _cpu_window(seconds)).items()}


#: Wall-clock allowance of one suite run beyond its duration (start-up, analysis).
RUN_ALLOWANCE_S = 180.0


def _lost(lost_messages: dict | None) -> int | None:
    """The suite's publishers' messages lost over every topic (None: not recorded)."""
    return None if not lost_messages else int(sum(lost_messages.values()))


def _suite_loop(seconds: float, record: bool, company: bool = False,
                flood: bool = False, lockstep: bool = False) -> dict:
    """One ``ptc demo`` run, with the visitors of "in company" or the malformed flood.

    Company: a best-effort reader of states and commands and a graph visitor (a new
    participant a second) from start-up, and a slow reliable reader (10 ms per message)
    joining twice once the loop runs.  Flood: ~4000 malformed messages a second from the
    moment the loop runs to the end.  A demo that fails (its analysis included) still gives
    the loop statistics its bag recorded, with the reason in ``failed``.
    """
    with tempfile.TemporaryDirectory() as directory:
        domain = random.randint(1, 101)
        env = launcher.ros_environment(domain, localhost_only=True)
        logs = Path(directory) / "visitors"
        summary = Path(directory) / "summary.json"
        command = [sys.executable, "-m", "ptc_bringup.cli", "demo", "--duration", str(seconds),
                   "--no-plots", "--output", str(Path(directory) / "run"), "--json",
                   str(summary), "--domain-id", str(domain)]
        if not record:
            command.append("--no-record")
        if lockstep:
            command.append("--lockstep")
        lifetime = seconds + RUN_ALLOWANCE_S  # stopped when the demo is done
        started: dict[str, subprocess.Popen] = {}
        demo = None
        try:
            if company:
                for kind in ("best-effort-reader", "graph-visitor"):
                    started[kind] = visitors.start_visitor(kind, env, logs / f"{kind}.log",
                                                           duration=lifetime)
            demo = launcher.DemoProcess(command)
            running = demo.wait_running(RUN_ALLOWANCE_S)
            if (company or flood) and running:
                if company:
                    visit = max(1.0, (seconds - 4.0) / 2)
                    started["slow-reader"] = visitors.start_visitor(
                        "slow-reader", env, logs / "slow-reader.log", callback_s=0.010,
                        join_after=1.0, duration=visit, repeat=2, gap=1.0)
                if flood:
                    started["malformed-flood"] = visitors.start_visitor(
                        "malformed-flood", env, logs / "malformed-flood.log",
                        duration=lifetime, rate=FLOOD_RATE)
            cpu = {}
            if running:
                time.sleep(CPU_WARMUP_S)
                cpu = _cores_of(launcher.child_pids(demo.process.pid), seconds)
            code = demo.finish(lifetime)
        finally:
            for process in started.values():
                visitors.stop_visitor(process)
            if demo is not None:
                demo.stop()
        reports = {kind: visitors.final_report(logs / f"{kind}.log") for kind in started}
        if code == 0 and summary.is_file():
            result = json.loads(summary.read_text())
            return {"loop": result["loop"], "lost": _lost(result.get("lost_messages")),
                    "visitors": reports, "scheduling": _scheduling(result.get("statuses")),
                    "cpu": cpu}
        failure = {"failed": f"ptc demo exited with {code}: {demo.tail()}", "visitors": reports}
        robot_log = Path(directory) / "run" / "logs" / "baxter_sim.log"
        if robot_log.is_file():
            failure["failed"] += f" | baxter_sim: {_last_line(robot_log)}"
        statuses = _recorded_statuses(Path(directory) / "run" / "bag") if record else {}
        if statuses:
            failure["loop"] = LoopSummary.from_statuses(statuses).to_dict()
            failure["scheduling"] = _scheduling(statuses)
        return failure


def _last_line(path: Path) -> str:
    lines = path.read_text(errors="replace").strip().splitlines()
    return lines[-1][:300] if lines else "(empty log)"


def _recorded_statuses(bag: Path) -> dict[str, dict[str, str]]:
    """The last /diagnostics status of each reporter in a bag ({} if there is none)."""
    from ptc_msgs_util import baxter
    from ptc_msgs_util.bag import BagReadError
    from ptc_msgs_util.bag.source import open_bag

    try:
        opened = open_bag(bag)
    except (BagReadError, OSError):
        return {}
    recorded = opened.messages(baxter.TOPIC_DIAGNOSTICS)
    if recorded is None:
        return {}
    latest: dict[str, dict[str, str]] = {}
    for raw in recorded.raw:
        for status in opened.deserialize(raw, recorded.msgtype).status:
            latest[status.name] = {pair.key: pair.value for pair in status.values}
    return latest


def _scheduling(statuses: dict | None) -> str:
    """What the loop processes ran with, as their statuses say ('' if they do not)."""
    found = [f"{name.split(':')[0]} {values['scheduling']}"
             for name, values in (statuses or {}).items()
             if isinstance(values, dict) and values.get("scheduling")]
    return ", ".join(found)


#: Malformed messages a second of the flood case.
FLOOD_RATE = 4000.0


def _wait_for_recorder(env: dict[str, str], timeout_s: float) -> None:
    """Until the recorder reports the publishers of what it must record from the start.

    What a user does between typing the commands (``ros2 topic echo /diagnostics``); the
    demo waits the same way before it starts the robot.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from ptc_msgs_util import baxter
    from ptc_msgs_util.ros import qos
    from ptc_msgs_util.ros.dds_profile import DISCOVERY_RANGE_VARIABLE, use_suite_dds_profile
    from ptc_msgs_util.status import RECORDER_STATUS, RecorderStatus

    wanted = (baxter.TOPIC_JOINT_COMMAND, baxter.TOPIC_REFERENCE_SAMPLE,
              baxter.TOPIC_CONTROLLER_DIAGNOSTICS, baxter.TOPIC_REFERENCE_TRAJECTORY)
    if DISCOVERY_RANGE_VARIABLE in env:
        os.environ[DISCOVERY_RANGE_VARIABLE] = env[DISCOVERY_RANGE_VARIABLE]
    use_suite_dds_profile()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]),
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("ptc_bench", context=context)
    matched: dict[str, int] = {}

    def on_status(message) -> None:
        for status in message.status:
            if status.name == RECORDER_STATUS:
                values = {kv.key: kv.value for kv in status.values}
                matched.update(RecorderStatus.parse(values).publishers)

    node.create_subscription(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS, on_status, qos.CONTROL)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and any(matched.get(t, 0) < 1 for t in wanted):
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


def _ros2_run_loop(seconds: float) -> dict:
    """The four nodes started as the README's ``ros2 run`` lines start them.

    The executables ``ros2 run`` finds, only the parameters typed there (the controller's
    installed parameter file, the disturbance, the recorder's output), no chrt and no
    taskset: the loop nodes apply their own real-time defaults.  The robot last, with
    ``wait_for_subscribers:=2``, and ``duration_s`` so that it ends the run by itself.  The
    loop statistics are read from the recording, as ``ptc demo`` reads them.
    """
    from ptc_bringup.launcher import Launch, NodeProcess, find_executable
    from ptc_controller import default_config_path
    from ptc_controller.parameters import LAW_PARAMETERS
    from ptc_msgs_util.bag import BagReadError, read_run
    from ptc_msgs_util.parameters import defaults

    with tempfile.TemporaryDirectory() as directory:
        run_dir = Path(directory)
        env = launcher.ros_environment(random.randint(1, 101), localhost_only=True)
        bag = run_dir / "bag"
        launch = Launch(env)
        nodes = [
            NodeProcess("recorder", [find_executable("ptc_msgs_util", "recorder"), "--ros-args",
                                     "-p", f"output_dir:={bag}"], run_dir / "recorder.log"),
            NodeProcess("pick_and_place", [find_executable("ptc_trajectory", "pick_and_place")],
                        run_dir / "pick_and_place.log"),
            NodeProcess("pt_controller", [find_executable("ptc_controller", "pt_controller"),
                                          "--ros-args", "--params-file",
                                          str(default_config_path())],
                        run_dir / "pt_controller.log"),
            NodeProcess("baxter_sim", [find_executable("ptc_baxter_sim", "baxter_sim"),
                                       "--ros-args", "-p", "disturbance_amplitude_nm:=0.1",
                                       "-p", "wait_for_subscribers:=2",
                                       "-p", f"duration_s:={seconds}"],
                        run_dir / "baxter_sim.log"),
        ]
        try:
            for node in nodes[:-1]:
                launch.start(node)
            _wait_for_recorder(env, 60.0)
            robot = launch.start(nodes[-1])
            cpu = _ros2_run_cpu(launch, env, seconds)
            deadline = time.monotonic() + seconds + RUN_ALLOWANCE_S
            while robot.returncode() is None and not launch.dead() and \
                    time.monotonic() < deadline:
                time.sleep(0.2)
            code = robot.returncode()
        finally:
            launch.stop(["pt_controller", "pick_and_place", "baxter_sim", "recorder"])
            launch.kill_all()
        if code != 0:
            return {"failed": f"baxter_sim ended with {code}"}
        try:
            run = read_run(bag, label="ros2 run", law_defaults=defaults(LAW_PARAMETERS))
        except BagReadError as error:
            return {"failed": str(error)}
        return {"loop": LoopSummary.from_statuses(run.extra["loop"]).to_dict(),
                "lost": _lost(run.extra["lost_messages"]),
                "scheduling": _scheduling(run.extra["loop"]), "cpu": cpu}


def _ros2_run_cpu(launch, env: dict[str, str], seconds: float) -> dict[str, float]:
    """The ros2-run nodes' cores, once the robot's loop runs (its status says so)."""
    deadline = time.monotonic() + RUN_ALLOWANCE_S
    while time.monotonic() < deadline and not launch.dead():
        log = next(n for n in launch.nodes if n.name == "baxter_sim").log_path
        if log.is_file() and "scheduling: loop thread" in log.read_text(errors="replace"):
            time.sleep(CPU_WARMUP_S + 1.0)
            return _cores_of([node.pid for node in launch.nodes], seconds)
        time.sleep(0.2)
    return {}


#: The suite's own message path with no work: what bounds its loop's CPU from below.
FLOOR = "floor"
#: The same echo over a bare UDP socket: what the kernel costs under any middleware.
KERNEL = "kernel"
#: The same path as a ping-pong: what bounds lock-step's rate from above.
PINGPONG = "pingpong"
#: ``ptc bench loop`` cases: key (for ``--cases``) -> (row title, run of ``seconds``).
LOOP_CASES: dict[str, tuple[str, Callable[[float], dict]]] = {
    "naive": ("naive rclpy echo (baseline)", _naive_loop),
    FLOOR: ("the suite's path, no work", lambda s: _naive_loop(s, lean=True)),
    KERNEL: ("bare UDP echo, no middleware", _kernel_loop),
    PINGPONG: ("lock-step floor: ping-pong", lambda s: _pingpong(s)),
    "alone": ("suite, no recorder", lambda s: _suite_loop(s, record=False)),
    "recorded": ("suite + recorder", lambda s: _suite_loop(s, record=True)),
    "company": ("suite in company", lambda s: _suite_loop(s, record=True, company=True)),
    "ros2-run": ("ros2 run defaults", _ros2_run_loop),
    "flood": (f"under ~{FLOOD_RATE:.0f} malformed msg/s",
              lambda s: _suite_loop(s, record=True, flood=True)),
    "lockstep": ("lock-step, recorded", lambda s: _suite_loop(s, record=True, lockstep=True)),
}
BASELINE = "naive"
#: The targets the table is read against.
TARGETS = ("targets: fresh >= 99.5 % (>= 95 % under the flood), p99 <= 0.6 ms, max <= 10 ms, "
           "0 timeouts, 0 lost")


def _case_keys(text: str | None) -> list[str]:
    """The cases of ``--cases`` (comma-separated keys), the baseline first, always."""
    if not text:
        return list(LOOP_CASES)
    keys = [key.strip() for key in text.split(",") if key.strip()]
    unknown = [key for key in keys if key not in LOOP_CASES]
    if unknown:
        raise ValueError(f"unknown case(s) {', '.join(unknown)}; choose from "
                         f"{', '.join(LOOP_CASES)}")
    return [BASELINE, *dict.fromkeys(key for key in keys if key != BASELINE)]


def _visitor_note(reports: dict) -> str:
    notes = []
    for kind, report in (reports or {}).items():
        if report is None:
            notes.append(f"{kind}: no report")
        elif kind == "malformed-flood":
            notes.append(f"flood {report['published']} msgs at {report['rate_hz']:.0f}/s")
        elif kind == "graph-visitor":
            notes.append(f"graph visits {report['ok']}/{report['visits']} read the parameter")
        elif kind == "slow-reader":
            notes.append(f"slow reader {report['visits']} visits, {report['received']} states")
    return "; ".join(notes)


def bench_loop(args: argparse.Namespace) -> int:
    try:
        keys = _case_keys(args.cases)
    except ValueError as error:
        print(f"ptc bench: error: {error}", file=sys.stderr)
        return 2
    results: dict[str, list[dict]] = {key: [] for key in keys}
    for _ in range(max(1, args.repeat)):  # interleaved, so drifts of the machine are shared
        for key in keys:
            try:
                results[key].append(LOOP_CASES[key][1](args.duration))
            except (subprocess.SubprocessError, OSError, json.JSONDecodeError) as error:
                results[key].append({"failed": f"{type(error).__name__}: {error}"})
    print(f"1 kHz loop, real time, {args.duration:g} s per run, {args.repeat} runs each "
          f"(interleaved); cores: {os.cpu_count()}")
    print(f"{'case':<30} {'state Hz':>9} {'fresh %':>16} {'stale':>6} {'p50 ms':>7} "
          f"{'p99 ms':>7} {'max ms':>7} {'timeouts':>8} {'lost':>6}")
    baseline = [r["loop"]["round_trip_ms"]["p99"] for r in results[BASELINE] if "loop" in r]
    baseline_p99 = float(np.median(baseline)) if baseline else float("nan")
    notes = []
    for key, runs in results.items():
        name = LOOP_CASES[key][0]
        done = [r for r in runs if "loop" in r and r["loop"].get("state_rate_hz") is not None
                and "round_trip_ms" in r["loop"]]  # the floors have none: CPU table only
        for failed in (r for r in runs if "failed" in r):
            kept = " (its loop statistics from its bag are in the row)" if "loop" in failed \
                else ""
            notes.append(f"{name}: a run failed{kept}: {failed['failed']}")
        for r in runs:
            if r.get("visitors"):
                notes.append(f"{name}: {_visitor_note(r['visitors'])}")
            if r.get("scheduling"):
                notes.append(f"{name}: scheduling: {r['scheduling']}")
        if not done:
            if key not in (FLOOR, KERNEL, PINGPONG):  # no loop figures: their own lines have them
                print(f"{name:<30} {'(no run finished)':>9}")
            continue
        loops = [r["loop"] for r in done]

        def median(values):
            values = [v for v in values if v is not None]
            return float(np.median(values)) if values else float("nan")

        fresh = [100 * loop["fresh_command_ratio"] for loop in loops]
        p99 = median([loop["round_trip_ms"]["p99"] for loop in loops])
        timeouts = [loop.get("timeouts") for loop in loops]
        timeouts_text = "-" if None in timeouts else str(max(timeouts))
        lost = [r.get("lost") for r in done]
        lost_text = "-" if None in lost else str(max(lost))
        print(f"{name:<30} {median([loop['state_rate_hz'] for loop in loops]):>9.1f} "
              f"{np.median(fresh):>7.2f} ({min(fresh):.2f}) "
              f"{int(median([loop['stale_ticks'] for loop in loops])):>6} "
              f"{median([loop['round_trip_ms']['p50'] for loop in loops]):>7.2f} {p99:>7.2f} "
              f"{max(loop['round_trip_ms']['max'] for loop in loops):>7.2f} "
              f"{timeouts_text:>8} {lost_text:>6}   p99 = {p99 / baseline_p99:.2f} x baseline")
    print("medians over runs; fresh % in brackets: the worst run; max, timeouts and lost: the "
          "worst run; lost: published - recorded over every recorded topic ('-': not counted)")
    print(TARGETS)
    _print_cpu(results)
    pings = [r["pingpong"]["cycles_per_s"] for r in results.get(PINGPONG, [])
             if r.get("pingpong")]
    if pings:
        print(f"lock-step floor: a bare ping-pong through the suite's path does "
              f"{np.median(pings):.0f} cycles a second (lock-step's states a second with no "
              "work)")
    for note in notes:
        print(f"note: {note}")
    return 0


#: The processes of the CPU table, in its column order.
CPU_COLUMNS = ("baxter_sim", "pt_controller", "recorder", "pick_and_place")
#: The issue's targets: robot and controller against the echo's sides, the suite in cores.
CPU_TARGETS = "targets: robot <= 0.5x echo publisher, controller <= 0.6x echo answerer, " \
              "suite <= 0.6 cores"


def _print_cpu(results: dict[str, list[dict]]) -> None:
    """CPU per tick of each process (all threads, /proc), medians over runs, and the ratios.

    The suite's processes and the naive echo's, measured in the same interleaved runs: us of
    CPU per 1 kHz tick (cores x 1000), the echo's per message it sends or answers.
    """
    def median(values):
        values = [v for v in values if v is not None]
        return float(np.median(values)) if values else None

    def sides(key: str) -> tuple[float | None, float | None]:
        echo = [r["cpu"] for r in results.get(key, []) if r.get("cpu")]
        return (median([c.get("echo publisher") for c in echo]),
                median([c.get("echo answerer") for c in echo]))

    publisher, answerer = sides(BASELINE)

    def us(cores):
        return "-" if cores is None else f"{1000 * cores:.0f}"

    print("CPU per tick, us (all threads, /proc, steady part of each run; medians):")
    print(f"{'case':<30} " + " ".join(f"{name:>14}" for name in CPU_COLUMNS)
          + f" {'suite cores':>12} {'robot/echo':>11} {'ctrl/echo':>10}")
    for key in (BASELINE, FLOOR, KERNEL):
        if key in results:
            up, down = sides(key)
            print(f"{LOOP_CASES[key][0]:<30} {'publisher ' + us(up):>14} "
                  f"{'answerer ' + us(down):>14}")
    for key, runs in results.items():
        cpus = [r["cpu"] for r in runs if r.get("cpu")]
        if key in (BASELINE, FLOOR, KERNEL) or not cpus or key == "lockstep":
            continue
        cores = {name: median([c.get(name) for c in cpus]) for name in CPU_COLUMNS}
        total = median([sum(c.get(name, 0.0) for name in CPU_COLUMNS) for c in cpus])
        robot = cores["baxter_sim"]
        controller = cores["pt_controller"]
        robot_ratio = f"{robot / publisher:.2f}" if robot and publisher else "-"
        controller_ratio = f"{controller / answerer:.2f}" if controller and answerer else "-"
        print(f"{LOOP_CASES[key][0]:<30} " + " ".join(f"{us(cores[name]):>14}"
                                                      for name in CPU_COLUMNS)
              + f" {total:>12.2f} {robot_ratio:>11} {controller_ratio:>10}")
    print(CPU_TARGETS)
