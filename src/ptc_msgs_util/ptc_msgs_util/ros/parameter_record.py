"""Publishing a node's effective parameters on ``/ptc/parameters``.

Once at start-up, again after every accepted set; see :mod:`ptc_msgs_util.parameter_history`.
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterEvent
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ptc_msgs_util.parameter_history import PARAMETER_RECORD_DEPTH, TOPIC_PARAMETERS

#: Latched with history: a late joiner gets the start-up event and every change since.
PARAMETER_RECORD = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=PARAMETER_RECORD_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ParameterRecord:
    """Makes ``node``'s parameters part of every recording of the run.

    Construct it once the node has declared its parameters: it publishes all of them
    (``new_parameters``) and then, from a post-set callback, each accepted change
    (``changed_parameters``), stamped with the node's clock.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self._publisher = node.create_publisher(ParameterEvent, TOPIC_PARAMETERS,
                                                PARAMETER_RECORD)
        self.events_published = 0
        names = node.list_parameters([], 0).names
        self._publish(new=node.get_parameters(sorted(names)))
        node.add_post_set_parameters_callback(lambda parameters: self._publish(
            changed=parameters))

    def _publish(self, new: list[Parameter] = (), changed: list[Parameter] = ()) -> None:
        self._publisher.publish(ParameterEvent(
            stamp=self._node.get_clock().now().to_msg(),
            node=self._node.get_fully_qualified_name(),
            new_parameters=[parameter.to_parameter_msg() for parameter in new],
            changed_parameters=[parameter.to_parameter_msg() for parameter in changed]))
        self.events_published += 1
