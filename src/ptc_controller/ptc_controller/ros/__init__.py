"""The controller node's ROS parts apart from its loop (:mod:`ptc_controller.node`)."""
