"""``ros2 run ptc_baxter_sim baxter_sim``: a simulated Baxter right arm on the real topics.

Steps the plant at 1 kHz in its own loop (wall clock; or lock-step, publishing /clock) and
behaves like the robot: ``/robot/joint_states`` with all 17 joints in the robot's order,
effort commands on ``/robot/limb/right/joint_command`` (``sensor_msgs/JointState`` or
``baxter_core_msgs/JointCommand`` in TORQUE_MODE) applied with a zero-order hold, the command
timeout, its own gravity compensation unless suppressed, enable/disable, limits; the right
electric gripper on its topics (:mod:`ptc_baxter_sim.simulated_gripper`: commands on
``/robot/end_effector/right_gripper/command``, state at 100 Hz; the plant carries
``payload_mass_kg`` while it holds the object) and, with Baxter's types, ``/robot/state``
(AssemblyState) at 100 Hz and SEAJointState on the gravity topic.  One
commander at a time (:mod:`ptc_baxter_sim.commander_lease`): commands are told apart by
their publisher's GID (:mod:`ptc_msgs_util.ros.publisher_take`).  Loop statistics
(fresh/stale commands, round trip, commanders) go to ``/diagnostics`` at 1 Hz.  The process
applies its own real-time settings (``realtime_priority``, ``cpu_affinity``) in wall-clock
mode.
"""

from __future__ import annotations

import gc
import importlib
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty, Float64, UInt16

from ptc_baxter_sim.commander_lease import CommanderLease
from ptc_baxter_sim.loop_stats import LoopStatistics
from ptc_baxter_sim.parameters import PARAMETERS, disturbance, plant_model
from ptc_baxter_sim.plant import ArmPlant
from ptc_baxter_sim.robot import ArmMode, RobotConfig, SimulatedRightArm
from ptc_baxter_sim.ros.readers_handshake import wait_for_state_readers
from ptc_baxter_sim.simulated_gripper import SimulatedGripper
from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import (
    JointStateCdrError,
    JointStateReader,
    JointStateWriter,
    clock_message,
)
from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.gripper import (
    TOPIC_GRIPPER_COMMAND,
    TOPIC_GRIPPER_STATE,
    GripperCommand,
    GripperCommandError,
)
from ptc_msgs_util.joint_map import JointMapError, arm_command_map
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.cpu_share import CpuShare
from ptc_msgs_util.ros.gripper_messages import GripperMessages
from ptc_msgs_util.ros.messages import set_stamp
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.params import declare
from ptc_msgs_util.ros.publisher_take import (
    PublisherTake,
    TakenMessage,
    node_name,
    publisher_names,
)
from ptc_msgs_util.ros.rejections import RejectionLog
from ptc_msgs_util.ros.scheduling import LoopScheduling
from ptc_msgs_util.ros.wait_loop import HotSubscriptions, sleep_until
from ptc_msgs_util.status import (
    FOREIGN_COMMAND,
    ROBOT_STATUS,
    RobotLoopStatus,
)

