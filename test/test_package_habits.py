"""ROS package habits, checked over every module of every package (no hand-picked lists).

- Imports run downward: ``ptc_msgs_util`` imports none of the others; the three role
  packages import only ``ptc_msgs_util``; ``ptc_bringup`` imports those four; the tools
  (``ptc_tools``: load generators, baselines, benchmarks) sit on top, and nothing of the
  product imports them.
- Pure modules: outside a package's ``node.py`` and ``ptc_msgs_util/ros/`` nothing imports
  rclpy or a ROS interface package, and nothing calls a clock (the cores take time as an
  argument; a module may accept a clock, never read one itself).
- ``package.xml`` names, with rosdep keys, exactly the packages the modules import (a
  package's launch files, ``launch/*.launch.py``, count as its modules: their imports are
  run dependencies too).
- The lint of ROS 2 packages' ament_flake8 / ament_pep257 tests: ``ruff check`` (ruff.toml).
- Docstrings cite nothing outside the repository.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GROUND = "ptc_msgs_util"
ROLES = ("ptc_controller", "ptc_baxter_sim", "ptc_trajectory")
TOP = "ptc_bringup"
TOOLS = "ptc_tools"
PACKAGES = (GROUND, *ROLES, TOP, TOOLS)
#: Which of the suite's packages each package may import.
MAY_IMPORT = {GROUND: {GROUND}, **{role: {GROUND, role} for role in ROLES},
              TOP: {GROUND, *ROLES, TOP}, TOOLS: set(PACKAGES)}
#: rosdep key of each imported module (ROS interface packages are their own key).
ROSDEP_KEYS = {"rclpy": "rclpy", "ament_index_python": "ament_index_python",
               "numpy": "python3-numpy", "yaml": "python3-yaml",
               "matplotlib": "python3-matplotlib", "pinocchio": "pinocchio",
               "launch": "launch", "launch_ros": "launch_ros"}
#: Imported, but with no rosdep key: pip only (the README's "On a full ROS 2 install" says so).
PIP_ONLY = {"rosbags", "mcap", "ray", "pyarrow"}
#: Declared, but used without an import statement (data files, dynamic imports).
RUNTIME_ONLY = {GROUND: {"example-robot-data",  # the URDF, found from its distribution
                         "sensor_msgs"}}  # the recorder's message classes, by type name
#: A call of one of these reads a clock.
CLOCK_CALL = re.compile(r"\b(time\.(time|time_ns|monotonic|monotonic_ns|perf_counter"
                        r"|perf_counter_ns)|datetime\.now)\(")


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / "src" / package / package).rglob("*.py"))


def _sources(package: str) -> list[Path]:
    """The package's modules and its launch files (installed, imported by ``ros2 launch``)."""
    return _modules(package) + sorted((ROOT / "src" / package / "launch").glob("*.launch.py"))


def _imports(path: Path) -> set[str]:
    """Top-level names of the absolute imports of a module."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def _is_ros_interface(name: str) -> bool:
    return name.endswith(("_msgs", "_srvs", "_interfaces")) or name == "rclpy"


def _is_ros_adapter(package: str, path: Path) -> bool:
    """A node module or the ROS plumbing: the only places that may touch ROS."""
    relative = path.relative_to(ROOT / "src" / package / package)
    return relative.name == "node.py" or relative.parts[0] == "ros" or package in (TOP, TOOLS)


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_run_downward(package):
    suite = set(PACKAGES)
    for path in _sources(package):
        used = _imports(path) & suite
        assert used <= MAY_IMPORT[package], (path, used - MAY_IMPORT[package])


@pytest.mark.parametrize("package", (GROUND, *ROLES))
def test_pure_modules_import_no_ros_and_read_no_clock(package):
    pure = [path for path in _modules(package) if not _is_ros_adapter(package, path)]
    assert pure, "a package with no pure core"
    for path in pure:
        ros = {name for name in _imports(path) if _is_ros_interface(name)}
        assert not ros, (path, ros)
        text = path.read_text(encoding="utf-8")
        assert not CLOCK_CALL.search(text), (path, CLOCK_CALL.search(text).group(0))


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_what_the_modules_import(package):
    manifest = ElementTree.parse(ROOT / "src" / package / "package.xml").getroot()
    declared = {element.text for element in manifest.findall("exec_depend")}
    imported = set().union(*(_imports(path) for path in _sources(package)))
    third_party = {name for name in imported
                   if name not in sys.stdlib_module_names and name not in PIP_ONLY
                   and name != package}
    needed = {ROSDEP_KEYS.get(name, name) for name in third_party}
    assert needed <= declared, f"imported but not in package.xml: {sorted(needed - declared)}"
    unused = declared - needed - RUNTIME_ONLY.get(package, set())
    assert not unused, f"in package.xml but never imported: {sorted(unused)}"
    unknown = {name for name in third_party
               if name not in ROSDEP_KEYS and not _is_ros_interface(name)
               and name not in PACKAGES}
    assert not unknown, f"no rosdep key known for {sorted(unknown)}"


def test_pip_only_dependencies_are_named_in_the_readme():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in PIP_ONLY:
        assert re.search(rf"\b{name}\b.*pip|pip.*\b{name}\b", readme), name


def test_ruff_finds_nothing():
    ruff = Path(sys.executable).parent / "ruff"
    result = subprocess.run([str(ruff), "check", "--no-cache", "src", "test", "tools"],
                            cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.parametrize("package", PACKAGES)
def test_docstrings_cite_nothing_outside_the_repository(package):
    for path in _sources(package):
        text = path.read_text(encoding="utf-8")
        assert "DESIGN.md" not in text and "../shared" not in text, path
