"""``ros2 launch ptc_bringup pick_and_place.launch.py`` starts the nodes of ``ptc demo``.

``launch`` and ``launch_ros`` have no wheel, so most machines running this suite cannot
import them.  Here, whatever the machine:

- the file is installed where ``ros2 launch`` looks (``share/ptc_bringup/launch/``);
- it uses only names of the documented launch / launch_ros API (``DOCUMENTED_API``, from
  the Jazzy API pages), with only their documented parameters: a typo in a file that cannot
  run here is caught here;
- run against stand-ins of that API (made from the same table: an undocumented name or
  keyword fails), it builds the four nodes of ``ptc demo`` with ``ptc demo``'s parameters
  (``demo_nodes()`` for the demo's defaults), the robot last, and stops them in order.

Where ``launch`` and ``launch_ros`` import, the same comparison runs on the real actions,
and a short run through ``launch.LaunchService`` must produce a complete recording.
"""

from __future__ import annotations

import argparse
import ast
import importlib.util
import json
import math
import random
import sys
import types
from pathlib import Path

import pytest
import yaml

from ptc_bringup.demo import command as demo_command
from ptc_bringup.demo.nodes import NodeSpec, demo_nodes
from ptc_bringup.scenario_args import prepare_run

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT / "src" / "ptc_bringup" / "launch" / "pick_and_place.launch.py"
INSTALLED = ROOT / "install" / "ptc_bringup" / "share" / "ptc_bringup" / "launch" / SOURCE.name
LAUNCH_MODULES = ("launch", "launch_ros")

#: launch.Action's own keyword (every action takes it).
_ACTION = ("condition",)
#: What launch_ros.actions.Node passes on to launch.actions.ExecuteProcess / ExecuteLocal.
_EXECUTE_PROCESS = ("prefix", "cwd", "env", "additional_env", "shell", "sigterm_timeout",
                    "sigkill_timeout", "emulate_tty", "output", "output_format", "cached_output",
                    "log_cmd", "on_exit", "respawn", "respawn_delay", "respawn_max_retries")
#: The part of the launch / launch_ros API the launch file may use, as documented for Jazzy
#: (https://docs.ros.org/en/jazzy/p/launch/ and https://docs.ros.org/en/jazzy/p/launch_ros/):
#: module -> name -> (positional parameters, every parameter it takes by keyword).  Extend it
#: from the documentation when the launch file needs more.
DOCUMENTED_API: dict[str, dict[str, tuple[tuple[str, ...], tuple[str, ...]]]] = {
    "launch": {
        "LaunchDescription": (("initial_entities",), ("initial_entities", "deprecated_reason")),
        "LaunchContext": ((), ("argv", "noninteractive")),
        "LaunchService": ((), ("argv", "noninteractive", "debug")),
    },
    "launch.actions": {
        "DeclareLaunchArgument": (("name",), ("name", "default_value", "description", "choices",
                                              *_ACTION)),
        "EmitEvent": ((), ("event", *_ACTION)),
        "LogInfo": ((), ("msg", *_ACTION)),
        "OpaqueFunction": ((), ("function", "args", "kwargs", *_ACTION)),
        "RegisterEventHandler": (("event_handler",), ("event_handler", *_ACTION)),
        "SetLaunchConfiguration": (("name", "value"), ("name", "value", *_ACTION)),
        "Shutdown": ((), ("reason", *_ACTION)),
        "TimerAction": ((), ("period", "actions", "cancel_on_shutdown", *_ACTION)),
    },
    "launch.event_handlers": {
        "OnProcessExit": ((), ("target_action", "on_exit")),
    },
    "launch.events": {
        "matches_action": (("target_action",), ("target_action",)),
    },
    "launch.events.process": {
        "ShutdownProcess": ((), ("process_matcher",)),
    },
    "launch.substitutions": {
        "LaunchConfiguration": (("variable_name",), ("variable_name", "default")),
    },
    "launch_ros.actions": {
        "Node": ((), ("executable", "package", "name", "namespace", "exec_name", "parameters",
                      "remappings", "ros_arguments", "arguments", *_EXECUTE_PROCESS, *_ACTION)),
    },
}
#: Documented methods called on the objects (launch.Substitution.perform).
DOCUMENTED_METHODS = {"LaunchConfiguration": ("perform",)}


