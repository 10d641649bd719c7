"""Declaring a node's parameter table (:mod:`ptc_msgs_util.parameters`) with ROS.

Every parameter gets a description and, where it has one, a range that ROS enforces on
every set (at start-up from a YAML file or ``-p``, and at run time).  Choices and cross-field
rules are checked by the node's own validator through :func:`validating_callback`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.node_help import type_hint
from ptc_msgs_util.parameters import ParameterSpec


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """The ROS descriptor of ``spec``.

    Its description (with the choices), read-only flag and a range of the parameter's own
    type (none for booleans, strings and lists).
    """
    text = spec.description
    if spec.choices:
        text += f" (one of: {', '.join(spec.choices)})"
    result = ParameterDescriptor(description=text, read_only=spec.read_only,
                                 dynamic_typing=spec.any_type)
    if spec.minimum is None and spec.maximum is None or isinstance(spec.default, bool):
        return result
    if isinstance(spec.default, int):
        low = int(spec.minimum) if spec.minimum is not None else -(2**63)
        high = int(spec.maximum) if spec.maximum is not None else 2**63 - 1
        result.integer_range = [IntegerRange(from_value=low, to_value=high, step=0)]
    elif isinstance(spec.default, float):
        low = float(spec.minimum) if spec.minimum is not None else -sys.float_info.max
        high = float(spec.maximum) if spec.maximum is not None else sys.float_info.max
        result.floating_point_range = [FloatingPointRange(from_value=low, to_value=high,
                                                          step=0.0)]
    return result


def declare(node: Node, specs: Sequence[ParameterSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the values it starts with.

    Raises:
        ValueError: a start-up value outside its range or choices (the message names it).
    """
    values: dict[str, Any] = {}
    for spec in specs:
        try:
            parameter = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except InvalidParameterTypeException as error:
            given = getattr(node, "_parameter_overrides", {}).get(spec.name)  # rclpy 7.1
            hint = type_hint(spec, given.value) if given is not None else ""
            raise ParameterError(f"parameter '{spec.name}': {error}"
                                 f"{'; ' + hint if hint else ''}") from None
        except Exception as error:  # rclpy raises several exception types here
            raise ParameterError(f"parameter '{spec.name}': {error}") from None
        values[spec.name] = parameter.value
        if spec.choices and parameter.value not in spec.choices:
            raise ParameterError(f"parameter '{spec.name}' must be one of {list(spec.choices)}, "
                             f"got {parameter.value!r}")
    return values


def validating_callback(
    specs: Sequence[ParameterSpec],
    current: Callable[[], dict[str, Any]],
    validate: Callable[[dict[str, Any]], None],
    apply: Callable[[dict[str, Any]], None],
) -> Callable[[list[Parameter]], SetParametersResult]:
    """An on-set-parameters callback that validates before it applies.

    Choices, then ``validate(new_values)`` (raises ValueError with the reason), then
    ``apply(new_values)``; rejections carry the reason.
    """
    by_name = {spec.name: spec for spec in specs}

    def callback(parameters: list[Parameter]) -> SetParametersResult:
        values = dict(current())
        for parameter in parameters:
            spec = by_name.get(parameter.name)
            if spec is not None and spec.choices and parameter.value not in spec.choices:
                return SetParametersResult(
                    successful=False,
                    reason=f"{parameter.name} must be one of {list(spec.choices)}")
            values[parameter.name] = parameter.value
        try:
            validate(values)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        apply(values)
        return SetParametersResult(successful=True)

    return callback
