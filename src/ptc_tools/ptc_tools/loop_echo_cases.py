"""``ptc bench loop``'s baselines: two-process 1 kHz echoes (:mod:`ptc_tools.naive_echo`).

The naive rclpy echo, the floor of the suite's own path with no work, the same echo over a
bare UDP socket, and a ping-pong (what bounds lock-step): each one's loop figures and CPU.
"""

from __future__ import annotations

import json
import random
import subprocess
import sys
import time

from ptc_bringup import launcher
from ptc_tools.process_cpu import CPU_WARMUP_S, cores_used, cpu_window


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
        cores = cores_used([robot.pid, echo.pid], cpu_window(seconds))
        output, errors = robot.communicate(timeout=seconds + 60)
        if robot.returncode:
            raise subprocess.CalledProcessError(robot.returncode, robot.args, output, errors)
    finally:
        echo.kill()
        echo.wait()
    return {"loop": json.loads(output),
            "cpu": {"echo publisher": cores.get(robot.pid), "echo answerer": cores.get(echo.pid)}}


def naive_loop(seconds: float, lean: bool = False) -> dict:
    """The naive echo (or, ``lean``, the floor of the suite's own path): its loop and CPU."""
    env = launcher.ros_environment(random.randint(1, 101), localhost_only=True)
    return _echo_pair("lean-" if lean else "", seconds, env)


def kernel_loop(seconds: float) -> dict:
    """The same two-process 1 kHz echo over a bare UDP socket: the kernel's floor, its CPU."""
    return _echo_pair("udp-", seconds, port_from_echo=True)


def pingpong(seconds: float) -> dict:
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