def _tree() -> ast.Module:
    return ast.parse(SOURCE.read_text(encoding="utf-8"))


def _launch_imports(tree: ast.Module) -> dict[str, tuple[str, str]]:
    """Local name -> (module, name) of every launch / launch_ros import of the file."""
    names = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            bad = [a.name for a in node.names if a.name.split(".")[0] in LAUNCH_MODULES]
            assert not bad, f"line {node.lineno}: import the names, not the modules: {bad}"
        elif isinstance(node, ast.ImportFrom) and node.module and \
                node.module.split(".")[0] in LAUNCH_MODULES:
            for alias in node.names:
                names[alias.asname or alias.name] = (node.module, alias.name)
    return names


def test_the_launch_file_is_installed_where_ros2_launch_finds_it():
    if not (ROOT / "install").is_dir():
        pytest.skip("no colcon workspace (install/): `make build` first")
    assert INSTALLED.is_file(), f"{INSTALLED} missing: `make build` (setup.py data_files)"
    assert INSTALLED.read_bytes() == SOURCE.read_bytes()


def test_the_launch_file_uses_only_the_documented_launch_api():
    tree = _tree()
    imported = _launch_imports(tree)
    assert {"Node", "LaunchDescription"} <= set(imported)
    for module, name in imported.values():
        assert name in DOCUMENTED_API.get(module, {}), f"{module}.{name} is not documented"
    calls = 0
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id in imported:
            module, name = imported[node.func.id]
            positional, keywords = DOCUMENTED_API[module][name]
            assert len(node.args) <= len(positional), \
                f"line {node.lineno}: {name} takes {len(positional)} positional arguments"
            for keyword in node.keywords:
                assert keyword.arg is not None, f"line {node.lineno}: **kwargs to {name}"
                assert keyword.arg in keywords, \
                    f"line {node.lineno}: {name}() has no documented parameter {keyword.arg!r}"
            calls += 1
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Call) and \
                isinstance(node.value.func, ast.Name) and node.value.func.id in imported:
            name = imported[node.value.func.id][1]
            assert node.attr in DOCUMENTED_METHODS.get(name, ()), \
                f"line {node.lineno}: {name}.{node.attr} is not documented"
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
                node.value.id in imported:
            raise AssertionError(f"line {node.lineno}: {node.value.id}.{node.attr}")
    assert calls >= 8
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in functions


# --- stand-ins of the documented API ---------------------------------------------------------

class _Documented:
    """A stand-in of a documented class or function: keeps its arguments, refuses others."""

    positional: tuple[str, ...] = ()
    keywords: tuple[str, ...] = ()

    def __init__(self, *args, **kwargs) -> None:
        name = type(self).__name__
        if len(args) > len(self.positional):
            raise TypeError(f"{name} takes {len(self.positional)} positional arguments")
        unknown = set(kwargs) - set(self.keywords)
        if unknown:
            raise TypeError(f"{name}() has no documented parameter {sorted(unknown)}")
        self.arguments = {**dict(zip(self.positional, args, strict=False)), **kwargs}

    def __getitem__(self, parameter: str):
        return self.arguments[parameter]


#: The stand-ins' methods (DOCUMENTED_METHODS): a LaunchConfiguration is the launch argument.
_METHODS = {"perform": lambda self, context: context.launch_configurations[self["variable_name"]]}


def _stand_in_modules() -> dict[str, types.ModuleType]:
    modules = {}
    for module_name, names in DOCUMENTED_API.items():
        module = types.ModuleType(module_name)
        for name, (positional, keywords) in names.items():
            methods = {m: _METHODS[m] for m in DOCUMENTED_METHODS.get(name, ())}
            setattr(module, name, type(name, (_Documented,), {
                "positional": positional, "keywords": keywords, **methods}))
        modules[module_name] = module
    for package in LAUNCH_MODULES:
        modules.setdefault(package, types.ModuleType(package))
    for module_name, module in list(modules.items()):
        parent, _, child = module_name.rpartition(".")
        if parent:
            modules.setdefault(parent, types.ModuleType(parent))
            setattr(modules[parent], child, module)
    return modules


