"""The robot node's ROS parts apart from its loop (:mod:`ptc_baxter_sim.node`)."""
