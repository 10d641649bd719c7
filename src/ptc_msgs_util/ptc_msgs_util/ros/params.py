"""Declaring node parameters from a table, with descriptors, ranges and choices.

Every parameter gets a description and, where it has one, a range that ROS enforces on
every set (at start-up from a YAML file or ``-p``, and at run time).  Choices and cross-field
rules are checked by the node's own validator through :func:`validating_callback`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default (its type fixes the parameter type), meaning, limits."""

    name: str
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        text = self.description
        if self.choices:
            text += f" (one of: {', '.join(self.choices)})"
        descriptor = ParameterDescriptor(description=text, read_only=self.read_only)
        if self.minimum is None and self.maximum is None or isinstance(self.default, bool):
            return descriptor
        if isinstance(self.default, int):
            low = int(self.minimum) if self.minimum is not None else -(2**63)
            high = int(self.maximum) if self.maximum is not None else 2**63 - 1
            descriptor.integer_range = [IntegerRange(from_value=low, to_value=high, step=0)]
        elif isinstance(self.default, float):
            low = float(self.minimum) if self.minimum is not None else -sys.float_info.max
            high = float(self.maximum) if self.maximum is not None else sys.float_info.max
            descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high,
                                                                  step=0.0)]
        return descriptor


def declare(node: Node, specs: Sequence[ParameterSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the values it starts with.

    Raises:
        ValueError: a start-up value outside its range or choices (the message names it).
    """
    values: dict[str, Any] = {}
    for spec in specs:
        try:
            parameter = node.declare_parameter(spec.name, spec.default, spec.descriptor())
        except Exception as error:  # rclpy raises several exception types here
            raise ValueError(f"parameter '{spec.name}': {error}") from None
        values[spec.name] = parameter.value
        if spec.choices and parameter.value not in spec.choices:
            raise ValueError(f"parameter '{spec.name}' must be one of {list(spec.choices)}, "
                             f"got {parameter.value!r}")
    return values


def validating_callback(
    specs: Sequence[ParameterSpec],
    current: Callable[[], dict[str, Any]],
    validate: Callable[[dict[str, Any]], None],
    apply: Callable[[dict[str, Any]], None],
) -> Callable[[list[Parameter]], SetParametersResult]:
    """An on-set-parameters callback: choices, then ``validate(new_values)`` (raises
    ValueError with the reason), then ``apply(new_values)``; rejections carry the reason."""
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