STEP_PERIOD_NS = int(round(1e9 / baxter.MOTOR_LOOP_RATE_HZ))  # Baxter's motor loop
#: A JointState command's one field (position and velocity may be sent too, and are ignored).
EFFORT_ONLY = ("effort",)
STATISTICS_PERIOD_NS = 1_000_000_000
GRAVITY_TOPIC_PERIOD_NS = 10_000_000  # 100 Hz
#: Gripper state and /robot/state: every this many steps of plant time (100 Hz).
STATE_TOPICS_EVERY_STEPS = 10
LOCKSTEP_EPOCH_NS = 1_000_000_000  # simulated time starts at 1 s (0 reads as "unset")
RESEND_WHILE_WAITING_NS = 100_000_000  # lock-step, before the loop closes
#: Wall clock: a tick that starts late still sleeps this long, ns (it blocks: see the loop).
LATE_TICK_SLEEP_NS = 50_000
#: Wall clock: the executor's other work (services, parameters) runs only when a tick has
#: this much time left.
SERVICE_SLACK_NS = 700_000
#: ... but at least this often, slack or not: ticks slower than 0.3 ms (the plant on its
#: joint stops while disabled takes ~0.4 ms) left the robot deaf to enable and reset.
SERVICE_MAX_GAP_NS = 100_000_000
#: A command from a publisher the graph has not named yet makes the robot ask the graph
#: again, at most this often (the named commander's first commands would be refused else).
NAME_LOOKUP_PERIOD_NS = 20_000_000
#: Ticks whose state publish times are kept for the round-trip measurement.
SENT_RING = 4096
#: At exit: time the readers (the recorder) get to acknowledge the last messages.
FINAL_ACK_TIMEOUT = Duration(seconds=2)
#: At exit, the joint states: a recorder starved of CPU can be seconds behind (seen in
#: company on 2 cores: 3.5 s, its last 1.4 s lost when the robot left after 2 s); the writer
#: keeps STREAM_HISTORY_DEPTH (5 s) of them to repair from, so it waits as long, saying so.
FINAL_STATE_ACK_TIMEOUT_S = 5.0
#: ... and says what it waits for once it has waited this long.
FINAL_ACK_NOTICE_S = 1.0


def load_baxter_type(name: str):
    """``baxter_core_msgs.msg.<name>`` (from the user's workspace), or a clear error."""
    try:
        return getattr(importlib.import_module("baxter_core_msgs.msg"), name)
    except (ImportError, AttributeError) as error:
        raise ParameterError("command_type 'baxter_core_msgs' needs the baxter_core_msgs package "
                         f"with {name} (source its workspace first): {error}") from None


