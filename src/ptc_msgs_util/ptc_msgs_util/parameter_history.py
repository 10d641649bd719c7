"""A run's parameters as recorded data: what each node ran with, and when that changed.

Every suite node, however it was started (``ros2 run``, launch, ``ptc demo``), publishes its
effective parameters on ``/ptc/parameters`` (``rcl_interfaces/msg/ParameterEvent``, latched:
RELIABLE, TRANSIENT_LOCAL, KEEP_LAST :data:`PARAMETER_RECORD_DEPTH`): one event at start-up
listing every parameter in ``new_parameters``, then one per accepted ``ros2 param set`` with
the new values in ``changed_parameters``, each stamped with the node's clock (the clock of its
joint-state stamps).  A recorder that joins late still receives the whole history.  ROS's own
``/parameter_events`` carries the same changes (and the declarations, for a recorder that was
already running); a bag may hold either or both.

This module turns the recorded events into per-parameter timelines and answers "what was
the value at stamp t".  Events are read through attributes only (``stamp.sec``, ``node``,
``new_parameters[i].name``, ``.value.type``, ``.value.double_value`` ...), so rclpy messages
and rosbags' deserialised messages both work.  Pure: no ROS import.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

#: The suite's latched parameter topic.
TOPIC_PARAMETERS = "/ptc/parameters"
#: ROS's standard parameter event topic (every node publishes its declarations and sets).
TOPIC_PARAMETER_EVENTS = "/parameter_events"
PARAMETER_EVENT_TYPE = "rcl_interfaces/msg/ParameterEvent"
#: Events a node keeps for late joiners: its start-up event and the next 999 sets.
PARAMETER_RECORD_DEPTH = 1000

#: rcl_interfaces/msg/ParameterType -> the ParameterValue field holding the value.
VALUE_FIELDS = {
    1: "bool_value", 2: "integer_value", 3: "double_value", 4: "string_value",
    5: "byte_array_value", 6: "bool_array_value", 7: "integer_array_value",
    8: "double_array_value", 9: "string_array_value",
}
_NS_PER_S = 1_000_000_000


def parameter_value(value: Any) -> Any:
    """The Python value of a ``rcl_interfaces/msg/ParameterValue`` (None if NOT_SET)."""
    field_name = VALUE_FIELDS.get(int(value.type))
    if field_name is None:
        return None
    found = getattr(value, field_name)
    if int(value.type) >= 5:  # arrays (numpy arrays in rosbags, array.array in rclpy)
        return [item.item() if hasattr(item, "item") else item for item in found]
    return found.item() if hasattr(found, "item") else found


@dataclass(frozen=True)
class ParameterChange:
    """One recorded value of one node's parameter.

    Attributes:
        stamp_ns: the event's stamp (the node's clock), ns.
        node: the node's fully qualified name (``/pt_controller``).
        name: the parameter.
        value: its value from then on.
        topic: where it was recorded (``/ptc/parameters`` or ``/parameter_events``).
    """

    stamp_ns: int
    node: str
    name: str
    value: Any
    topic: str


def changes_of_event(event: Any, topic: str) -> list[ParameterChange]:
    """The values a ``ParameterEvent`` sets (new and changed parameters; deletions ignored)."""
    stamp = int(event.stamp.sec) * _NS_PER_S + int(event.stamp.nanosec)
    return [ParameterChange(stamp, str(event.node), str(parameter.name),
                            parameter_value(parameter.value), topic)
            for parameter in list(event.new_parameters) + list(event.changed_parameters)]


class ParameterHistory:
    """Per node and parameter, the recorded values in stamp order.

    Consecutive events with the same value (one set seen on both topics, a start-up event
    repeating a declaration) collapse into the first.
    """

    def __init__(self, changes: Iterable[ParameterChange]) -> None:
        ordered = sorted(changes, key=lambda change: change.stamp_ns)
        self._timelines: dict[tuple[str, str], list[ParameterChange]] = {}
        for change in ordered:
            timeline = self._timelines.setdefault((change.node, change.name), [])
            if not timeline or timeline[-1].value != change.value:
                timeline.append(change)

    def __bool__(self) -> bool:
        return bool(self._timelines)

    def nodes_with(self, names: Iterable[str]) -> list[str]:
        """The nodes that recorded every one of ``names``, sorted."""
        wanted = set(names)
        by_node: dict[str, set[str]] = {}
        for node, name in self._timelines:
            by_node.setdefault(node, set()).add(name)
        return sorted(node for node, have in by_node.items() if wanted <= have)

    def timeline(self, node: str, name: str) -> list[ParameterChange]:
        """The values of ``node``'s parameter ``name``, oldest first (empty: none recorded)."""
        return list(self._timelines.get((node, name), ()))

    def at(self, node: str, name: str, stamp_ns: int) -> ParameterChange | None:
        """The value in effect at ``stamp_ns``: the last change at or before it.

        Before the first recorded change, the first one (a node's start-up event is its
        value from the start); None if nothing was recorded.
        """
        timeline = self._timelines.get((node, name))
        if not timeline:
            return None
        current = timeline[0]
        for change in timeline[1:]:
            if change.stamp_ns > stamp_ns:
                break
            current = change
        return current

    def changes_after(self, node: str, name: str, stamp_ns: int) -> list[ParameterChange]:
        """The changes of the value strictly after ``stamp_ns``."""
        return [change for change in self._timelines.get((node, name), ())[1:]
                if change.stamp_ns > stamp_ns]
