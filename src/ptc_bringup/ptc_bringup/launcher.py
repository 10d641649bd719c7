"""Starting the suite's nodes as separate processes, the way a launch file would.

Each node runs in its own session (so a Ctrl-C in the terminal reaches only the launcher,
which then stops the nodes in a chosen order) with its output in a log file.  Executables
are found like ``ros2 run`` finds them (``<prefix>/lib/<package>/<name>`` for each prefix of
``AMENT_PREFIX_PATH``), else next to this Python (the venv's console scripts).  Stopping is
SIGINT, then SIGKILL by PID after a grace period: nothing is left behind.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ptc_bringup.errors import ExecutableNotFoundError
from ptc_msgs_util.ros.dds_profile import DISCOVERY_RANGE_VARIABLE, user_environment
from ptc_msgs_util.shutdown import STOP_GRACE_S


def stop_process(process: subprocess.Popen, grace_s: float,
                 before_kill: Callable[[subprocess.Popen], None] | None = None) -> int:
    """SIGINT, then SIGKILL by PID after ``grace_s``; returns the exit code.

    ``before_kill``: called once the grace period has passed, before the SIGKILL (to dump a
    hung child's stacks, say).
    """
    if process.poll() is None:
        try:
            os.kill(process.pid, signal.SIGINT)
            process.wait(timeout=grace_s)
        except ProcessLookupError:
            pass
        except subprocess.TimeoutExpired:
            if before_kill is not None:
                before_kill(process)
            if process.poll() is None:
                os.kill(process.pid, signal.SIGKILL)
    return process.wait(timeout=grace_s)


def find_executable(package: str, name: str) -> str:
    """Path of a node's executable, as ``ros2 run package name`` would find it."""
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        candidate = Path(prefix) / "lib" / package / name
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return str(candidate)
    beside = Path(sys.executable).parent / name
    if beside.is_file():
        return str(beside)
    found = shutil.which(name)
    if found is None:
        raise ExecutableNotFoundError(f"no executable '{name}' of package '{package}' "
                                      "(build the workspace, or run from the venv)")
    return found


def child_pids(pid: int) -> list[int]:
    """PIDs of the live children of ``pid``.

    E.g. the nodes of a ``ptc demo`` process, each in a session of its own: a caller can stop
    what the demo left behind.
    """
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


class DemoProcess:
    """``ptc demo`` (or any command printing its progress lines) as a subprocess.

    Its output is followed line by line and kept, to know when the loop runs
    (a ``t = ... | commanding`` line) and to show what it said.
    """

    def __init__(self, command: list[str], env: dict[str, str] | None = None) -> None:
        self.lines: list[str] = []
        self.running = threading.Event()
        self.process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                        text=True, start_new_session=True)
        self._reader = threading.Thread(target=self._follow, daemon=True)
        self._reader.start()

    def _follow(self) -> None:
        for line in self.process.stdout:
            self.lines.append(line)
            if line.startswith("t =") and "commanding" in line:
                self.running.set()

    def wait_running(self, timeout_s: float) -> bool:
        """Whether the loop ran within ``timeout_s`` (False: it exited or the time ran out)."""
        deadline = time.monotonic() + timeout_s
        while not self.running.wait(0.2):
            if self.process.poll() is not None or time.monotonic() > deadline:
                return False
        return True

    def finish(self, timeout_s: float) -> int:
        """Wait for it to end; its exit code."""
        code = self.process.wait(timeout=timeout_s)
        self._reader.join(timeout=10.0)
        return code

    def stop(self) -> None:
        """SIGINT (it stops its nodes); SIGKILL by PID to it and any node it leaves behind."""
        nodes = child_pids(self.process.pid) if self.process.poll() is None else []
        stop_process(self.process, grace_s=30.0)
        for pid in nodes:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def tail(self, lines: int = 3) -> str:
        """Its last ``lines`` lines, on one line."""
        return " | ".join(line.strip() for line in self.lines[-lines:])


def ros_environment(domain_id: int, localhost_only: bool) -> dict[str, str]:
    """The environment of the nodes: an explicit domain, discovery kept on this machine.

    Unless asked otherwise: a demo must never reach a real robot by accident.
    """
    env = user_environment(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1")
    if localhost_only:
        env[DISCOVERY_RANGE_VARIABLE] = "LOCALHOST"
    return env


@dataclass
class NodeProcess:
    """One node: its command line, log file and, once started, its process."""

    name: str
    command: list[str]
    log_path: Path
    process: subprocess.Popen | None = None
    stopped_by_us: bool = False

    @property
    def pid(self) -> int | None:
        return self.process.pid if self.process is not None else None

    def returncode(self) -> int | None:
        return self.process.poll() if self.process is not None else None


@dataclass
class Launch:
    """The running set of nodes."""

    env: dict[str, str]
    nodes: list[NodeProcess] = field(default_factory=list)

    def start(self, node: NodeProcess) -> NodeProcess:
        node.log_path.parent.mkdir(parents=True, exist_ok=True)
        log = open(node.log_path, "wb")
        try:
            node.process = subprocess.Popen(
                node.command, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL, start_new_session=True)
        finally:
            log.close()
        self.nodes.append(node)
        return node

    def dead(self) -> list[NodeProcess]:
        """Nodes that exited without being asked to."""
        return [n for n in self.nodes if not n.stopped_by_us and n.returncode() is not None]

    def stop(self, names: list[str] | None = None, grace_s: float = STOP_GRACE_S) -> None:
        """SIGINT the named nodes one after the other; SIGKILL whatever is still alive.

        By default all of them, in reverse start order; each is given ``grace_s`` to exit.
        """
        order = [n for n in reversed(self.nodes)] if names is None else \
            [n for name in names for n in self.nodes if n.name == name]
        for node in order:
            node.stopped_by_us = True
            if node.returncode() is None:
                _signal(node, signal.SIGINT)
                try:
                    node.process.wait(timeout=grace_s)
                except subprocess.TimeoutExpired:
                    _signal(node, signal.SIGKILL)
                    node.process.wait(timeout=grace_s)

    def kill_all(self) -> None:
        """Last resort: SIGKILL every node still alive (by PID and process group)."""
        for node in self.nodes:
            node.stopped_by_us = True
            if node.returncode() is None:
                _signal(node, signal.SIGKILL)
                try:
                    node.process.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    pass


def _signal(node: NodeProcess, signum: int) -> None:
    try:
        os.killpg(node.pid, signum)  # the node's session: it and anything it started
    except ProcessLookupError:
        return
    except PermissionError:
        os.kill(node.pid, signum)
