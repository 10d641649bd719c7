"""``ros2 launch ptc_bringup pick_and_place.launch.py``: the four nodes of ``ptc demo``.

For users on a full ROS 2 install: the recorder, ``pick_and_place``, ``pt_controller`` and,
last, ``baxter_sim``, with the parameters ``ptc demo`` gives them.  Both build the list with
``ptc_bringup.demo.nodes.demo_nodes`` from ``ptc demo``'s own flags and defaults, and each node
gets the same ``--ros-args`` (``NodeSpec.ros_arguments``: checked against the node's table,
values in the YAML form ROS reads), so the two cannot drift apart.

Launch arguments (``ros2 launch ptc_bringup pick_and_place.launch.py --show-args``):
``record``, ``output_dir`` (the bag), ``lockstep``, ``command_type``,
``initial_offset_deg``, ``duration_s``, ``realtime_priority``, ``start_delay_s``,
``allow_network``, ``live`` (also start ``live_view``, the run in Foxglove) and
``live_port``.  Law, disturbance and mismatch are ``ptc demo``'s defaults (the paper's
scenario); the loop nodes set their own SCHED_FIFO priority and core (``realtime_priority``,
``cpu_affinity:=auto``).

Start order, the robot last: ``ptc demo`` starts the robot once the recorder reports (on
/diagnostics) the controller's and the reference's publishers matched.  A launch file has
no documented action that waits for a topic's content, and a process being started
(``OnProcessStart``) is not a node being ready, so here the robot is started
``start_delay_s`` after the others (``TimerAction``), and it then waits by itself until the
controller and the recorder read its joint states, plus 0.5 s (``wait_for_subscribers``, set
by ``demo_nodes``): by then the recorder, which started seconds earlier, has matched the
controller's publishers too.

Stop: once the robot has run ``duration_s`` it exits; the controller is then stopped (it
publishes its final counts), and its exit shuts the launch down (SIGINT to the rest: the
recorder drains and closes the bag).  Any other node exiting ends the launch as well, as a
node that dies ends ``ptc demo``.  Unlike ``ptc demo``: the ROS domain is the caller's
``ROS_DOMAIN_ID``, and nothing is analysed (``ptc analyze <output_dir>``).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Mapping
from pathlib import Path

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    LogInfo,
    OpaqueFunction,
    RegisterEventHandler,
    Shutdown,
    TimerAction,
)
from launch.event_handlers import OnProcessExit
from launch.events import matches_action
from launch.events.process import ShutdownProcess
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from ptc_baxter_sim.parameters import PARAMETERS as ROBOT_PARAMETERS
from ptc_bringup.demo import command as demo_command
from ptc_bringup.demo.nodes import NodeSpec, demo_nodes, run_plan
from ptc_bringup.errors import LaunchArgumentError
from ptc_bringup.scenario_args import prepare_run
from ptc_msgs_util.ros.dds_profile import DISCOVERY_RANGE_VARIABLE

LAUNCH_FILE = "pick_and_place.launch.py"
#: The recording's /ptc/run_info "source".
SOURCE = f"ros2 launch ptc_bringup {LAUNCH_FILE}"
#: Seconds between the other nodes and the robot (see the module docstring).
START_DELAY_S = 3.0
COMMAND_TYPES = next(spec.choices for spec in ROBOT_PARAMETERS if spec.name == "command_type")
_TRUE, _FALSE = ("true", "1", "yes", "on"), ("false", "0", "no", "off")


def demo_parser() -> argparse.ArgumentParser:
    """``ptc demo``'s flags (raising, not exiting, on a bad value)."""
    parser = argparse.ArgumentParser(prog=LAUNCH_FILE, exit_on_error=False)
    demo_command.add_arguments(parser)
    return parser


def launch_arguments(timestamp: str) -> list[tuple[str, str, str, tuple[str, ...] | None]]:
    """(name, default, description, choices) of every launch argument.

    Defaults are ``ptc demo``'s; ``timestamp`` names the default bag directory.
    """
    defaults = demo_parser().parse_args([])
    return [
        ("record", "true", "record every suite topic into output_dir (rosbag2 MCAP)", None),
        ("output_dir", f"bags/launch-{timestamp}",
         "bag directory to create (relative to the current directory)", None),
        ("lockstep", "false", "lock-step: the robot publishes /clock and steps only once the "
         "command answering its last state arrived (deterministic, not real time)", None),
        ("command_type", defaults.command_type, "message type of the torque command",
         COMMAND_TYPES),
        ("initial_offset_deg", str(defaults.offset_deg),
         "initial error on every joint, deg", None),
        ("duration_s", "0", "seconds of the task to run (0: the whole reference)", None),
        ("payload_kg", str(defaults.payload_kg), "mass of the object the gripper picks at "
         "the task's grip and leaves at its release, kg (0: nothing)", None),
        ("payload_known", "false", "the controller's estimate includes the object while "
         "gripping (false: unknown to the law)", None),
        ("realtime_priority", str(defaults.realtime_priority), "SCHED_FIFO priority of "
         "baxter_sim and pt_controller in real time (0: normal scheduling)", None),
        ("start_delay_s", str(START_DELAY_S),
         "seconds between starting the other nodes and the robot", None),
        ("live", "false", "also start live_view: the run over Foxglove's WebSocket protocol "
         "(docs/live-view.md)", None),
        ("live_port", str(defaults.live_port), "TCP port of the live view", None),
        ("allow_network", "false", "let discovery leave this machine (false: "
         f"{DISCOVERY_RANGE_VARIABLE}=LOCALHOST for the nodes, so that the controller never "
         "reaches a real robot by accident)", None),
    ]


