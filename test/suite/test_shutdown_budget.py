"""Shutdown fits its budget (issue 22): a node asked to stop exits within the launcher's grace.

Whatever a reader does: here a reliable reader of every topic the nodes publish, frozen
(SIGSTOP: it never acknowledges a sample again) while the loop runs.  The robot, the
controller and the reference are then stopped as ``ptc demo`` stops them (SIGINT, SIGKILL
after :data:`~ptc_msgs_util.shutdown.STOP_GRACE_S`): each must exit by itself, with 0.
Before, the controller waited up to 2 s per publisher for acknowledgements (8 s), the robot
2 s + 5 s, and the launcher killed both after 5 s.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from ros_harness import VENV_BIN, isolated_env, ros_args, wait_for_line

from ptc_bringup.launcher import stop_process
from ptc_msgs_util.shutdown import STOP_GRACE_S

pytestmark = pytest.mark.ros

#: A reliable, volatile reader of every topic the loop nodes publish, that never reads.
FROZEN_READER = r"""
import sys, time
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty
from trajectory_msgs.msg import JointTrajectory
rclpy.init()
node = Node("frozen_reader")
qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE)
for msg_type, topic in ((JointState, "/robot/joint_states"),
                        (JointState, "/robot/limb/right/joint_command"),
                        (Empty, "/robot/limb/right/suppress_gravity_compensation"),
                        (JointTrajectory, "/ptc/reference"),
                        (JointTrajectory, "/ptc/controller/diagnostics"),
                        (DiagnosticArray, "/diagnostics")):
    node.create_subscription(msg_type, topic, lambda message: None, qos)
print("reading", flush=True)
while True:
    time.sleep(1.0)
"""


def test_every_loop_node_exits_within_the_grace_whatever_a_reader_does(tmp_path):
    env = isolated_env()
    logs = {}
    processes = {}

    def start(name: str, *args: str) -> None:
        logs[name] = tmp_path / f"{name}.log"
        with open(logs[name], "wb") as log:
            processes[name] = subprocess.Popen([str(VENV_BIN / name), *args], env=env,
                                               stdout=log, stderr=subprocess.STDOUT,
                                               stdin=subprocess.DEVNULL,
                                               start_new_session=True)

    reader_log = open(tmp_path / "reader.log", "wb")
    reader = subprocess.Popen([sys.executable, "-c", FROZEN_READER], env=env, stdout=reader_log,
                              stderr=subprocess.STDOUT, start_new_session=True)
    try:
        start("pick_and_place")
        start("pt_controller", *ros_args(realtime_priority=0))
        start("baxter_sim", *ros_args(wait_for_subscribers=2, realtime_priority=0,
                                      disturbance_amplitude_nm=0.0))

        class Runner:  # what wait_for_line reads
            @staticmethod
            def log(name):
                return logs[name].read_text(errors="replace")

            @staticmethod
            def alive(name):
                return processes[name].poll() is None

        wait_for_line(Runner, "pt_controller", "task started", 90.0)
        time.sleep(2.0)  # the loop runs, the reader holds what it got
        os.kill(reader.pid, signal.SIGSTOP)  # it never acknowledges another sample
        time.sleep(1.5)  # its histories fill: every reliable writer now waits on it
        codes = {name: stop_process(processes[name], STOP_GRACE_S)
                 for name in ("pt_controller", "pick_and_place", "baxter_sim")}
        assert codes == {"pt_controller": 0, "pick_and_place": 0, "baxter_sim": 0}, {
            name: Runner.log(name)[-1500:] for name, code in codes.items() if code}
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.kill()
                process.wait(timeout=10)
        os.kill(reader.pid, signal.SIGCONT)
        reader.kill()
        reader.wait(timeout=10)
        reader_log.close()
