"""The closed loop over ROS.

Timeout and re-arm, gravity compensation, agreement with the offline loop, lock-step
determinism, Baxter's own command message.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ros_harness import ros_args
from ros_streams import ArmStates, FakeRobotTalker, Statuses, suppress_publisher
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty
from std_srvs.srv import Trigger

from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.cdr import JointStateReader
from ptc_msgs_util.ros import qos

pytestmark = pytest.mark.ros

ARM = list(baxter.RIGHT_ARM_JOINTS)
PTC = str(Path(sys.executable).parent / "ptc")


def _start_loop(ros, readers: int = 1, **sim_parameters):
    """Start the loop.

    The robot starts once its joint states have the controller and the probe's ``readers``
    as subscribers, as ``ptc demo`` does: a reader still being matched
    when samples flow can be left without them for seconds (docs/known-limits.md, a reader
    that joins a running loop).
    """
    statuses = Statuses(ros.probe)
    ros.nodes.start("pick_and_place", "pick_and_place")
    ros.nodes.start("pt_controller", "pt_controller")
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(
        wait_for_subscribers=1 + readers, **sim_parameters))
    ros.probe.wait_for(lambda: statuses.controller("state", "") == "commanding",
                       what="the controller to command")
    return statuses


def test_command_timeout_holds_the_arm_and_rearm_resumes_tracking(ros):
    probe = ros.probe
    states = ArmStates(probe)
    for name in ("stop", "rearm"):
        probe.client(Trigger, f"/pt_controller/{name}")
    statuses = _start_loop(ros, readers=1, disturbance_amplitude_nm=0.1)
    probe.spin(3.0)  # past zeta T: tracking
    assert statuses.robot("mode") == "torque", (list(statuses.latest), len(states.stamps))
    assert probe.call(Trigger, "/pt_controller/stop").success
    stopped = time.monotonic()
    probe.wait_for(lambda: statuses.robot("mode") == "hold", 5.0, "the robot to hold")
    assert statuses.robot("timeouts") == "1"
    # The hold starts within the timeout (+ a tick) of the last command: the status we read
    # comes at 1 Hz, so only its consequence is timed: 0.3 s after the stop the arm is still.
    probe.spin(max(0.0, 0.3 - (time.monotonic() - stopped)))
    first = len(states.positions)
    probe.spin(2.0)
    held = states.since(first)
    drift = np.degrees(np.abs(held - held[0]).max())
    assert drift < 0.5, f"drift {drift:.3f} deg while holding"
    # Re-armed, the task restarts at t = 0 (reference from its start) from wherever the arm
    # is: the law takes over again and drives that new, larger error down.
    assert probe.call(Trigger, "/pt_controller/rearm").success
    probe.wait_for(lambda: statuses.robot("mode") == "torque", 5.0, "torque mode again")
    probe.spin(1.2)
    early = statuses.tracking()["window_max_abs_error_deg"]
    probe.spin(6.0)
    late = statuses.tracking()["window_max_abs_error_deg"]
    # Back to the residual of normal tracking under D = 0.1 sin 5t (~2.2 deg on the wrist).
    assert late < 3.0 and late < early, (early, late)
    assert statuses.robot("timeouts") == "1"  # no further timeout once re-armed


def _hold_still(probe, talker, seconds: float, suppress=None) -> None:
    """Send zero-torque commands at 100 Hz (and suppression at 10 Hz when given)."""
    deadline = time.monotonic() + seconds
    count = 0
    while time.monotonic() < deadline:
        talker.joint_state(ARM, effort=[0.0] * 7)
        if suppress is not None and count % 10 == 0:
            suppress.publish(Empty())
        count += 1
        probe.spin(0.01)


def test_robot_adds_gravity_compensation_unless_suppressed(ros):
    probe = ros.probe
    model = ArmModel()
    states = ArmStates(probe)
    gravity = []
    reader = JointStateReader()
    probe.node.create_subscription(
        JointState, baxter.TOPIC_GRAVITY_TORQUES,
        lambda data: gravity.append(np.array(reader.read(data).effort)), qos.CONTROL, raw=True)
    talker = FakeRobotTalker(probe, baxter.TOPIC_JOINT_COMMAND)
    suppress = suppress_publisher(probe)
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(disturbance_amplitude_nm=0.0,
                                                         wait_for_subscribers=1))
    talker.wait_for_reader()
    probe.wait_for(lambda: len(states.stamps) > 100, what="joint states")
    # Zero torque, no suppression: the robot compensates gravity itself; the arm stays.
    _hold_still(probe, talker, 0.5)
    first = len(states.positions)
    _hold_still(probe, talker, 1.0)
    still = states.since(first)
    assert np.degrees(np.abs(still - still[0]).max()) < 0.05
    np.testing.assert_allclose(gravity[-1], model.gravity(still[-1]), atol=0.05)
    assert np.abs(gravity[-1]).max() > 10.0  # the shoulder carries the arm
    # Suppressed at 10 Hz (> 5 Hz) with zero torque: nothing holds the arm; it falls.
    first = len(states.positions)
    _hold_still(probe, talker, 1.0, suppress)
    fallen = states.since(first)
    assert np.degrees(np.abs(fallen - fallen[0]).max()) > 2.0
    np.testing.assert_array_equal(gravity[-1], 0.0)


def test_with_the_controller_gravity_is_compensated_once(ros):
    """The controller carries G_hat and suppresses the robot's: the robot adds none."""
    probe = ros.probe
    gravity = []
    reader = JointStateReader()
    probe.node.create_subscription(
        JointState, baxter.TOPIC_GRAVITY_TORQUES,
        lambda data: gravity.append(np.array(reader.read(data).effort)), qos.CONTROL, raw=True)
    statuses = _start_loop(ros, readers=0, disturbance_amplitude_nm=0.0)
    probe.spin(3.0)
    assert statuses.robot("gravity_compensation") == "suppressed"
    assert len(gravity) > 20  # 100 Hz; a reader matched late misses the first ones
    np.testing.assert_array_equal(np.array(gravity), 0.0)  # never any gravity of its own
    # Had gravity been added twice, the arm would be ~20 deg off; it tracks.
    assert statuses.tracking()["window_max_abs_error_deg"] < 3.0