def _load_launch_file(name: str = "pick_and_place_launch"):
    spec = importlib.util.spec_from_file_location(name, SOURCE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def with_stand_ins(monkeypatch):
    """The launch file, loaded against the stand-ins (never the real launch here)."""
    for name, module in _stand_in_modules().items():
        monkeypatch.setitem(sys.modules, name, module)
    return _load_launch_file("pick_and_place_launch_stand_ins")


def _declared(description) -> dict[str, _Documented]:
    entities = description["initial_entities"]
    return {e["name"]: e for e in entities if type(e).__name__ == "DeclareLaunchArgument"}


def _stand_in_actions(module, tmp_path: Path, **overrides: str) -> list:
    description = module.generate_launch_description()
    config = {name: argument["default_value"] for name, argument in
              _declared(description).items()}
    config.update(output_dir=str(tmp_path / "bag"), **overrides)
    opaque = [e for e in description["initial_entities"]
              if type(e).__name__ == "OpaqueFunction"]
    assert len(opaque) == 1
    context = types.SimpleNamespace(launch_configurations=config)
    return opaque[0]["function"](context)


def _demo_specs(bag_dir: Path) -> tuple[list[NodeSpec], dict]:
    """``demo_nodes()`` for ``ptc demo``'s defaults, as ``ptc demo`` calls it; its scenario."""
    parser = argparse.ArgumentParser()
    demo_command.add_arguments(parser)
    args = parser.parse_args([])
    scenario, _model, reference = prepare_run(args, "demo")
    duration = scenario.duration_s or reference.end_time_s
    q0 = reference.sample(0.0).position + math.radians(scenario.initial_offset_deg)
    specs = demo_nodes(args, scenario, q0, bag_dir.resolve(), duration, True, "RUN_INFO")
    return specs, {"scenario": scenario.describe(), "lockstep": False, "duration_s": duration}


def _split_run_info(arguments: list[str]) -> tuple[list[str], str | None]:
    """The arguments without ``-p run_info:=...``, and run_info's value."""
    for i in range(len(arguments) - 1):
        if arguments[i] == "-p" and arguments[i + 1].startswith("run_info:="):
            value = yaml.safe_load(arguments[i + 1][len("run_info:="):])
            return arguments[:i] + arguments[i + 2:], value
    return arguments, None


def _assert_demo_nodes(nodes: list[tuple[str, str, list[str]]], bag_dir: Path) -> None:
    """``nodes``: (package, executable, --ros-args ...) in start order."""
    specs, run_info = _demo_specs(bag_dir)
    assert [(package, executable) for package, executable, _ in nodes] == \
        [(s.package, s.executable) for s in specs]
    assert nodes[-1][1] == "baxter_sim"
    for (_, executable, arguments), spec in zip(nodes, specs, strict=True):
        actual, actual_info = _split_run_info(arguments)
        expected, _ = _split_run_info(spec.ros_arguments())
        assert actual == expected, executable
        if executable == "recorder":
            info = json.loads(actual_info)
            assert info.pop("source").startswith("ros2 launch ptc_bringup")
            assert info == json.loads(json.dumps(run_info))


def test_with_stand_ins_the_launch_file_starts_the_demo_nodes(with_stand_ins, tmp_path):
    actions = _stand_in_actions(with_stand_ins, tmp_path)
    kinds = [type(a).__name__ for a in actions]
    assert kinds[:4] == ["Node", "Node", "Node", "TimerAction"], kinds
    timer = actions[3]
    assert float(timer["period"]) > 0
    nodes = [*actions[:3], *timer["actions"]]
    for node in nodes:
        assert node["name"] == node["executable"]
        assert node["output"] == "screen"
        assert node["additional_env"] == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    _assert_demo_nodes([(n["package"], n["executable"], ["--ros-args", *n["ros_arguments"]])
                        for n in nodes], tmp_path / "bag")

    # Stopped in order: the robot's exit stops the controller, whose exit (like any other
    # node's) shuts the launch down.
    by_name = {n["executable"]: n for n in nodes}
    handlers = {h["event_handler"]["target_action"]["executable"]: h["event_handler"]["on_exit"]
                for h in actions[4:] if type(h).__name__ == "RegisterEventHandler"}
    assert set(handlers) == set(by_name)
    robot_exit = [a for a in handlers["baxter_sim"] if type(a).__name__ == "EmitEvent"]
    assert len(robot_exit) == 1
    event = robot_exit[0]["event"]
    assert type(event).__name__ == "ShutdownProcess"
    assert event["process_matcher"]["target_action"] is by_name["pt_controller"]
    for name in ("pt_controller", "pick_and_place", "recorder"):
        assert [type(a).__name__ for a in handlers[name]] == ["Shutdown"], name


def test_with_stand_ins_the_launch_arguments_reach_the_nodes(with_stand_ins, tmp_path):
    declared = _declared(with_stand_ins.generate_launch_description())
    assert {"record", "output_dir", "lockstep", "command_type", "initial_offset_deg",
            "duration_s", "realtime_priority", "start_delay_s", "allow_network"} <= set(declared)
    assert declared["output_dir"]["default_value"].startswith("bags/launch-")
    assert declared["command_type"]["choices"] == ["joint_state", "baxter_core_msgs"]
    actions = _stand_in_actions(with_stand_ins, tmp_path, record="false", duration_s="4",
                                initial_offset_deg="5", realtime_priority="0",
                                allow_network="true", command_type="baxter_core_msgs")
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    nodes += [n for a in actions if type(a).__name__ == "TimerAction" for n in a["actions"]]
    assert [n["executable"] for n in nodes] == ["pick_and_place", "pt_controller", "baxter_sim"]
    robot = " ".join(nodes[-1]["ros_arguments"])
    assert "duration_s:=4.0" in robot and "wait_for_subscribers:=1" in robot
    assert "realtime_priority:=0" in robot and "command_type:='baxter_core_msgs'" in robot
    assert "payload_mass_kg:=0.0" in robot
    assert all(n["additional_env"] == {} for n in nodes)


def test_with_stand_ins_the_payload_reaches_robot_and_controller(with_stand_ins, tmp_path):
    actions = _stand_in_actions(with_stand_ins, tmp_path, record="false", payload_kg="0.75",
                                payload_known="true")
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    nodes += [n for a in actions if type(a).__name__ == "TimerAction" for n in a["actions"]]
    by_name = {n["executable"]: " ".join(n["ros_arguments"]) for n in nodes}
    assert "payload_mass_kg:=0.75" in by_name["baxter_sim"]
    assert "payload_mass_kg:=0.75" in by_name["pt_controller"]
    assert "payload_known:=true" in by_name["pt_controller"]


def test_with_stand_ins_lockstep_gives_the_demo_lockstep_nodes(with_stand_ins, tmp_path):
    actions = _stand_in_actions(with_stand_ins, tmp_path, lockstep="true")
    robot = [n for a in actions if type(a).__name__ == "TimerAction" for n in a["actions"]][0]
    assert "clock_mode:='lockstep'" in robot["ros_arguments"]


def test_with_stand_ins_live_starts_the_live_view_first_on_its_port(with_stand_ins, tmp_path):
    assert {"live", "live_port"} <= set(_declared(with_stand_ins.generate_launch_description()))
    actions = _stand_in_actions(with_stand_ins, tmp_path, live="true", live_port="18777")
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    assert [n["executable"] for n in nodes] == ["live_view", "recorder", "pick_and_place",
                                                "pt_controller"]
    assert nodes[0]["package"] == "ptc_msgs_util"
    assert "port:=18777" in nodes[0]["ros_arguments"]
    plain = _stand_in_actions(with_stand_ins, tmp_path / "plain")
    assert "live_view" not in [a["executable"] for a in plain if type(a).__name__ == "Node"]


@pytest.mark.parametrize(("argument", "value", "message"), [
    ("live", "sometimes", "live must be true or false"),
    ("record", "maybe", "record must be true or false"),
    ("initial_offset_deg", "twenty", "initial_offset_deg must be a number"),
    ("payload_kg", "heavy", "payload_kg must be a number"),
    ("payload_known", "perhaps", "payload_known must be true or false"),
    ("realtime_priority", "high", "realtime-priority"),
])
def test_with_stand_ins_a_bad_launch_argument_is_an_error_naming_it(
        with_stand_ins, tmp_path, argument, value, message):
    with pytest.raises(ValueError, match=message):
        _stand_in_actions(with_stand_ins, tmp_path, **{argument: value})


def test_with_stand_ins_an_existing_bag_is_never_overwritten(with_stand_ins, tmp_path):
    (tmp_path / "bag").mkdir()
    with pytest.raises(ValueError, match="exists"):
        _stand_in_actions(with_stand_ins, tmp_path)


# --- the real launch / launch_ros, where they import -----------------------------------------

def _real_launch():
    reason = ("launch / launch_ros (with composition_interfaces) not importable: no wheel; a "
              "full ROS 2 Jazzy install has them (source it)")
    launch = pytest.importorskip("launch", reason=reason)
    pytest.importorskip("launch_ros", reason=reason)
    return launch


def test_the_real_launch_description_starts_the_demo_nodes(tmp_path):
    launch = _real_launch()
    from launch.actions import DeclareLaunchArgument, OpaqueFunction, TimerAction
    from launch.substitutions import TextSubstitution
    from launch.utilities import perform_substitutions
    from launch_ros.actions import Node

    description = _load_launch_file().generate_launch_description()
    context = launch.LaunchContext()
    context.launch_configurations["output_dir"] = str(tmp_path / "bag")
    for entity in description.entities:
        if isinstance(entity, DeclareLaunchArgument):
            entity.execute(context)  # the defaults, and the choices checked
    opaque = [e for e in description.entities if isinstance(e, OpaqueFunction)]
    assert len(opaque) == 1
    actions = opaque[0].execute(context)
    nodes = [a for a in actions if isinstance(a, Node)]
    nodes += [n for a in actions if isinstance(a, TimerAction) for n in a.actions]
    assert len(nodes) == 4

    def leading_text(node: Node) -> list[str]:
        """The command after the executable, up to the first non-text part."""
        words = []
        for part in node.cmd[1:]:
            if not all(isinstance(s, TextSubstitution) for s in part):
                break
            words.append(perform_substitutions(context, part))
        return words

    specs, _ = _demo_specs(tmp_path / "bag")
    found = []
    for node, spec in zip(nodes, specs, strict=True):
        assert perform_substitutions(context, node.output) == "screen"
        words = leading_text(node)
        found.append((node.node_package, node.node_executable,
                      words[:len(spec.ros_arguments())]))
    _assert_demo_nodes(found, tmp_path / "bag")


@pytest.mark.ros
def test_a_short_launch_records_a_complete_run(tmp_path, monkeypatch):
    launch = _real_launch()
    from launch.actions import SetLaunchConfiguration

    from ptc_msgs_util.bag import read_run
    from ptc_msgs_util.loop_summary import LoopSummary

    monkeypatch.setenv("ROS_DOMAIN_ID", str(random.randint(1, 101)))
    bag = tmp_path / "bag"
    settings = {"output_dir": str(bag), "duration_s": "3", "start_delay_s": "2"}
    description = _load_launch_file().generate_launch_description()
    service = launch.LaunchService()
    service.include_launch_description(launch.LaunchDescription(
        [*(SetLaunchConfiguration(k, v) for k, v in settings.items()),
         *description.entities]))
    assert service.run() == 0
    run = read_run(bag)
    loop = LoopSummary.from_statuses(run.extra["loop"])
    assert loop.timeouts == 0 and loop.states_published == 3000, loop
    lost = run.extra["lost_messages"]
    assert lost and not any(lost.values()), lost
