"""The robot node's ROS parts apart from its loop (:mod:`ptc_baxter_sim.node`).

joint_state_output  /robot/joint_states (and /clock in lock-step), into the round-trip ring
command_input       the torque commands: taken with their GID, read, checked, leased
commander_names     the command publishers' names, and the lease as /diagnostics names it
gripper_topics      the gripper's commands in and state out
assembly_state      /robot/state (Baxter's types)
gravity_output      the robot's gravity compensation topic
robot_status        the loop status as a /diagnostics message
lockstep            the wait for a state's answer in lock-step
readers_handshake   the start-up wait for the states' readers
final_acks          the wait, at exit, for the readers to acknowledge the last messages
baxter_types        baxter_core_msgs' types, from the user's workspace
"""