def _demo(tmp_path: Path, name: str, *extra: str) -> dict:
    out = tmp_path / name
    result = subprocess.run([PTC, "demo", "--no-plots", "--output", str(out), *extra],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return json.loads((out / "summary.json").read_text())


def _simulate(tmp_path: Path, *extra: str) -> dict:
    path = tmp_path / "offline.json"
    subprocess.run([PTC, "simulate", "--json", str(path), *extra], check=True,
                   capture_output=True, timeout=300)
    return json.loads(path.read_text())


#: Tolerance of ROS vs offline, deg.  The loops share the law, the plant and the reference;
#: they differ in the first tick (the robot holds with its own servo until the first
#: answer, the offline loop with gravity only) and, in real time, in the few stale ticks
#: (one period older commands).  Measured differences: < 0.001 deg lock-step, < 0.002 deg
#: real time; the tolerance leaves room for a loaded machine.
LOCKSTEP_TOLERANCE_DEG = 0.01
REALTIME_TOLERANCE_DEG = 0.05


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_ros_loop_reproduces_the_offline_loop(tmp_path, mode):
    extra = ("--duration", "4")
    ros_summary = _demo(tmp_path, mode, *extra, *(["--lockstep"] if mode == "lockstep" else []))
    offline = _simulate(tmp_path, *extra)
    tolerance = LOCKSTEP_TOLERANCE_DEG if mode == "lockstep" else REALTIME_TOLERANCE_DEG
    np.testing.assert_allclose(ros_summary["max_abs_error_deg"]["after_zeta_T"],
                               offline["max_abs_error_deg"]["after_zeta_T"], atol=tolerance)
    assert ros_summary["loop"]["timeouts"] == 0
    lost = ros_summary["lost_messages"]
    assert len(lost) == 4 and all(v == 0 for v in lost.values()), lost


def _recorded_states(bag: Path) -> list[bytes]:
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == baxter.TOPIC_JOINT_STATES]
        return [bytes(raw) for _, _, raw in reader.messages(connections=connections)]


def test_lockstep_runs_are_identical(tmp_path):
    first = _demo(tmp_path, "a", "--lockstep", "--duration", "1.5")
    second = _demo(tmp_path, "b", "--lockstep", "--duration", "1.5")
    a, b = _recorded_states(Path(first["bag"])), _recorded_states(Path(second["bag"]))
    assert len(a) == len(b) >= 1500
    # A tick whose answer took longer than lockstep_timeout_s of wall time steps with the
    # old command, and the runs part from there: say so rather than show differing bytes.
    missed = [run["loop"]["missed_ticks"] for run in (first, second)]
    assert missed == [0, 0], f"missed lock-step ticks {missed}: the machine stalled a peer"
    assert a == b  # byte for byte: same stamps, same states


def test_loop_over_baxter_core_msgs_joint_command(ros, baxter_msgs_env, tmp_path):
    """The controller and the robot on Baxter's own command type (built as a fixture)."""
    ros.nodes.env.update({k: v for k, v in baxter_msgs_env.items() if k != "ROS_DOMAIN_ID"})
    statuses = Statuses(ros.probe)
    ros.nodes.start("pick_and_place", "pick_and_place")
    ros.nodes.start("pt_controller", "pt_controller", *ros_args(command_type="baxter_core_msgs"))
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(command_type="baxter_core_msgs",
                                                         disturbance_amplitude_nm=0.1,
                                                         wait_for_subscribers=1))
    ros.probe.wait_for(lambda: statuses.robot("mode") == "torque", what="torque mode")
    ros.probe.spin(3.0)
    assert statuses.robot("gravity_compensation") == "suppressed"
    assert statuses.tracking()["window_max_abs_error_deg"] < 3.0
    # The loop held: the robot never timed out.  (How many commands arrive within their tick
    # is speed, measured by `ptc bench loop`, not asserted here.)
    assert statuses.robot("timeouts") == "0"
