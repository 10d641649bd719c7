"""Node parameters as data: one table per node.

The table is the single place a node's parameter names, defaults, meanings and limits are
written.

The nodes declare their tables with ROS (:mod:`ptc_msgs_util.ros.params`: descriptors with
ranges, validation at every set); the command line (``ptc demo``) turns values into the
``--ros-args -p name:=value`` overrides of a node with :func:`parameter_arguments`; analysis
takes a node's defaults from the same table.  Pure: no ROS import.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ptc_msgs_util.errors import ParameterError


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default (its type fixes the parameter type), meaning, limits.

    Attributes:
        name: the ROS parameter name.
        default: the value it starts with; bool, int, float, str or a list of them.
        description: what it means, with its unit.
        minimum, maximum: inclusive range of a number (None: unbounded on that side).
        choices: the allowed values of a string (empty: any).
        read_only: set at start-up only (``-p`` or a parameter file), not at run time.
        any_type: a value of another type is accepted too and read as text (``-p
            cpu_affinity:=3`` is an integer to ROS, but means the text "3").
    """

    name: str
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = False
    any_type: bool = False


def defaults(specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """Name -> default of every spec."""
    return {spec.name: spec.default for spec in specs}


def yaml_value(value: Any) -> str:
    """``value`` as ROS reads a ``-p name:=value`` value (YAML).

    Strings quoted, booleans true/false, lists in brackets.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(yaml_value(item) for item in value) + "]"
    if isinstance(value, float):
        return json.dumps(value)  # shortest repr that reads back exactly; always has a '.'/e
    return str(value)


#: Parameters every ROS node declares itself (rclpy), valid ``-p`` overrides of any node.
ROS_DECLARED = ("use_sim_time",)


def parameter_arguments(specs: Iterable[ParameterSpec], values: Mapping[str, Any]) -> list[str]:
    """``-p name:=value`` pairs for ``values``, checked against the node's table.

    Raises:
        KeyError: a name neither the table nor ROS (:data:`ROS_DECLARED`) declares.
    """
    declared = {spec.name for spec in specs} | set(ROS_DECLARED)
    unknown = sorted(set(values) - declared)
    if unknown:
        raise KeyError(f"not parameters of this node: {unknown}")
    arguments: list[str] = []
    for name, value in values.items():
        arguments += ["-p", f"{name}:={yaml_value(value)}"]
    return arguments


def load_parameter_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """The ``ros__parameters`` of every node of a ROS 2 parameter file (``--params-file``).

    Node keys as written (``pt_controller``, ``/ns/pt_controller``, ``/**``); namespaces
    nested as keys are joined with ``/``.

    Raises:
        ValueError: the file is not YAML or holds no ``ros__parameters``; names the file.
    """
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(f"{path}: not a readable parameter file ({error})") from None
    found: dict[str, dict[str, Any]] = {}

    def visit(entry: Any, key: str) -> None:
        if not isinstance(entry, dict):
            return
        for name, value in entry.items():
            if name == "ros__parameters" and isinstance(value, dict):
                found[key or "/"] = value
            else:
                visit(value, f"{key}/{name}".replace("//", "/") if key else str(name))

    visit(document, "")
    if not found:
        raise ParameterError(f"{path}: no ros__parameters in it (a ROS 2 parameter file has "
                         "<node>: {ros__parameters: {name: value}})")
    return found
