"""``node_main``: bad input at construction is one line and exit 2; a failing loop is a bug.

Each case runs a small node in a child process (its own ROS context and signal handlers) on
an isolated domain, stopped by its PID if it hangs.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
from ros_harness import isolated_env

pytestmark = pytest.mark.ros

#: A child's start-up (import rclpy, init) and end on a loaded 2-core machine, s.
CHILD_TIMEOUT_S = 60.0

NODE = textwrap.dedent('''
    import sys
    from ptc_msgs_util.errors import ParameterError
    from ptc_msgs_util.ros.node_main import StoppableNode, node_main

    class Node(StoppableNode):
        def __init__(self):
            super().__init__("node_main_probe")
            if sys.argv[1] == "bad-parameter":
                raise ParameterError("parameter 'rate_hz' must be > 0, got -1.0")

        def run(self):
            if sys.argv[1] == "loop-fails":
                raise ValueError("a bug in the loop")

        def finish(self):
            print("finish ran", flush=True)

    sys.exit(node_main(Node, "node_main_probe", []))
''')


def _run(case: str) -> subprocess.CompletedProcess:
    process = subprocess.Popen([sys.executable, "-c", NODE, case], env=isolated_env(),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        stdout, stderr = process.communicate(timeout=CHILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        stdout, stderr = process.communicate()
        pytest.fail(f"{case}: the node did not end in {CHILD_TIMEOUT_S} s:\n{stderr[-2000:]}")
    return subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr)


def test_a_bad_parameter_at_construction_is_one_line_and_exit_2():
    result = _run("bad-parameter")
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip() == ("node_main_probe: error: parameter 'rate_hz' must be > 0, "
                                     "got -1.0"), result.stderr
    assert "finish ran" not in result.stdout


def test_a_failure_in_the_running_node_shows_its_traceback_and_exit_1():
    result = _run("loop-fails")
    assert result.returncode == 1, result.stderr
    assert "Traceback (most recent call last)" in result.stderr, result.stderr
    assert "ValueError: a bug in the loop" in result.stderr, result.stderr
    assert "in run" in result.stderr, result.stderr
    assert "finish ran" not in result.stdout  # no final statistics from a broken loop


def test_a_node_that_runs_and_ends_finishes_with_exit_0():
    result = _run("runs")
    assert result.returncode == 0, result.stderr
    assert "finish ran" in result.stdout
