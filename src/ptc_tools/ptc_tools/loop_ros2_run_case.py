"""``ptc bench loop``'s ``ros2-run`` case: the four nodes as ``ros2 run`` starts them."""

from __future__ import annotations

import os
import random
import tempfile
import time
from pathlib import Path

from ptc_bringup import launcher
from ptc_msgs_util.loop_summary import LoopSummary
from ptc_tools.loop_demo_cases import RUN_ALLOWANCE_S, lost_total, scheduling_of
from ptc_tools.process_cpu import CPU_WARMUP_S, cores_of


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


def ros2_run_loop(seconds: float) -> dict:
    """The four nodes started as the ``ros2 run`` lines of docs/ros-nodes.md start them.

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
                "lost": lost_total(run.extra["lost_messages"]),
                "scheduling": scheduling_of(run.extra["loop"]), "cpu": cpu}


def _ros2_run_cpu(launch, env: dict[str, str], seconds: float) -> dict[str, float]:
    """The ros2-run nodes' cores, once the robot's loop runs (its status says so)."""
    deadline = time.monotonic() + RUN_ALLOWANCE_S
    while time.monotonic() < deadline and not launch.dead():
        log = next(n for n in launch.nodes if n.name == "baxter_sim").log_path
        if log.is_file() and "scheduling: loop thread" in log.read_text(errors="replace"):
            time.sleep(CPU_WARMUP_S + 1.0)
            return cores_of([node.pid for node in launch.nodes], seconds)
        time.sleep(0.2)
    return {}
