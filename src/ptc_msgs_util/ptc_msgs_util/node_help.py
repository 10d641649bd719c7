"""A node executable's ``--help`` and its start-up checks of ``-p`` overrides, from its tables.

Without ros2cli a user has no ``ros2 param list``: ``ros2 run <package> <node> --help`` (or
``-h``) prints the node's own tables (``SUMMARY``, ``PARAMETERS``, ``TOPICS``, ``LIMITS``,
the ones docs/nodes/ is generated from) as plain text and exits 0 without starting anything.

At start-up a ``-p name:=value`` that names no parameter of the node is refused with the
nearest known name (rclpy would ignore it: ``-p durration_s:=1.0`` ran the default), and a
value of the wrong type says what to write (``-p duration_s:=5`` is an INTEGER to ROS; the
parameter is a double: ``5.0``).  Pure: no ROS import.
"""

from __future__ import annotations

import difflib
import textwrap
from collections.abc import Iterable, Sequence
from types import ModuleType
from typing import Any

from ptc_msgs_util.interfaces import PUBLISHES, SERVES, SUBSCRIBES
from ptc_msgs_util.parameters import ParameterSpec

HELP_FLAGS = ("-h", "--help")
#: Parameters rclpy declares on every node (valid ``-p`` overrides of any node).
ROS_PARAMETERS = ("use_sim_time", "start_type_description_service")
#: Parameter name prefixes rclpy reads itself (QoS overrides of publishers/subscriptions).
ROS_PARAMETER_PREFIXES = ("qos_overrides.",)
WIDTH = 92


def wants_help(argv: Sequence[str]) -> bool:
    """Whether the user's arguments (those before ``--ros-args``) ask for help."""
    user = list(argv[1:])
    if "--ros-args" in user:
        user = user[:user.index("--ros-args")]
    return any(flag in user for flag in HELP_FLAGS)


def _range(spec: ParameterSpec) -> str:
    if spec.choices:
        return "one of: " + ", ".join(spec.choices)
    if spec.minimum is None and spec.maximum is None:
        return ""
    low = "-inf" if spec.minimum is None else f"{spec.minimum:g}"
    high = "inf" if spec.maximum is None else f"{spec.maximum:g}"
    return f"in [{low}, {high}]"


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, (list, tuple)):
        return f"list of {_type_name(value[0])}" if value else "list"
    return {int: "int", float: "double", str: "string"}.get(type(value), type(value).__name__)


def _block(title: str, rows: Iterable[tuple[str, str]]) -> list[str]:
    """``title``, then each row's head and its text indented below it."""
    rows = list(rows)
    if not rows:
        return []
    lines = ["", f"{title}:"]
    for head, text in rows:
        lines.append(f"  {head}")
        lines += textwrap.wrap(text, WIDTH, initial_indent="      ",
                               subsequent_indent="      ") if text else []
    return lines


def node_help(executable: str, tables: ModuleType) -> str:
    """The ``--help`` text of ``executable`` from its tables module (plain text)."""
    package = tables.__name__.split(".")[0]
    parameters: Sequence[ParameterSpec] = tables.PARAMETERS
    lines = [f"usage: ros2 run {package} {executable} [-h] [--ros-args [-p NAME:=VALUE ...] "
             "[--params-file FILE] [-r FROM:=TO ...]]", "",
             *textwrap.wrap(tables.SUMMARY, WIDTH), "",
             "-h, --help: this text, then exit (nothing starts).  Each node's page: "
             f"docs/nodes/{executable}.md."]
    lines += _block("parameters (-p NAME:=VALUE; a double needs its '.': 5.0)", (
        (f"{spec.name} ({_type_name(spec.default)}, default {spec.default!r}"
         f"{', ' + _range(spec) if _range(spec) else ''}"
         f"{', start-up only' if spec.read_only else ''})", spec.description)
        for spec in parameters))
    for role, title in ((PUBLISHES, "publishes"), (SUBSCRIBES, "subscribes to"),
                        (SERVES, "services")):
        lines += _block(title, (
            (f"{topic.name} [{topic.type}]", topic.description +
             (f" (only with {topic.condition})" if topic.condition else ""))
            for topic in tables.TOPICS if topic.role == role))
    lines += _block("input limits (past one, a message is refused and counted)", (
        (f"{row.topic}: {row.name} {row.value:g} {row.unit}", row.description)
        for row in tables.LIMITS.table))
    return "\n".join(lines) + "\n"


def _is_ros_parameter(name: str) -> bool:
    return name in ROS_PARAMETERS or name.startswith(ROS_PARAMETER_PREFIXES)


def command_line_parameters(argv: Sequence[str], node: str) -> list[str]:
    """The names given with ``-p``/``--param`` in the ``--ros-args`` of ``argv`` for ``node``.

    ``-p name:=value`` applies to every node of the process; ``-p node:name:=value`` only to
    the node named ``node``.
    """
    names, in_ros_args, args = [], False, list(argv)
    for index, arg in enumerate(args):
        if arg == "--ros-args":
            in_ros_args = True
        elif arg == "--":
            in_ros_args = False
        elif in_ros_args and arg in ("-p", "--param") and index + 1 < len(args):
            name = args[index + 1].split(":=", 1)[0]
            target, _, name = name.rpartition(":")
            if not target or target.lstrip("/") == node.lstrip("/"):
                names.append(name)
    return names


def unknown_parameter(name: str, declared: Iterable[str]) -> str:
    """The one line refusing ``name``: the nearest declared name, or how to list them."""
    declared = sorted(declared)
    near = difflib.get_close_matches(name, declared, n=1, cutoff=0.6)
    hint = f"did you mean '{near[0]}'?" if near else "none is close"
    return f"unknown parameter '{name}' given with -p ({hint}; --help lists them)"


def unknown_parameters(given: Iterable[str], declared: Iterable[str]) -> list[str]:
    """One refusal line per given name that is neither declared nor one of rclpy's own."""
    declared = set(declared)
    return [unknown_parameter(name, declared) for name in dict.fromkeys(given)
            if name not in declared and not _is_ros_parameter(name)]


def type_hint(spec: ParameterSpec, given: Any) -> str:
    """What to write instead of ``given`` for ``spec`` (empty when nothing better is known)."""
    default = spec.default
    if isinstance(default, bool):
        return "write true or false"
    if isinstance(default, float) and isinstance(given, int) and not isinstance(given, bool):
        return f"write {spec.name}:={float(given)!r} (a double needs its '.')"
    if isinstance(default, str) and spec.choices:
        return f"write one of: {', '.join(spec.choices)}"
    if isinstance(default, str):
        text = str(given).lower() if isinstance(given, bool) else given
        return f"quote it for YAML and the shell: -p \"{spec.name}:='{text}'\" (a text)"
    if isinstance(default, (list, tuple)) and default and isinstance(default[0], float):
        return f"write a list of doubles, each with its '.': {spec.name}:=[0.0, 1.5]"
    if isinstance(default, int):
        return f"write a whole number: {spec.name}:={default}"
    return ""
