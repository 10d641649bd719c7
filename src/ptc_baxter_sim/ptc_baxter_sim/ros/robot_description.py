"""``/robot_description``: the robot's URDF, latched, as a real Baxter's setup publishes it.

``robot_state_publisher`` and RViz on a full ROS install read the description from this
topic (std_msgs/String, TRANSIENT_LOCAL, depth 1): published once at start-up, a reader
that joins later still gets it.  The text is the URDF the plant's model was built from.
"""

from __future__ import annotations

from pathlib import Path

from rclpy.node import Node
from rclpy.publisher import Publisher
from std_msgs.msg import String

from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import default_urdf_path
from ptc_msgs_util.ros import qos


def publish_robot_description(node: Node, urdf_path: str = "") -> Publisher:
    """Publish the URDF (``urdf_path``, empty: example-robot-data's) latched; the publisher.

    Keep the publisher: its history is what later readers receive.
    """
    text = Path(urdf_path or default_urdf_path()).read_text(encoding="utf-8")
    publisher = node.create_publisher(String, baxter.TOPIC_ROBOT_DESCRIPTION, qos.LATCHED)
    publisher.publish(String(data=text))
    return publisher
