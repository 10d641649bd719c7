"""``ptc demo`` as a user runs it: Ctrl-C leaves nothing behind, a dying node is reported."""

from __future__ import annotations

import contextlib
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

PTC = str(Path(sys.executable).parent / "ptc")
NODES = ("baxter_sim", "pt_controller", "pick_and_place", "recorder")


def _nodes_on_domain(domain: int) -> dict[str, int]:
    """PIDs of the suite's node processes whose environment has ROS_DOMAIN_ID=domain."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / "environ").read_bytes().split(b"\0")
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if f"ROS_DOMAIN_ID={domain}".encode() in environ:
            for name in NODES:
                if f"/{name} " in command or command.endswith(f"/{name}"):
                    found[name] = int(entry.name)
    return found


@contextlib.contextmanager
def running_demo(tmp_path: Path):
    """A 60 s ``ptc demo`` on its own domain, once its loop runs: (process, domain).

    Whatever the test does, the demo does not outlive it.
    """
    domain = random.randint(1, 101)
    demo = subprocess.Popen(
        [PTC, "demo", "--duration", "60", "--no-plots", "--domain-id", str(domain),
         "--output", str(tmp_path / "run")],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 90
        while not (line := demo.stdout.readline()).startswith("t =") or \
                "commanding" not in line:
            if time.monotonic() > deadline:
                raise TimeoutError("the demo never reported the loop running")
        yield demo, domain
    finally:
        if demo.poll() is None:
            demo.kill()


def test_ctrl_c_stops_every_node_and_leaves_no_process(tmp_path):
    with running_demo(tmp_path) as (demo, domain):
        assert set(_nodes_on_domain(domain)) == set(NODES)
        demo.send_signal(signal.SIGINT)
        output, _ = demo.communicate(timeout=60)
    assert demo.returncode == 130
    assert "interrupted" in output
    assert _nodes_on_domain(domain) == {}
    # The recording that was running is closed properly.
    assert (tmp_path / "run" / "bag" / "metadata.yaml").is_file()


def test_a_node_that_dies_is_reported_and_the_demo_fails(tmp_path):
    with running_demo(tmp_path) as (demo, domain):
        os.kill(_nodes_on_domain(domain)["pt_controller"], signal.SIGKILL)
        output, _ = demo.communicate(timeout=60)
    assert demo.returncode == 1
    assert "pt_controller died" in output
    assert _nodes_on_domain(domain) == {}


def test_a_run_that_does_not_finish_names_what_each_node_said_last(tmp_path):
    from ptc_bringup.demo.command import _last_words
    from ptc_msgs_util.status import CONTROLLER_STATUS

    class Node:
        def __init__(self, name: str, log: str) -> None:
            self.name, self.log_path = name, tmp_path / f"{name}.log"
            self.log_path.write_text(log)

    robot = Node("baxter_sim", "[INFO] started\n[WARN] lock-step: no command has answered\n")
    controller = Node("pt_controller", "[WARN] no reference on /ptc/reference_trajectory yet\n")
    latest = {CONTROLLER_STATUS: {"state": "waiting", "counts": "{}"}}
    said = _last_words(robot, latest)
    assert "baxter_sim: no status on /diagnostics" in said and "no command has answered" in said
    assert "[INFO]" not in said
    said = _last_words(controller, latest)
    assert "pt_controller: state waiting" in said and "no reference" in said
