"""The parameter file docs/ros-nodes.md shows, given to the nodes as a user would.

Each node takes its section (the values read back from the node equal the file's), and a
misspelled name in a file is logged with the nearest known name, not silently ignored.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from rcl_interfaces.srv import GetParameters

from ptc_msgs_util.parameters import ParameterSpec

pytestmark = pytest.mark.ros

DOC = Path(__file__).resolve().parents[2] / "docs" / "ros-nodes.md"


def _documented_file() -> str:
    section = DOC.read_text().split("## Parameter files", 1)[1].split("\n## ", 1)[0]
    block, = re.findall(r"```yaml\n(.*?)```", section, re.S)
    return block


def _values(probe, node: str, names: list[str]) -> dict:
    from rclpy.parameter import parameter_value_to_python

    answer = probe.call(GetParameters, f"/{node}/get_parameters",
                        GetParameters.Request(names=names))
    return {name: parameter_value_to_python(value)
            for name, value in zip(names, answer.values, strict=True)}


@pytest.mark.parametrize("node, package_tables", [
    ("pt_controller", "ptc_controller.parameters"), ("baxter_sim", "ptc_baxter_sim.parameters")])
def test_each_node_takes_its_section_of_the_documented_file(ros, node, package_tables):
    import importlib

    text = _documented_file()
    path = ros.tmp / "params.yaml"
    path.write_text(text)
    section = yaml.safe_load(text)[node]["ros__parameters"]
    tables: tuple[ParameterSpec, ...] = importlib.import_module(package_tables).PARAMETERS
    declared = {spec.name: spec for spec in tables}
    for name, value in section.items():  # every name is the node's, of its type
        assert name in declared, name
        assert type(value) is type(declared[name].default), name
    extra = ["-p", "wait_for_subscribers:=0"] if node == "baxter_sim" else []
    ros.nodes.start(node, node, "--ros-args", "--params-file", str(path), *extra)
    assert _values(ros.probe, node, sorted(section)) == section
    assert "in a parameter file" not in ros.nodes.log(node)


def test_a_misspelled_name_in_a_file_is_logged_with_the_nearest(ros):
    path = ros.tmp / "params.yaml"
    path.write_text("pt_controller:\n  ros__parameters:\n    terminal_time: 4.0\n")
    ros.nodes.start("pt_controller", "pt_controller", "--ros-args", "--params-file", str(path))
    ros.probe.wait_for(lambda: "in a parameter file" in ros.nodes.log("pt_controller"),
                       timeout_s=30.0, what="the warning")
    warning, = [line for line in ros.nodes.log("pt_controller").splitlines()
                if "in a parameter file" in line]
    assert "'terminal_time'" in warning and "did you mean 'terminal_time_s'" in warning
    assert _values(ros.probe, "pt_controller", ["terminal_time_s"]) == {"terminal_time_s": 6.0}
