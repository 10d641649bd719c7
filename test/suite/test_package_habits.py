"""ROS package habits, checked over every module of every package (no hand-picked lists).

- Imports run downward: ``ptc_msgs_util`` imports none of the others; the three role
  packages import only ``ptc_msgs_util``; ``ptc_bringup`` imports those four; the tools
  (``ptc_tools``: load generators, baselines, benchmarks) sit on top, and nothing of the
  product imports them.
- No import circles between modules, function-level imports included (a circle hidden in a
  function is still a circle: the two modules cannot be understood, or moved, apart).
- One concept per module: no Python file under ``src/`` is over 400 lines.
- Errors: every exception class of a product package derives from that package's base in its
  ``errors.py``, and every base from ``ptc_msgs_util.errors.PtcError``.
- Pure modules: outside a package's ``node.py`` and its ``ros/`` folder nothing imports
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
import importlib
import inspect
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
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
               "tqdm": "python3-tqdm",
               "launch": "launch", "launch_ros": "launch_ros"}
#: Imported, but with no rosdep key: pip only (docs/ros-nodes.md, "On a full ROS 2 Jazzy
#: install").
PIP_ONLY = {"rosbags", "mcap", "ray", "pyarrow", "foxglove", "websockets"}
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


def _module_names() -> dict[str, Path]:
    """Dotted name of every module of the suite (a package's ``__init__`` is the package)."""
    names = {}
    for package in PACKAGES:
        for path in _modules(package):
            parts = path.relative_to(ROOT / "src" / package).with_suffix("").parts
            names[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return names


def _module_imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The suite's modules that ``name`` imports anywhere in it (functions included).

    ``from a.b import c`` imports module ``a.b.c`` where that is a module, else ``a.b``.
    """
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    used = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            used.update(alias.name for alias in node.names if alias.name in modules)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*package[:len(package) - node.level + 1], *base.split(".")])
            for alias in node.names:
                target = f"{base}.{alias.name}"
                if target in modules:
                    used.add(target)
                elif base.strip(".") in modules:
                    used.add(base.strip("."))
    return used - {name}


def _import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        while work:
            node, successors = work[-1]
            successor = next(successors, None)
            if successor is not None:
                if successor not in index:
                    index[successor] = low[successor] = len(index)
                    stack.append(successor)
                    work.append((successor, iter(sorted(graph[successor]))))
                elif successor in stack:
                    low[node] = min(low[node], index[successor])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    circles.append(sorted(component))
    return circles


def test_import_circles_are_found():
    assert _import_circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [
        ["a", "b", "c"]]
    assert _import_circles({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []


def test_no_module_imports_itself_back():
    modules = _module_names()
    assert len(modules) > 50, sorted(modules)
    graph = {name: _module_imports(name, path, modules) for name, path in modules.items()}
    assert sum(map(len, graph.values())) > 100, "the import graph is nearly empty"
    assert _import_circles(graph) == []


#: The longest a module may be, lines (``find src -name '*.py' | xargs wc -l``).
MODULE_MAX_LINES = 400


def test_no_module_is_over_400_lines():
    sources = sorted((ROOT / "src").rglob("*.py"))
    assert len(sources) > 50, sources
    lengths = {str(path.relative_to(ROOT)): len(path.read_text(encoding="utf-8").splitlines())
               for path in sources}
    long = {path: lines for path, lines in lengths.items() if lines > MODULE_MAX_LINES}
    assert not long, f"over {MODULE_MAX_LINES} lines (cut it along its seams): {long}"


#: The error base of each product package (its ``errors.py``).
ERROR_BASES = {GROUND: "MsgsUtilError", "ptc_controller": "ControllerError",
               "ptc_baxter_sim": "SimulatedRobotError", "ptc_trajectory": "TrajectoryError",
               TOP: "BringupError"}


@pytest.mark.parametrize("package", sorted(ERROR_BASES))
def test_every_error_derives_from_its_package_base(package):
    root = importlib.import_module("ptc_msgs_util.errors").PtcError
    base = getattr(importlib.import_module(f"{package}.errors"), ERROR_BASES[package])
    assert issubclass(base, root), base.__mro__
    errors = []
    for name in _module_names():
        if name.split(".")[0] != package:
            continue
        module = importlib.import_module(name)
        errors += [member for _, member in inspect.getmembers(module, inspect.isclass)
                   if issubclass(member, BaseException) and member.__module__ == name]
    assert base in errors
    outside = [error for error in errors if not issubclass(error, base) and error is not root]
    assert not outside, [f"{error.__module__}.{error.__qualname__}" for error in outside]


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


def test_pip_only_dependencies_are_named_where_a_full_install_is_described():
    guide = (ROOT / "docs" / "ros-nodes.md").read_text(encoding="utf-8")
    assert "On a full ROS 2 Jazzy install" in guide
    for name in PIP_ONLY:
        assert re.search(rf"\b{name}\b.*pip|pip.*\b{name}\b", guide), name


#: Where the tests of each package live (not named as the packages: on sys.path, a folder
#: named ptc_msgs_util would shadow the package); test/suite/ holds what spans packages.
TEST_FOLDERS = {GROUND: "msgs_util", "ptc_controller": "controller",
                "ptc_baxter_sim": "baxter_sim", "ptc_trajectory": "trajectory",
                TOP: "bringup", TOOLS: "suite"}


def test_tests_mirror_the_packages():
    tests = ROOT / "test"
    assert not sorted(tests.glob("test_*.py")), "a test outside the package folders"
    folders = {path.parent.name for path in tests.rglob("test_*.py")}
    assert folders <= set(TEST_FOLDERS.values()), folders - set(TEST_FOLDERS.values())
    for package, folder in TEST_FOLDERS.items():
        assert not (tests / package).exists(), f"test/{package}/ would shadow the package"
        if package != TOOLS:
            assert sorted((tests / folder).glob("test_*.py")), f"no tests in test/{folder}/"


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


#: What recording and analysis need and a robot's nodes must not load.
RECORDING_AND_ANALYSIS = {"rosbags", "mcap", "matplotlib", "pyarrow", "ray"}


@pytest.mark.parametrize("node", [f"{role}.node" for role in ROLES])
def test_the_nodes_a_robot_runs_load_no_recording_or_analysis_library(node):
    """A robot's nodes import no rosbags, mcap, matplotlib, pyarrow or ray.

    The controller pointed at a real Baxter, the simulated robot and the reference, though
    ``ptc_msgs_util`` also holds the recorder and the analysis (docs/architecture.md).
    """
    probe = (f"import sys, {node}\n"
             "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                            timeout=120, check=True)
    loaded = set(result.stdout.split())
    assert f"{node.split('.')[0]}" in loaded  # the probe did import the node
    assert not loaded & RECORDING_AND_ANALYSIS, sorted(loaded & RECORDING_AND_ANALYSIS)


#: Creating an input anywhere but the input boundary (:mod:`ptc_msgs_util.ros.ingress`).
INPUT_CALL = re.compile(r"\.(create_subscription|create_service|add_on_set_parameters_callback)\(")


@pytest.mark.parametrize("package", [p for p in PACKAGES if p != TOOLS])
def test_every_input_goes_through_the_input_boundary(package):
    """No node makes a subscription, a service or a parameters callback of its own.

    Each goes through ``Ingress`` (parse, check, then hand over; anything raised is a
    counted refusal), so no input of any node can reach its loop unguarded.  The tools
    (load generators) are strangers themselves and may.
    """
    boundary = ROOT / "src" / GROUND / GROUND / "ros" / "ingress.py"
    assert INPUT_CALL.search(boundary.read_text(encoding="utf-8")), "the boundary makes none"
    for path in _sources(package):
        if path == boundary:
            continue
        found = INPUT_CALL.search(path.read_text(encoding="utf-8"))
        assert not found, f"{path.relative_to(ROOT)}: {found.group(0)} outside the boundary"
