"""A gripper client as a user writes one for the real robot (run as a process by the tests).

``python gripper_client.py baxter|std``: on the domain of its environment, waits for the
right gripper's state, then sends calibrate, grip, four bad commands and release, and prints
one JSON line: the gripper state after each good command, and (Baxter's types) the latest
``/robot/state`` and gravity SEAJointState, and ``/robot/state`` through an E-stop
(``set_super_stop``), a refused enable, a reset and an enable.  With ``baxter`` it uses
baxter_core_msgs (EndEffectorCommand/State, AssemblyState, SEAJointState) exactly as a
real-robot client would; with ``std`` the std_msgs/String JSON fallback.
"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

COMMAND = "/robot/end_effector/right_gripper/command"
STATE = "/robot/end_effector/right_gripper/state"
GRIPPER_ID = 65538
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def main() -> int:
    baxter_types = sys.argv[1] == "baxter"
    rclpy.init()
    node = Node("gripper_client")
    latest: dict = {}
    if baxter_types:
        from baxter_core_msgs.msg import (
            AssemblyState,
            EndEffectorCommand,
            EndEffectorState,
            SEAJointState,
        )

        def on_state(message) -> None:
            latest["gripper"] = {"gripping": int(message.gripping),
                                 "calibrated": int(message.calibrated),
                                 "position": float(message.position),
                                 "sequence": int(message.command_sequence),
                                 "stamp": message.timestamp.sec + message.timestamp.nanosec * 1e-9}

        node.create_subscription(EndEffectorState, STATE, on_state, RELIABLE)
        node.create_subscription(AssemblyState, "/robot/state", lambda m: latest.__setitem__(
            "assembly", {"ready": m.ready, "enabled": m.enabled, "stopped": m.stopped,
                         "error": m.error, "estop_button": int(m.estop_button),
                         "estop_source": int(m.estop_source)}), RELIABLE)
        node.create_subscription(
            SEAJointState, "/robot/limb/right/gravity_compensation_torques",
            lambda m: latest.__setitem__("sea", {"names": list(m.name),
                                                 "gravity_model_effort":
                                                     list(m.gravity_model_effort)}), RELIABLE)
        publisher = node.create_publisher(EndEffectorCommand, COMMAND, RELIABLE)

        def send(command: str, args: str = "", gripper_id: int = GRIPPER_ID,
                 sequence: int = 0) -> None:
            publisher.publish(EndEffectorCommand(id=gripper_id, command=command, args=args,
                                                 sender="gripper_client", sequence=sequence))
        bad = [lambda: send("squeeze"), lambda: send("go", "{oops"),
               lambda: send("grip", gripper_id=131073), lambda: send("go", '{"position": 300}')]
    else:
        def on_state(message) -> None:
            state = json.loads(message.data)
            latest["gripper"] = {"gripping": int(state["gripping"]),
                                 "calibrated": int(state["calibrated"]),
                                 "position": float(state["position"]),
                                 "sequence": int(state["command_sequence"]),
                                 "stamp": state["timestamp_ns"] * 1e-9}

        node.create_subscription(String, STATE, on_state, RELIABLE)
        publisher = node.create_publisher(String, COMMAND, RELIABLE)

        def send(command: str, args: str = "", gripper_id: int = GRIPPER_ID,
                 sequence: int = 0) -> None:
            publisher.publish(String(data=json.dumps(
                {"id": gripper_id, "command": command, "args": args,
                 "sender": "gripper_client", "sequence": sequence})))
        bad = [lambda: send("squeeze"), lambda: send("go", "{oops"),
               lambda: send("grip", gripper_id=131073),
               lambda: publisher.publish(String(data="not json"))]

    def spin(seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)

    def wait(predicate, timeout_s: float = 30.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out; latest: {latest}")
            rclpy.spin_once(node, timeout_sec=0.01)

    wait(lambda: "gripper" in latest and publisher.get_subscription_count() > 0)
    spin(0.5)  # both sides of the command topic matched
    after = {}
    for sequence, command in enumerate(("calibrate", "grip"), start=1):
        send(command, sequence=sequence)
        wait(lambda s=sequence: latest["gripper"]["sequence"] == s)
        after[command] = dict(latest["gripper"])
    for send_bad in bad:
        send_bad()
    spin(0.5)
    after["after bad commands"] = dict(latest["gripper"])
    send("release", sequence=3)
    wait(lambda: latest["gripper"]["sequence"] == 3)
    after["release"] = dict(latest["gripper"])
    estop = {}
    if baxter_types:  # the E-stop as a real-robot client drives it (baxter_interface's)
        from std_msgs.msg import Bool, Empty

        wait(lambda: "assembly" in latest and "sea" in latest)
        estop["before"] = dict(latest["assembly"])
        stop = node.create_publisher(Empty, "/robot/set_super_stop", RELIABLE)
        reset = node.create_publisher(Empty, "/robot/set_super_reset", RELIABLE)
        enable = node.create_publisher(Bool, "/robot/set_super_enable", RELIABLE)
        wait(lambda: min(p.get_subscription_count() for p in (stop, reset, enable)) > 0)
        spin(0.5)
        stop.publish(Empty())
        wait(lambda: latest["assembly"]["stopped"])
        enable.publish(Bool(data=True))  # refused while stopped
        spin(0.5)
        estop["stopped, enable refused"] = dict(latest["assembly"])
        reset.publish(Empty())  # topics are not ordered among themselves: see it, then enable
        wait(lambda: not latest["assembly"]["stopped"])
        enable.publish(Bool(data=True))
        wait(lambda: latest["assembly"]["enabled"] and not latest["assembly"]["stopped"])
        estop["reset and enabled"] = dict(latest["assembly"])
    print(json.dumps({"after": after, "assembly": estop.get("before"),
                      "sea": latest.get("sea"), "estop": estop}))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
