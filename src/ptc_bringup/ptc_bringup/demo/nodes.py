"""The demo's nodes as ``ros2 run`` would start them: specs, parameters, start order.

The one place the demo's parameters are made: ``ptc demo`` and the launch file
(``pick_and_place.launch.py``) start the same list (:func:`demo_nodes`).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ptc_baxter_sim.parameters import PARAMETERS as ROBOT_PARAMETERS
from ptc_baxter_sim.parameters import plant_values
from ptc_bringup.launcher import NodeProcess, find_executable
from ptc_bringup.offline_loop import Scenario
from ptc_controller import default_config_path
from ptc_controller.parameters import PARAMETERS as CONTROLLER_PARAMETERS
from ptc_controller.parameters import law_values
from ptc_msgs_util.parameters import parameter_arguments

#: The node that commands the arm: the robot applies its commands only (``commander``).
COMMANDER = "/pt_controller"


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
    if executable == "live_view":
        from ptc_msgs_util.ros import live_view
        return live_view.PARAMETERS
    if executable == "pick_and_place":
        from ptc_trajectory import node as trajectory
        return trajectory.PARAMETERS
    return {"pt_controller": CONTROLLER_PARAMETERS, "baxter_sim": ROBOT_PARAMETERS}[executable]


def demo_nodes(args: argparse.Namespace, scenario: Scenario, q0: np.ndarray, bag_dir: Path,
               duration_s: float, record: bool, run_info: str) -> list[NodeSpec]:
    """The four nodes (five with ``--live``) and their parameters, in start order.

    The one place the demo's parameters are made; the launch file
    (``pick_and_place.launch.py``) starts the same list.  Real-time settings are the loop
    nodes' own parameters (``realtime_priority``, ``cpu_affinity``); in lock-step the nodes
    do not apply them (simulated time: the loop would outrun the recorder).  The live
    view (``--live``) comes first, the robot last.
    """
    realtime = {"realtime_priority": args.realtime_priority,
                "cpu_affinity": "auto" if args.pin_cpus else "none"}
    nodes = []
    live = bool(getattr(args, "live", False))
    if live:  # first: its server is up before the loop runs
        nodes.append(NodeSpec("ptc_msgs_util", "live_view", {"port": args.live_port,
                                                            "command_type": args.command_type}))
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
        # Every reader of its states the demo starts: with the live view counted but not
        # waited for, the robot could start before the controller had matched (seen once:
        # a lock-step run stuck at t = 0.001 s).
        "wait_for_subscribers": 1 + record + live, **realtime}))
    return nodes


def run_plan(scenario: Scenario, reference) -> tuple[float, np.ndarray]:
    """The run's length, s (the scenario's, else the reference's end) and q0, rad.

    q0 is the reference's start plus the scenario's initial offset on every joint.
    """
    return (scenario.duration_s or reference.end_time_s,
            reference.sample(0.0).position + math.radians(scenario.initial_offset_deg))


def node_processes(specs: list[NodeSpec], logs: Path) -> list[NodeProcess]:
    """The specs as processes, each with its log file."""
    return [NodeProcess(spec.executable,
                        [find_executable(spec.package, spec.executable), *spec.ros_arguments()],
                        logs / f"{spec.executable}.log") for spec in specs]
