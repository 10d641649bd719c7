"""Starting nodes in tests: an isolated ROS domain per test, every child stopped by its PID.

- ``isolated_env()``: a random ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.
- ``NodeRunner``: starts executables (the venv's console scripts) with their output in log
  files; ``close()`` sends SIGINT, then SIGKILL by PID to whatever is left, and reports
  crashes (a non-zero exit the test did not cause).
- ``Probe``: an rclpy node inside the test process, on the same domain, with its own
  context, to publish, subscribe and call services.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from ptc_msgs_util.parameters import yaml_value
from ptc_msgs_util.ros.dds_profile import use_suite_dds_profile, user_environment

VENV_BIN = Path(sys.executable).parent
#: The colcon workspace's install space (``make build``), where ``ros2 run`` finds the nodes.
INSTALL = Path(__file__).resolve().parents[1] / "install"
#: Start-up of a node (import pinocchio and rclpy, discovery) on a loaded 2-core machine.
START_TIMEOUT_S = 30.0


def isolated_env(**extra: str) -> dict[str, str]:
    """A random domain, localhost discovery, the suite's DDS profile (also for the probe)."""
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # this process: the probe
    use_suite_dds_profile()
    env = user_environment(os.environ)
    env.update(ROS_DOMAIN_ID=str(random.randint(1, 101)),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1", **extra)
    return env


def ros_args(**parameters) -> list[str]:
    """``--ros-args -p name:=value ...`` (values in the YAML form ROS reads)."""
    args = ["--ros-args"]
    for name, value in parameters.items():
        args += ["-p", f"{name}:={yaml_value(value)}"]
    return args


def sourced_env(env: dict[str, str]) -> dict[str, str]:
    """``env`` after ``source install/setup.bash``, as a user's shell before ``ros2 run``."""
    result = subprocess.run(["bash", "-c", f". {INSTALL}/setup.bash && env -0"], env=env,
                            capture_output=True, timeout=60, check=True)
    pairs = (item.split("=", 1) for item in result.stdout.decode().split("\0") if "=" in item)
    return dict(pairs)


def package_prefix(env: dict[str, str], package: str) -> Path:
    """``ros2 pkg prefix package``: the first prefix of AMENT_PREFIX_PATH that has it."""
    for prefix in env["AMENT_PREFIX_PATH"].split(os.pathsep):
        if (Path(prefix) / "share" / "ament_index" / "resource_index" / "packages"
                / package).is_file():
            return Path(prefix)
    raise LookupError(f"{package} not on AMENT_PREFIX_PATH")


def wait_for_line(runner: NodeRunner, name: str, text: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while text not in runner.log(name):
        assert runner.alive(name), f"{name} exited:\n{runner.log(name)[-2000:]}"
        assert time.monotonic() < deadline, f"{name} never logged {text!r}:\n{runner.log(name)}"
        time.sleep(0.2)


class NodeRunner:
    """Child processes of one test."""

    def __init__(self, env: dict[str, str], log_dir: Path) -> None:
        self.env = env
        self.log_dir = log_dir
        self.processes: dict[str, subprocess.Popen] = {}
        #: Nodes a test expects to exit on their own with an error (not a crash).
        self.expected_failures: set[str] = set()

    def start(self, name: str, executable: str, *args: str) -> subprocess.Popen:
        log = open(self.log_dir / f"{name}.log", "wb")
        process = subprocess.Popen([str(VENV_BIN / executable), *args], env=self.env,
                                   stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, start_new_session=True)
        log.close()
        self.processes[name] = process
        return process

    def log(self, name: str) -> str:
        return (self.log_dir / f"{name}.log").read_text(errors="replace")

    def alive(self, name: str) -> bool:
        return self.processes[name].poll() is None

    def stop(self, name: str, timeout_s: float = 10.0) -> int:
        """SIGINT, then SIGKILL by PID; returns the exit code."""
        process = self.processes[name]
        if process.poll() is None:
            os.kill(process.pid, signal.SIGINT)
            try:
                process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                os.kill(process.pid, signal.SIGKILL)
                process.wait(timeout=timeout_s)
        return process.returncode

    def close(self) -> dict[str, int]:
        return {name: self.stop(name) for name in reversed(list(self.processes))}


class Probe:
    """A test-side node on the domain of ``env``.

    Its subscriptions are served like the suite's loops serve theirs (one lean wait set,
    :class:`ptc_msgs_util.ros.wait_loop.HotSubscriptions`): a 1 kHz reader through rclpy's
    executor would cost the test process a core and slow the loop it observes.
    """

    def __init__(self, env: dict[str, str], name: str = "probe") -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(env["ROS_DOMAIN_ID"]))
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._hot = None
        self._served: list = []
        self._clients: dict = {}

    def _spin_once(self, timeout_s: float) -> None:
        from ptc_msgs_util.ros.wait_loop import HotSubscriptions

        subscriptions = list(self.node.subscriptions)
        if subscriptions != self._served:
            self._served = subscriptions
            self._hot = HotSubscriptions(self.node, subscriptions, self.executor, 0.0)
        if self._hot is not None:
            self._hot.wait(int(timeout_s * 1e9))
            self._hot.service_others(time.monotonic_ns())
        else:
            self.executor.spin_once(timeout_sec=timeout_s)

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self._spin_once(min(0.01, max(0.0, deadline - time.monotonic())))

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float = START_TIMEOUT_S,
                 what: str = "condition") -> None:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout_s} s waiting for {what}")
            self._spin_once(0.01)

    def client(self, service_type, name: str):
        """A client, created once.

        Create them before the loop runs: a new endpoint makes every participant match it.
        """
        key = (service_type, name)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(service_type, name)
        return self._clients[key]

    def call(self, service_type, name: str, request=None, timeout_s: float = START_TIMEOUT_S):
        client = self.client(service_type, name)
        self.wait_for(client.service_is_ready, timeout_s, f"service {name}")
        future = client.call_async(request if request is not None else service_type.Request())
        self.wait_for(future.done, timeout_s, f"answer of {name}")
        return future.result()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
