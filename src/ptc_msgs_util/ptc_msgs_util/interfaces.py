"""A node's topics and services as data: one table per node, beside its parameter table.

The tables say what each node publishes, subscribes to and serves, with the message type
(and the type it takes with ``command_type:=baxter_core_msgs``, where that differs) and
when the node has it at all.  ``docs/nodes/`` is generated from them and the parameter
tables (``python -m ptc_tools.node_docs``), and the ROS tests check the live graph against
them, so the pages, the tables and the nodes agree.  Pure: no ROS import.
"""

from __future__ import annotations

from dataclasses import dataclass

from ptc_msgs_util.baxter import TOPIC_DIAGNOSTICS
from ptc_msgs_util.parameter_history import TOPIC_PARAMETERS

PUBLISHES, SUBSCRIBES, SERVES = "publishes", "subscribes", "serves"


@dataclass(frozen=True)
class TopicSpec:
    """One topic a node publishes or subscribes to, or one service it serves.

    Attributes:
        name: the topic's (or service's) name; ``~/x`` is under the node's name.
        role: PUBLISHES, SUBSCRIBES or SERVES.
        type: the message (or service) type, ``package/msg/Name``.
        description: what goes on it, with units and rates.
        baxter_type: its type with ``command_type:=baxter_core_msgs`` ("" : the same).
        condition: when the node has it ("": always, with its default parameters).
    """

    name: str
    role: str
    type: str
    description: str
    baxter_type: str = ""
    condition: str = ""


#: What every suite node publishes (:class:`~ptc_msgs_util.ros.parameter_record.ParameterRecord`).
PARAMETERS_TOPIC = TopicSpec(
    TOPIC_PARAMETERS, PUBLISHES, "rcl_interfaces/msg/ParameterEvent",
    "latched (TRANSIENT_LOCAL, 1000 deep): the node's parameters at start-up, then each "
    "accepted set")


def status_topics(status_name: str) -> tuple[TopicSpec, ...]:
    """What every suite node publishes: its /diagnostics status and its parameters."""
    return (
        TopicSpec(TOPIC_DIAGNOSTICS, PUBLISHES, "diagnostic_msgs/msg/DiagnosticArray",
                  f"1 Hz: the status `{status_name}` (names and keys in "
                  "`ptc_msgs_util/status.py`)"),
        PARAMETERS_TOPIC,
    )
