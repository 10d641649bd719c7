"""The node executables as a new user meets them: ``--help``, a misspelled ``-p``, a wrong type.

``--help``/``-h`` prints the node's own tables and exits 0 before ROS starts (checked with a
``ROS_DOMAIN_ID`` rclpy refuses: had the node initialised ROS, it would exit 2).  A ``-p``
naming no parameter is refused with the nearest name; a value of the wrong type says what
to write.  Each refusal is one line on stderr, exit 2.
"""

from __future__ import annotations

import importlib
import subprocess

import pytest
from ros_harness import VENV_BIN, isolated_env

from ptc_msgs_util.node_help import (
    command_line_parameters,
    type_hint,
    unknown_parameters,
    wants_help,
)
from ptc_msgs_util.parameters import ParameterSpec

#: executable -> the module of its tables.
NODES = {"baxter_sim": "ptc_baxter_sim.parameters", "pt_controller": "ptc_controller.parameters",
         "pick_and_place": "ptc_trajectory.node", "recorder": "ptc_msgs_util.ros.recorder",
         "live_view": "ptc_msgs_util.ros.live_view"}


def _run(executable: str, *args: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(VENV_BIN / executable), *args], env={**isolated_env(), **env},
                          capture_output=True, text=True, timeout=60,
                          stdin=subprocess.DEVNULL)


@pytest.mark.parametrize("executable", sorted(NODES))
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_lists_the_nodes_tables_and_starts_nothing(executable, flag):
    tables = importlib.import_module(NODES[executable])
    result = _run(executable, flag, ROS_DOMAIN_ID="not-a-number")  # ROS would refuse to start
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert text.startswith("usage: ros2 run ")
    for spec in tables.PARAMETERS:
        assert f"  {spec.name} (" in text
    for topic in tables.TOPICS:
        assert topic.name in text
    for row in tables.LIMITS.table:
        assert f"{row.topic}: {row.name}" in text
    assert "``" not in text and ":mod:" not in text


@pytest.mark.ros
def test_a_misspelled_parameter_is_refused_with_the_nearest_name():
    result = _run("baxter_sim", "--ros-args", "-p", "durration_s:=1.0")
    assert result.returncode == 2
    line, = [line for line in result.stderr.splitlines() if "error" in line]
    assert "unknown parameter 'durration_s'" in line and "did you mean 'duration_s'" in line


@pytest.mark.ros
@pytest.mark.parametrize("override, fix", [
    ("duration_s:=5", "write duration_s:=5.0"),
    ("clock_mode:=true", "write one of: wall, lockstep"),
])
def test_a_value_of_the_wrong_type_says_what_to_write(override, fix):
    result = _run("baxter_sim", "--ros-args", "-p", override)
    assert result.returncode == 2
    line, = [line for line in result.stderr.splitlines() if "error" in line]
    assert fix in line


def test_the_help_flag_is_the_users_not_a_ros_argument():
    assert wants_help(["baxter_sim", "-h"]) and wants_help(["x", "--help", "--ros-args"])
    assert not wants_help(["baxter_sim", "--ros-args", "-p", "a:=1", "--help"])
    assert not wants_help(["baxter_sim"])


def test_the_command_lines_parameters_are_read_as_ros_reads_them():
    argv = ["node", "--ros-args", "-p", "a:=1", "--param", "b:=x:=y", "-p", "other:c:=2",
            "-p", "/baxter_sim:d:=3", "-r", "e:=f", "--", "-p", "g:=4"]
    assert command_line_parameters(argv, "baxter_sim") == ["a", "b", "d"]


def test_unknown_names_are_refused_but_rclpys_own_are_not():
    declared = ["duration_s", "clock_mode"]
    assert unknown_parameters(["duration_s", "use_sim_time", "qos_overrides./x.depth"],
                              declared) == []
    refused, = unknown_parameters(["clock_mod", "clock_mod"], declared)
    assert "did you mean 'clock_mode'" in refused
    far, = unknown_parameters(["zzz"], declared)
    assert "none is close" in far


def test_each_type_mismatch_gets_a_hint_of_its_own():
    def hint(default, given, **kw):
        return type_hint(ParameterSpec("x", default, "", **kw), given)

    assert hint(1.0, 5) == "write x:=5.0 (a double needs its '.')"
    assert hint(True, "yes") == "write true or false"
    assert "one of: a, b" in hint("a", 3, choices=("a", "b"))
    assert "-p \"x:='3'\"" in hint("", 3)
    assert "list of doubles" in hint([0.0], [1])
    assert hint(3, 1.5) == "write a whole number: x:=3"