class BaxterSimNode(StoppableNode):
    """The simulated robot; :meth:`run` is its 1 kHz loop."""

    def __init__(self) -> None:
        super().__init__("baxter_sim")
        self.values = values = declare(self, PARAMETERS)
        initial = np.array(values["initial_positions"], dtype=float)
        if initial.shape != (baxter.NUM_ARM_JOINTS,) or not np.all(np.isfinite(initial)):
            raise ParameterError("initial_positions must be 7 finite numbers (rad)")
        model = plant_model(values)
        if not model.within_position_limits(initial):
            raise ParameterError("initial_positions are outside the joint ranges")
        plant = ArmPlant(model, STEP_PERIOD_NS * 1e-9, disturbance(values), initial,
                         np.zeros(model.nv))
        self.arm = SimulatedRightArm(
            plant, RobotConfig(command_timeout_s=values["command_timeout_s"]), values["enabled"])
        self.gripper = SimulatedGripper(values["payload_mass_kg"],
                                        calibrated=values["gripper_calibrated"])
        self._gripper_pending: list[GripperCommand] = []
        self.lease = CommanderLease(values["command_timeout_s"], values["commander_lease"],
                                    required=node_name(values["commander"]))
        #: GID -> node name of every command publisher the graph has shown (kept after it
        #: leaves, to name its rejected commands); the ones in the graph now.
        self._commander_names: dict[bytes, str] = {}
        self._command_publishers: list[str] = []
        self._next_name_lookup_ns = 0
        self.lockstep = values["clock_mode"] == "lockstep"
        self.lockstep_timeout_ns = int(values["lockstep_timeout_s"] * 1e9)
        self.publish_every = self._ticks_per_state(values["joint_state_rate_hz"])
        self.stats = LoopStatistics()
        self._command_map = arm_command_map()
        self._pending: tuple[np.ndarray, int | None] | None = None
        self._applied_answer: int | None = None  # stamp answered by the applied command
        self._new_command_since_tick = False
        self._last_state_stamp: int | None = None
        # Publish time of recent states (system clock, as the middleware stamps what it
        # receives), by tick (a ring: no allocation per tick).
        self._sent_stamp = np.full(SENT_RING, -1, dtype=np.int64)
        self._sent_wall_ns = np.zeros(SENT_RING, dtype=np.int64)
        self._epoch_ns = 0
        self._rejections = RejectionLog(self.get_logger())

        num_joints = len(baxter.BAXTER_JOINT_STATE_ORDER)
        self._state_writer = JointStateWriter(baxter.BAXTER_JOINT_STATE_ORDER, num_joints,
                                              num_joints, num_joints)
        self._last_state_bytes = b""
        self._gravity_writer = JointStateWriter(baxter.RIGHT_ARM_JOINTS,
                                                effort_size=baxter.NUM_ARM_JOINTS)
        self._command_reader = JointStateReader()
        self._arm_index = np.array([baxter.BAXTER_JOINT_STATE_ORDER.index(n)
                                    for n in baxter.RIGHT_ARM_JOINTS])
        self._positions = np.zeros(len(baxter.BAXTER_JOINT_STATE_ORDER))
        self._velocities = np.zeros_like(self._positions)
        self._efforts = np.zeros_like(self._positions)
        self._state_publisher = self.create_publisher(JointState, baxter.TOPIC_JOINT_STATES,
                                                      qos.STREAM_PUBLISHER)
        baxter_types = values["command_type"] == "baxter_core_msgs"
        self._sea_type = load_baxter_type("SEAJointState") if baxter_types else None
        self._gravity_publisher = self.create_publisher(
            self._sea_type or JointState, baxter.TOPIC_GRAVITY_TORQUES, qos.CONTROL)
        self._assembly_type = load_baxter_type("AssemblyState") if baxter_types else None
        self._assembly_publisher = (self.create_publisher(
            self._assembly_type, baxter.TOPIC_ROBOT_STATE, qos.CONTROL)
            if baxter_types else None)
        self._gripper_messages = GripperMessages(baxter_types)
        self._gripper_state_publisher = self.create_publisher(
            self._gripper_messages.state_type, TOPIC_GRIPPER_STATE, qos.CONTROL)
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray,
                                                            baxter.TOPIC_DIAGNOSTICS, qos.CONTROL)
        self._clock_publisher = (self.create_publisher(Clock, "/clock", qos.CONTROL)
                                 if self.lockstep else None)
        if baxter_types:
            command_type = load_baxter_type("JointCommand")
            command_callback = self._on_joint_command
        else:
            command_type, command_callback = JointState, self._on_effort_command
        self._command_type = command_type
        # Commands are taken as bytes with their publisher's GID (JointState commands are
        # read from their bytes; JointCommand deserialized).
        self._command_subscription = self.create_subscription(
            command_type, baxter.TOPIC_JOINT_COMMAND, command_callback, qos.LOOP_READER,
            raw=True)
        self._command_take = PublisherTake(self._command_subscription)
        # Suppression is served with the commands, and before them: a controller sends it
        # ahead of its first torque, which must never meet the robot's own gravity as well.
        suppression = self.create_subscription(Empty, baxter.TOPIC_SUPPRESS_GRAVITY,
                                               self._on_suppress, qos.CONTROL)
        # Gripper commands too (a controller sends them ahead of the torque of their tick).
        gripper = self.create_subscription(self._gripper_messages.command_type,
                                           TOPIC_GRIPPER_COMMAND, self._on_gripper_command,
                                           qos.LOOP_READER)
        self.create_subscription(Float64, baxter.TOPIC_COMMAND_TIMEOUT, self._on_timeout,
                                 qos.CONTROL)
        self.create_subscription(Bool, baxter.TOPIC_SUPER_ENABLE, self._on_enable, qos.CONTROL)
        self.create_subscription(Empty, baxter.TOPIC_SUPER_STOP, self._on_stop, qos.CONTROL)
        self.create_subscription(Empty, baxter.TOPIC_SUPER_RESET, self._on_reset, qos.CONTROL)
        self.create_subscription(UInt16, baxter.TOPIC_JOINT_STATE_PUBLISH_RATE, self._on_rate,
                                 qos.CONTROL)
        self.executor_for_others = SingleThreadedExecutor()
        self.executor_for_others.add_node(self)
        self._hot = HotSubscriptions(self, [suppression, gripper, self._command_subscription],
                                     self.executor_for_others, service_period_s=0.05,
                                     takers={self._command_subscription: self._command_take.take})
        self.step_index = 0
        self.scheduling = LoopScheduling(self, values, "robot", real_time=not self.lockstep)
        self._realtime_threads = 0
        self._cpu = CpuShare()
        self.get_logger().info(
            f"simulated Baxter right arm: {values['clock_mode']} clock, 1 kHz steps, joint "
            f"states at {1000.0 / self.publish_every:g} Hz, commands as "
            f"{values['command_type']}, timeout {values['command_timeout_s']} s, commander "
            f"lease {self._lease_policy()}, payload "
            f"{values['payload_mass_kg']:g} kg")

    # --- inputs ------------------------------------------------------------------------------
    def _reject(self, kind: str, reason: str) -> None:
        """Count and log (at a bounded rate) a message that will not be applied."""
        self._rejections.reject(kind, reason)
        if kind in ("command", FOREIGN_COMMAND):
            self.stats.rejected_commands += 1

    def _sent_time_ns(self, stamp: int | None) -> int | None:
        """Wall time the state with ``stamp`` was published, if it is a recent one."""
        if stamp is None:
            return None
        slot = ((stamp - self._epoch_ns) // STEP_PERIOD_NS) % SENT_RING
        return int(self._sent_wall_ns[slot]) if self._sent_stamp[slot] == stamp else None

    def _accept_command(self, torque: np.ndarray, answered_stamp: int | None,
                        received_ns: int) -> None:
        """A valid command of the commander; ``received_ns``: its arrival (system clock)."""
        self._pending = (torque, answered_stamp)
        self._new_command_since_tick = True
        # An unstamped command (JointCommand) is taken to answer the newest state.
        sent = self._sent_time_ns(answered_stamp if answered_stamp is not None
                                  else self._last_state_stamp)
        self.stats.command_received(received_ns - sent if sent is not None else None)

    def _commander_name(self, gid: bytes) -> str:
        return self._commander_names.get(gid) or f"publisher {gid.hex()}"

    def _lease_policy(self) -> str:
        if not self.lease.enabled:
            return "off"
        return f"for {self.lease.required} only" if self.lease.required else \
            "for the first valid commander"

    def _known_name(self, gid: bytes) -> str | None:
        """The node name of a command publisher; the graph is asked again for a new GID."""
        name = self._commander_names.get(gid)
        if name is None and self.lease.required is not None:
            now = time.monotonic_ns()
            if now >= self._next_name_lookup_ns:
                self._next_name_lookup_ns = now + NAME_LOOKUP_PERIOD_NS
                self._commander_names.update(publisher_names(self, baxter.TOPIC_JOINT_COMMAND))
                name = self._commander_names.get(gid)
        return name

    def _leased(self, taken: TakenMessage) -> bool:
        """Whether the valid command ``taken`` comes from the commander holding the arm."""
        gid = taken.publisher_gid
        if gid == self.lease.holder or not self.lease.enabled:
            name = None  # no lookup on the hot path: the holder was named when it took it
        else:
            name = self._known_name(gid)
        if self.lease.offer(gid, self.plant_time_s, name):
            return True
        if self.lease.required is not None and name != self.lease.required:
            self._reject(FOREIGN_COMMAND, f"from {self._commander_name(gid)}: only "
                         f"{self.lease.required} may command the arm")
            return False
        self._reject(FOREIGN_COMMAND, f"from {self._commander_name(taken.publisher_gid)}: "
                     f"{self._commander_name(self.lease.holder)} holds the arm")
        return False

    def _on_effort_command(self, taken: TakenMessage) -> None:
        try:
            stamp_ns, values = self._command_reader.read_joints(
                taken.data, self._command_map, EFFORT_ONLY, optional=())
        except (JointMapError, JointStateCdrError) as error:
            self._reject("command", str(error))
            return
        if self._leased(taken):
            self._accept_command(values[0], stamp_ns, taken.received_timestamp_ns)

    def _on_joint_command(self, taken: TakenMessage) -> None:
        try:
            message = deserialize_message(taken.data, self._command_type)
        except Exception as error:  # noqa: BLE001 - rclpy raises several types for bad bytes
            self._reject("command", f"undecodable JointCommand: {error}")
            return
        if message.mode != baxter.TORQUE_MODE:
            self._reject("command", f"mode {message.mode} is not TORQUE_MODE (3)")
            return
        try:
            torque = self._command_map.gather(message.names, message.command, "command")
        except JointMapError as error:
            self._reject("command", str(error))
            return
        if self._leased(taken):
            self._accept_command(torque, None, taken.received_timestamp_ns)

    def _on_gripper_command(self, message) -> None:
        try:
            command = self._gripper_messages.parse_command(message)
        except (GripperCommandError, ValueError) as error:
            self._reject("gripper_command", str(error))
            return
        self._gripper_pending.append(command)

    def _apply_gripper_commands(self) -> None:
        """The gripper commands received since the last step, in order, and the payload."""
        commands, self._gripper_pending = self._gripper_pending, []
        for command in commands:
            where = self.arm.model.end_effector_position(self.arm.plant.q)
            if self.gripper.apply(command, where):
                self.arm.plant.set_payload(self.gripper.carried_mass_kg)
                self.get_logger().info(
                    f"gripper {command.command} at t = {self.plant_time_s:.3f} s: "
                    f"{'holding' if self.gripper.holding else 'released'} the object "
                    f"({self.gripper.payload_mass_kg:g} kg)")

    def _publish_state_topics(self, stamp: int) -> None:
        """Gripper state and, with Baxter's types, /robot/state (both at 100 Hz)."""
        enabled = self.arm.mode is not ArmMode.DISABLED
        self._gripper_state_publisher.publish(
            self._gripper_messages.state(self.gripper.state(stamp, enabled)))
        if self._assembly_publisher is not None:
            stopped = self.arm.stopped
            self._assembly_publisher.publish(self._assembly_type(
                ready=enabled, enabled=enabled, stopped=stopped, error=False,
                estop_button=0,  # UNPRESSED: the software stop is not the button
                estop_source=4 if stopped else 0))  # ESTOP_SOURCE_BRAIN (software), NONE

    def _on_suppress(self, _message: Empty) -> None:
        self.arm.suppress_gravity_compensation(self.plant_time_s)

    def _on_timeout(self, message: Float64) -> None:
        try:
            self.arm.set_command_timeout(message.data)
            self.lease.set_timeout(message.data)
        except ValueError as error:
            self._reject("timeout", str(error))

    def _on_enable(self, message: Bool) -> None:
        if not self.arm.set_enabled(bool(message.data)):
            self._reject("enable", "enable refused: the E-stop is asserted "
                         f"(publish {baxter.TOPIC_SUPER_RESET} first)")
            return
        self.get_logger().info("motors enabled" if message.data else "motors disabled")

    def _on_stop(self, _message: Empty) -> None:
        self.arm.stop()
        self.get_logger().warn("E-stop: motors disabled until reset and enable")

    def _on_reset(self, _message: Empty) -> None:
        self.arm.reset()
        self.get_logger().info("E-stop reset (the motors stay disabled until enabled)")

    @staticmethod
    def _ticks_per_state(rate_hz: float) -> int:
        if not (100.0 <= rate_hz <= 1000.0):
            raise ParameterError(f"joint state rate must be within [100, 1000] Hz, got {rate_hz}")
        return max(1, int(round(1000.0 / rate_hz)))

    def _on_rate(self, message: UInt16) -> None:
        try:
            self.publish_every = self._ticks_per_state(float(message.data))
        except ValueError as error:
            self._reject("rate", str(error))

    # --- the loop ----------------------------------------------------------------------------
    @property
    def plant_time_s(self) -> float:
        return self.step_index * STEP_PERIOD_NS * 1e-9

    def _apply_newest_command(self) -> None:
        if self._pending is not None:
            torque, answered = self._pending
            self._pending = None
            self.arm.command_torque(self.plant_time_s, torque)
            self._applied_answer = answered
        if self._last_state_stamp is not None and self.arm.mode is ArmMode.TORQUE:
            if self._command_subscription.msg_type is JointState:
                fresh = self._applied_answer == self._last_state_stamp
            else:  # unstamped commands: fresh when one arrived since the last tick
                fresh = self._new_command_since_tick
            self.stats.tick(fresh)
        self._new_command_since_tick = False

    def _publish_state(self, stamp: int, effort: np.ndarray) -> None:
        arm = self.arm.plant
        self._positions[self._arm_index] = arm.q
        self._velocities[self._arm_index] = arm.dq
        self._efforts[self._arm_index] = effort
        data = self._state_writer.write(stamp, self._positions, self._velocities, self._efforts)
        self._publish_clock(stamp)
        # The send time is read before the publication: the answer's receive stamp can come
        # before publish() returns (lock-step, a fast controller).
        slot = self.step_index % SENT_RING
        self._sent_stamp[slot] = stamp
        self._sent_wall_ns[slot] = time.time_ns()
        self._state_publisher.publish(data)
        self._last_state_bytes = data
        self.stats.state_published(time.monotonic_ns())
        self._last_state_stamp = stamp

    def _publish_clock(self, stamp: int) -> None:
        if self._clock_publisher is not None:
            self._clock_publisher.publish(clock_message(stamp))

    def _publish_gravity(self, stamp: int, gravity: np.ndarray) -> None:
        """The robot's own gravity compensation: JointState effort, or SEAJointState."""
        if self._sea_type is None:
            self._gravity_publisher.publish(self._gravity_writer.write(stamp, effort=gravity))
            return
        plant = self.arm.plant
        message = self._sea_type(
            actual_position=plant.q.tolist(), actual_velocity=plant.dq.tolist(),
            gravity_model_effort=self.arm.model.gravity(plant.q).tolist(),
            gravity_only=gravity.tolist())
        set_stamp(message.header.stamp, stamp)
        message.name = list(baxter.RIGHT_ARM_JOINTS)
        self._gravity_publisher.publish(message)

    def statistics_status(self) -> DiagnosticStatus:
        loop = self.stats.summary(self.arm.timeouts)
        rtt = loop.pop("round_trip_ms")
        holder = self.lease.holder_at(self.plant_time_s)
        status = RobotLoopStatus(
            **loop, round_trip_p50_ms=rtt["p50"], round_trip_p99_ms=rtt["p99"],
            round_trip_max_ms=rtt["max"], mode=self.arm.mode.value,
            gravity_compensation="suppressed"
            if self.arm.gravity_compensation_suppressed(self.plant_time_s) else "active",
            plant_time_s=self.plant_time_s, limit_hits=self.arm.plant.limit_hits,
            missed_wakeups=self._hot.missed_wakeups, empty_wakeups=self._hot.empty_wakeups,
            responses_held=self._hot.responses.held,
            responses_dropped=self._hot.responses.dropped,
            scheduling=self.scheduling.description, realtime_threads=self._realtime_threads,
            cpu_share=self._cpu.cores,
            commander=("off" if not self.lease.enabled else
                       "none" if holder is None else self._commander_name(holder)),
            commander_policy=self.lease.required or ("first" if self.lease.enabled else "off"),
            lease_holders=",".join(self._commander_name(gid) for gid in self.lease.holders),
            lease_holder_gids=",".join(gid.hex() for gid in self.lease.holders),
            command_publishers=",".join(self._command_publishers),
            foreign_commanders=",".join(
                f"{self._commander_name(gid)}: {count}"
                for gid, count in sorted(self.lease.rejected.items(), key=lambda kv: -kv[1])),
            rejections=dict(self._rejections.counts))
        level = DiagnosticStatus.OK if status.timeouts == 0 else DiagnosticStatus.WARN
        return DiagnosticStatus(
            level=level, name=ROBOT_STATUS, hardware_id="simulated_baxter_right_arm",
            message=f"{status.mode}; fresh {status.fresh_command_ratio:.4f}",
            values=[KeyValue(key=k, value=v) for k, v in status.key_values().items()])

    def _wait_for_states_acked(self) -> None:
        """Let every reliable reader of the joint states (a recorder) get the last of them."""
        publisher = self._state_publisher
        if publisher.wait_for_all_acked(Duration(seconds=FINAL_ACK_NOTICE_S)):
            return
        rest = FINAL_STATE_ACK_TIMEOUT_S - FINAL_ACK_NOTICE_S
        self.get_logger().info(
            f"waiting up to {rest:g} s more for the {publisher.get_subscription_count()} "
            f"reader(s) of {baxter.TOPIC_JOINT_STATES} to acknowledge the last states "
            "(a recorder behind)")
        if not publisher.wait_for_all_acked(Duration(seconds=rest)):
            self.get_logger().warning(
                f"a reader of {baxter.TOPIC_JOINT_STATES} did not acknowledge the last states "
                f"within {FINAL_STATE_ACK_TIMEOUT_S:g} s: its recording may lack the last ones")

    def finish(self) -> None:
        """Final statistics, so a recording holds the run's complete counts."""
        self._publish_statistics(self._last_state_stamp or 0)
        self._diagnostics_publisher.wait_for_all_acked(FINAL_ACK_TIMEOUT)
        self._wait_for_states_acked()
        self.get_logger().info(f"stopped at t = {self.plant_time_s:.3f} s: "
                               f"{self.stats.summary(self.arm.timeouts)}")

    def close(self) -> None:
        self.executor_for_others.shutdown()

    def _publish_statistics(self, stamp: int) -> None:
        # The graph names the command publishers (a query of ~0.1 ms: once a second).
        publishers = publisher_names(self, baxter.TOPIC_JOINT_COMMAND)
        self._commander_names.update(publishers)
        self._command_publishers = sorted(publishers.values())
        self._realtime_threads = self.scheduling.realtime_threads()
        self._cpu.update()
        message = DiagnosticArray(status=[self.statistics_status()])
        set_stamp(message.header.stamp, stamp)
        self._diagnostics_publisher.publish(message)

    def _await_answer(self, stamp: int) -> None:
        """Lock-step: dispatch commands until one answers ``stamp`` (or time out)."""
        deadline = time.monotonic_ns() + self.lockstep_timeout_ns
        while not self.stop_requested and self.context.ok():
            answer = self._pending[1] if self._pending is not None else -1
            if answer == stamp or answer is None:  # None: an unstamped (JointCommand) answer
                return
            now = time.monotonic_ns()
            if now >= deadline:
                if self.stats.loop_closed:
                    self.stats.missed_ticks += 1
                    return
                deadline = now + RESEND_WHILE_WAITING_NS  # nobody answers yet: ask again
                self._publish_clock(stamp)
                self._state_publisher.publish(self._last_state_bytes)
                self.stats.state_published(time.monotonic_ns())  # a publication like any other
            self._hot.wait(min(deadline - now, 1_000_000))
            self._hot.service_others(now)

    def _wait_for_subscribers(self) -> None:
        """The readers' handshake (:mod:`ptc_baxter_sim.ros.readers_handshake`)."""
        wait_for_state_readers(self, self._state_publisher, self.executor_for_others,
                               lambda: self.stop_requested, self.values["wait_for_subscribers"],
                               self.values["startup_timeout_s"], self.lease.required,
                               self._command_publisher_names)

    def _command_publisher_names(self) -> list[str]:
        publishers = publisher_names(self, baxter.TOPIC_JOINT_COMMAND)
        self._commander_names.update(publishers)
        return sorted(publishers.values())

    def run(self) -> None:
        """The 1 kHz loop, on the wall clock or in lock-step, until ``duration_s``.

        Start-up (the readers' match) runs at normal priority; the loop's thread then takes
        its real-time settings (:class:`LoopScheduling`), the middleware's threads never do.
        """
        self._wait_for_subscribers()
        self.scheduling.enter_loop()
        self._epoch_ns = LOCKSTEP_EPOCH_NS if self.lockstep else time.time_ns()
        self._end_step = int(round(self.values["duration_s"] * 1e9 / STEP_PERIOD_NS)) or None
        self._next_gravity_ns = time.monotonic_ns()
        gc.freeze()  # start-up objects leave the collector's scans: no long pauses in the loop
        if self.lockstep:
            self._run_lockstep()
        else:
            self._run_wall_clock()

    def _running(self) -> bool:
        return not self.stop_requested and self.context.ok() and \
            self.step_index != self._end_step

    def _step(self) -> tuple[int, bool]:
        """One motor-loop step: newest command in, state out, plant advanced.

        Returns:
            The stamp of the step's state, and whether it was published.
        """
        # What arrived since the last tick (suppression and gripper commands first, then the
        # commands): a take each, no wait.
        self._hot.take_all()
        if self._gripper_pending:
            self._apply_gripper_commands()
        self._apply_newest_command()
        stamp = self._epoch_ns + self.step_index * STEP_PERIOD_NS
        decision = self.arm.decide(self.plant_time_s)
        publish = self.step_index % self.publish_every == 0
        if publish:
            self._publish_state(stamp, decision.applied_torque)
        if self.step_index % STATE_TOPICS_EVERY_STEPS == 0:
            self._publish_state_topics(stamp)
        self.arm.plant.step(decision.motor_torque)
        self.step_index += 1
        now = time.monotonic_ns()
        if now >= self._next_gravity_ns:
            self._next_gravity_ns = now + GRAVITY_TOPIC_PERIOD_NS
            self._publish_gravity(stamp, decision.gravity_torque)
        return stamp, publish

    def _run_lockstep(self) -> None:
        """Step, then wait for the command answering the state (simulated time, /clock)."""
        next_statistics = time.monotonic_ns() + STATISTICS_PERIOD_NS
        while self._running():
            stamp, published = self._step()
            now = time.monotonic_ns()
            if now >= next_statistics:
                next_statistics = now + STATISTICS_PERIOD_NS
                self._publish_statistics(stamp)
            if published:
                self._await_answer(stamp)

    def _run_wall_clock(self) -> None:
        """Step every STEP_PERIOD_NS of the monotonic clock; sleep in between.

        The tick takes what arrived since the last one (the command answering the last
        state among it) and applies the newest, as a zero-order hold does: nothing waits
        for the command mid-tick, so the loop's thread wakes once a tick (each wake-up costs
        this VM ~2x the work's CPU in cold caches; a wait ~40 us more).  The round trip is
        the command's receive time, stamped by the middleware.  The slow, non-urgent work
        (statistics, the executor's services and parameters) runs only where a tick has
        room for it.
        """
        next_tick = time.monotonic_ns()
        next_statistics = next_tick + STATISTICS_PERIOD_NS
        last_service = next_tick
        while self._running():
            stamp, _ = self._step()
            now = time.monotonic_ns()
            next_tick += STEP_PERIOD_NS
            if now - next_tick > STEP_PERIOD_NS:  # more than a period late: count, catch up
                self.stats.missed_ticks += 1
            if next_tick - now > SERVICE_SLACK_NS or now - last_service > SERVICE_MAX_GAP_NS:
                if now >= next_statistics:
                    next_statistics = now + STATISTICS_PERIOD_NS
                    self._publish_statistics(stamp)
                elif self._hot.service_others(now):
                    last_service = now
            # Block every tick, even a late one: at real-time priority a loop that only
            # catches up would keep its core from the middleware's threads (one below it).
            sleep_until(max(next_tick, time.monotonic_ns() + LATE_TICK_SLEEP_NS))


def main(argv: list[str] | None = None) -> int:
    return node_main(BaxterSimNode, "baxter_sim", argv)


if __name__ == "__main__":
    sys.exit(main())