def flag(config: Mapping[str, str], name: str) -> bool:
    """A boolean launch argument (true/false, 1/0, yes/no, on/off)."""
    value = config[name].strip().lower()
    if value in _TRUE or value in _FALSE:
        return value in _TRUE
    raise LaunchArgumentError(f"{LAUNCH_FILE}: {name} must be true or false, got {config[name]!r}")


def number(config: Mapping[str, str], name: str) -> float:
    """A numeric launch argument."""
    try:
        return float(config[name])
    except ValueError:
        raise LaunchArgumentError(f"{LAUNCH_FILE}: {name} must be a number, "
                                  f"got {config[name]!r}") from None


def demo_arguments(config: Mapping[str, str]) -> argparse.Namespace:
    """``ptc demo``'s flags for the launch arguments ``config`` (name -> text)."""
    argv = [f"--offset-deg={number(config, 'initial_offset_deg')}",
            f"--command-type={config['command_type']}",
            f"--realtime-priority={config['realtime_priority']}",
            f"--payload-kg={number(config, 'payload_kg')}"]
    if flag(config, "payload_known"):
        argv.append("--payload-known")
    if flag(config, "lockstep"):
        argv.append("--lockstep")
    if not flag(config, "record"):
        argv.append("--no-record")
    if flag(config, "live"):
        argv += ["--live", f"--live-port={int(number(config, 'live_port'))}"]
    if number(config, "duration_s") > 0:
        argv.append(f"--duration={number(config, 'duration_s')}")
    try:
        return demo_parser().parse_args(argv)
    except argparse.ArgumentError as error:
        raise LaunchArgumentError(f"{LAUNCH_FILE}: {error}") from None


def node_specs(config: Mapping[str, str]) -> list[NodeSpec]:
    """The nodes and their parameters, in start order (the robot last), as ``ptc demo``'s.

    Raises:
        LaunchArgumentError: a launch argument that means nothing, or a bag directory that exists.
    """
    args = demo_arguments(config)
    prepared = prepare_run(args, "launch")  # says why on stderr
    if prepared is None:
        raise LaunchArgumentError(f"{LAUNCH_FILE}: the scenario is invalid (see above)")
    scenario, _model, reference = prepared
    record = not args.no_record
    bag_dir = Path(config["output_dir"]).resolve()
    if record and bag_dir.exists():
        raise LaunchArgumentError(
            f"{LAUNCH_FILE}: {bag_dir} exists; a recording never overwrites one")
    duration, q0 = run_plan(scenario, reference)
    run_info = json.dumps({"source": SOURCE, "scenario": scenario.describe(),
                           "lockstep": args.lockstep, "duration_s": duration})
    return demo_nodes(args, scenario, q0, bag_dir, duration, record, run_info)


def node_action(spec: NodeSpec, env: dict[str, str]) -> Node:
    """The launch_ros Node of a spec, with the spec's own ``--ros-args``."""
    ros_arguments = spec.ros_arguments()
    if ros_arguments[:1] != ["--ros-args"]:
        raise ValueError(f"{spec.executable}: unexpected arguments {ros_arguments}")
    return Node(package=spec.package, executable=spec.executable, name=spec.executable,
                ros_arguments=ros_arguments[1:], output="screen", additional_env=env)


def launch_setup(context) -> list:
    """The actions, once the launch arguments are known (an ``OpaqueFunction``)."""
    names = [name for name, *_ in launch_arguments("")]
    config = {name: LaunchConfiguration(name).perform(context) for name in names}
    specs = node_specs(config)
    env = {} if flag(config, "allow_network") else {DISCOVERY_RANGE_VARIABLE: "LOCALHOST"}
    nodes = {spec.executable: node_action(spec, env) for spec in specs}
    robot = nodes.pop("baxter_sim")
    controller = nodes["pt_controller"]
    actions: list = list(nodes.values())
    actions.append(TimerAction(period=number(config, "start_delay_s"), actions=[robot]))
    actions.append(RegisterEventHandler(OnProcessExit(target_action=robot, on_exit=[
        LogInfo(msg="baxter_sim has ended its run: stopping pt_controller, then the rest"),
        EmitEvent(event=ShutdownProcess(process_matcher=matches_action(controller)))])))
    actions.append(RegisterEventHandler(OnProcessExit(target_action=controller, on_exit=[
        Shutdown(reason="pt_controller stopped")])))
    for name, node in nodes.items():
        if node is not controller:
            actions.append(RegisterEventHandler(OnProcessExit(target_action=node, on_exit=[
                Shutdown(reason=f"{name} exited")])))
    return actions


def generate_launch_description() -> LaunchDescription:
    declared = [DeclareLaunchArgument(name, default_value=default, description=description,
                                      choices=list(choices) if choices else None)
                for name, default, description, choices
                in launch_arguments(time.strftime("%Y%m%d-%H%M%S"))]
    return LaunchDescription([*declared, OpaqueFunction(function=launch_setup)])
