"""A minimal commander of one's own for the simulated (or the real) Baxter's right arm.

Holds the arm where it finds it with a joint-space PD in torque, one command per joint
state.  Plain rclpy and the standard message types, nothing of this suite's code:

    python docs/examples/hold_commander.py --duration 5     # ROS_DOMAIN_ID as the robot's

What the robot asks of a commander (docs/ros-nodes.md, "Writing a commander"):
- QoS: RELIABLE, VOLATILE, KEEP_LAST (depth 10 is plenty) on both topics.
- Joints by name: /robot/joint_states carries all 17 of Baxter's joints; the command names
  the seven right-arm joints it sets (any order).
- Each command stamped with the header.stamp of the joint state it answers: the robot
  measures freshness and round trip by it (an unstamped command is applied, but counted).
- Gravity: the robot compensates it itself (as Baxter does) unless
  /robot/limb/right/suppress_gravity_compensation is published.
"""

import argparse
import json
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

ARM = ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2"]
KP = [30.0, 30.0, 20.0, 20.0, 5.0, 5.0, 2.0]  # Nm/rad
KD = [3.0, 3.0, 2.0, 2.0, 0.5, 0.5, 0.2]  # Nm s/rad
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class HoldCommander(Node):
    def __init__(self) -> None:
        super().__init__("hold_commander")
        self.hold = None  # the position to hold: the first state's, rad
        self.answered = 0
        self.commands = self.create_publisher(JointState, "/robot/limb/right/joint_command", QOS)
        self.create_subscription(JointState, "/robot/joint_states", self.on_state, QOS)

    def on_state(self, state: JointState) -> None:
        index = {name: i for i, name in enumerate(state.name)}
        if any(name not in index for name in ARM) or len(state.velocity) != len(state.name):
            return  # not the arm's full state
        q = [state.position[index[name]] for name in ARM]
        dq = [state.velocity[index[name]] for name in ARM]
        if self.hold is None:
            self.hold = q
        command = JointState(name=ARM)
        command.header.stamp = state.header.stamp  # the state it answers
        command.effort = [kp * (h - x) - kd * v
                          for kp, kd, h, x, v in zip(KP, KD, self.hold, q, dq, strict=True)]
        self.commands.publish(command)
        self.answered += 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="seconds to command")
    args = parser.parse_args()
    rclpy.init()
    node = HoldCommander()
    end = time.monotonic() + args.duration
    while rclpy.ok() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(json.dumps({"answered": node.answered, "hold": node.hold}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
