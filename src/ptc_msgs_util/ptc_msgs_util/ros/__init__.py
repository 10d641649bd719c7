"""The suite's ROS 2 plumbing (rclpy).

QoS, parameters, the nodes' main, the lean wait, the Fast DDS profile, the message
conversions and the recorder node.  Everything else in ``ptc_msgs_util`` is pure.
"""
