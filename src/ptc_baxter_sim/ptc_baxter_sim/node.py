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
commander at a time (:mod:`ptc_msgs_util.source_lease`): commands are told apart by
their publisher's GID (:mod:`ptc_msgs_util.ros.publisher_take`).  Loop statistics
(fresh/stale commands, round trip, commanders) go to ``/diagnostics`` at 1 Hz.  The process
applies its own real-time settings (``realtime_priority``, ``cpu_affinity``) in wall-clock
mode.  Here: the node's cores and its loop; each topic's plumbing is a module of
:mod:`ptc_baxter_sim.ros`.
"""

from __future__ import annotations

import gc
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from ptc_baxter_sim.loop_stats import LoopStatistics
from ptc_baxter_sim.parameters import (
    LIMITS,
    PARAMETERS,
    disturbance,
    plant_model,
    ticks_per_state,
)
from ptc_baxter_sim.plant import ArmPlant
from ptc_baxter_sim.robot import ArmMode, RobotConfig, SimulatedRightArm
from ptc_baxter_sim.ros.assembly_state import AssemblyStateOutput
from ptc_baxter_sim.ros.command_input import CommandInput
from ptc_baxter_sim.ros.commander_log import CommanderLog
from ptc_baxter_sim.ros.commander_names import CommanderNames
from ptc_baxter_sim.ros.configuration_topics import ConfigurationTopics
from ptc_baxter_sim.ros.final_acks import FINAL_ACK_TIMEOUT, wait_for_states_acked
from ptc_baxter_sim.ros.gravity_output import GravityOutput
from ptc_baxter_sim.ros.gripper_topics import GripperTopics
from ptc_baxter_sim.ros.joint_state_output import JointStateOutput
from ptc_baxter_sim.ros.lockstep import AnswerWait, Unanswered
from ptc_baxter_sim.ros.readers_handshake import wait_for_state_readers
from ptc_baxter_sim.ros.robot_description import publish_robot_description
from ptc_baxter_sim.ros.robot_status import robot_diagnostics
from ptc_baxter_sim.round_trip_ring import StatePublishTimes
from ptc_baxter_sim.simulated_gripper import SimulatedGripper
from ptc_msgs_util import baxter
from ptc_msgs_util.boundary import MESSAGE_BYTES
from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.gripper import TOPIC_GRIPPER_COMMAND
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.cpu_share import CpuShare
from ptc_msgs_util.ros.ingress import Ingress
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.params import declare
from ptc_msgs_util.ros.publisher_take import node_name
from ptc_msgs_util.ros.scheduling import LoopScheduling
from ptc_msgs_util.ros.wait_loop import HotSubscriptions, sleep_until
from ptc_msgs_util.shutdown import Deadline
from ptc_msgs_util.source_lease import SourceLease
from ptc_msgs_util.status import FOREIGN_COMMAND, RobotLoopStatus

STEP_PERIOD_NS = int(round(1e9 / baxter.MOTOR_LOOP_RATE_HZ))  # Baxter's motor loop
STATISTICS_PERIOD_NS = 1_000_000_000
GRAVITY_TOPIC_PERIOD_NS = 10_000_000  # 100 Hz
#: Gripper state and /robot/state: every this many steps of plant time (100 Hz).
STATE_TOPICS_EVERY_STEPS = 10
LOCKSTEP_EPOCH_NS = 1_000_000_000  # simulated time starts at 1 s (0 reads as "unset")
#: Wall clock: a tick that starts late still sleeps this long, ns (it blocks: see the loop).
LATE_TICK_SLEEP_NS = 50_000
#: Wall clock: the executor's other work (services, parameters) runs only when a tick has
#: this much time left.
SERVICE_SLACK_NS = 700_000
#: ... but at least this often, slack or not: ticks slower than 0.3 ms (the plant on its
#: joint stops while disabled takes ~0.4 ms) left the robot deaf to enable and reset.
SERVICE_MAX_GAP_NS = 100_000_000
#: Asked to stop: the share of the shutdown budget the final status's readers get (the
#: joint states' readers, a recorder behind, the rest).
STATUS_ACK_SHARE = 0.3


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
        self.lease = SourceLease(values["command_timeout_s"], values["commander_lease"],
                                 required=node_name(values["commander"]))
        self._commanders = CommanderNames(self, self.lease)
        self._command_publishers: list[str] = []  # the ones in the graph now
        self.lockstep = values["clock_mode"] == "lockstep"
        self.publish_every = ticks_per_state(values["joint_state_rate_hz"])
        self.stats = LoopStatistics()
        self._pending: tuple[np.ndarray, int | None] | None = None
        self._applied_answer: int | None = None  # stamp answered by the applied command
        self._new_command_since_tick = False
        self._last_state_stamp: int | None = None
        self._epoch_ns = 0
        self.ingress = Ingress(self)

        self._sent = StatePublishTimes(STEP_PERIOD_NS)
        self._states = JointStateOutput(self, self.lockstep, self._sent)
        baxter_types = values["command_type"] == "baxter_core_msgs"
        self._gravity = GravityOutput(self, baxter_types)
        self._assembly_state = AssemblyStateOutput(self) if baxter_types else None
        self._description = publish_robot_description(self, values["urdf_path"])
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray,
                                                            baxter.TOPIC_DIAGNOSTICS, qos.CONTROL)
        self._commands = CommandInput(self.ingress, LIMITS.of(baxter.TOPIC_JOINT_COMMAND),
                                      baxter_types, self.lease, self._commanders,
                                      lambda: self.plant_time_s, lambda: self._last_state_stamp,
                                      self._accept_command)
        # Suppression is served with the commands, and before them (ConfigurationTopics);
        # gripper commands too (a controller sends them ahead of the torque of their tick).
        self._configuration = ConfigurationTopics(self, self.ingress, LIMITS)
        self._gripper_topics = GripperTopics(self, self.ingress,
                                             LIMITS.of(TOPIC_GRIPPER_COMMAND), baxter_types)
        self.executor_for_others = SingleThreadedExecutor()
        self.executor_for_others.add_node(self)
        self._hot = HotSubscriptions(
            self, [self._configuration.suppression, self._gripper_topics.subscription,
                   self._commands.subscription],
            self.executor_for_others, service_period_s=0.05,
            takers={self._commands.subscription: self._commands.take.take})
        self._answer_wait = AnswerWait(
            self, self._hot, self._states, self.stats, int(values["lockstep_timeout_s"] * 1e9),
            lambda: self._pending[1] if self._pending is not None else -1,
            Unanswered(self.get_logger(), self._publish_statistics, lambda: (
                f"{self.lease.required or 'a commander'} on {baxter.TOPIC_JOINT_COMMAND} "
                f"(publishers: {self._command_publishers or 'none'})")))
        self._commander_log = CommanderLog(self.get_logger(), self.lease, self._commanders,
                                           values["command_type"] == "baxter_core_msgs")
        self.step_index = 0
        self.scheduling = LoopScheduling(self, values, "robot", real_time=not self.lockstep)
        self._realtime_threads = 0
        self._cpu = CpuShare()
        self.get_logger().info(
            f"simulated Baxter right arm: {values['clock_mode']} clock, 1 kHz steps, joint "
            f"states at {1000.0 / self.publish_every:g} Hz, commands as "
            f"{values['command_type']}, timeout {values['command_timeout_s']} s, commander "
            f"lease {self._commanders.lease_policy()}, payload "
            f"{values['payload_mass_kg']:g} kg")

    # --- inputs ------------------------------------------------------------------------------
    def _accept_command(self, torque: np.ndarray, answered_stamp: int | None,
                        received_ns: int) -> None:
        """A valid command of the commander; ``received_ns``: its arrival (system clock)."""
        self._pending = (torque, answered_stamp)
        self._new_command_since_tick = True
        # An unstamped command (JointCommand) is taken to answer the newest state.
        sent = self._sent.sent_time_ns(answered_stamp if answered_stamp is not None
                                       else self._last_state_stamp)
        self.stats.command_received(received_ns - sent if sent is not None else None)
        if answered_stamp == 0:
            self.stats.unstamped_commands += 1
        elif sent is None and answered_stamp is not None:
            self.stats.unmatched_commands += 1

    def _apply_gripper_commands(self) -> None:
        """The gripper commands received since the last step, in order, and the payload."""
        for command in self._gripper_topics.take_pending():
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
        self._gripper_topics.publish_state(self.gripper.state(stamp, enabled))
        if self._assembly_state is not None:
            self._assembly_state.publish(enabled, self.arm.stopped)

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
            if self._commands.subscription.msg_type is JointState:
                fresh = self._applied_answer == self._last_state_stamp
            else:  # unstamped commands: fresh when one arrived since the last tick
                fresh = self._new_command_since_tick
            self.stats.tick(fresh)
        self._new_command_since_tick = False

    def _publish_state(self, stamp: int, effort: np.ndarray) -> None:
        arm = self.arm.plant
        self._states.publish(self.step_index, stamp, arm.q, arm.dq, effort)
        self.stats.state_published(time.monotonic_ns())
        self._last_state_stamp = stamp

    def _publish_gravity(self, stamp: int, gravity: np.ndarray) -> None:
        """The robot's own gravity compensation: JointState effort, or SEAJointState."""
        if not self._gravity.sea:
            self._gravity.publish_effort(stamp, gravity)
            return
        plant = self.arm.plant
        self._gravity.publish_sea(stamp, plant.q, plant.dq, self.arm.model.gravity(plant.q),
                                  gravity)

    def statistics_status(self) -> RobotLoopStatus:
        self.stats.rejected_commands = self.ingress.total("command") + \
            self.ingress.total(FOREIGN_COMMAND)
        loop = self.stats.summary(self.arm.timeouts)
        rtt = loop.pop("round_trip_ms")
        return RobotLoopStatus(
            **loop, round_trip_p50_ms=rtt["p50"], round_trip_p99_ms=rtt["p99"],
            round_trip_max_ms=rtt["max"], mode=self.arm.mode.value,
            gravity_compensation="suppressed"
            if self.arm.gravity_compensation_suppressed(self.plant_time_s) else "active",
            plant_time_s=self.plant_time_s, limit_hits=self.arm.plant.limit_hits,
            missed_wakeups=self._hot.missed_wakeups, empty_wakeups=self._hot.empty_wakeups,
            responses_held=self._hot.responses.held,
            responses_dropped=self._hot.responses.dropped,
            scheduling=self.scheduling.description, realtime_threads=self._realtime_threads,
            cpu_share=self._cpu.cores, **self._commanders.lease_status(self.plant_time_s),
            command_publishers=",".join(self._command_publishers),
            rejections=self.ingress.totals, rejection_details=self.ingress.details)

    def finish(self) -> None:
        """Final statistics, so a recording holds the run's complete counts.

        After a run to its end the readers (a recorder behind) get the time of
        :mod:`~ptc_baxter_sim.ros.final_acks`; a robot asked to stop, its shutdown budget.
        """
        self._publish_statistics(self._last_state_stamp or 0)
        if self.stop_requested:
            deadline = Deadline(time.monotonic())
            self._diagnostics_publisher.wait_for_all_acked(
                Duration(nanoseconds=int(deadline.left_s(time.monotonic())
                                         * STATUS_ACK_SHARE * 1e9)))
            wait_for_states_acked(self._states.publisher, self.get_logger(),
                                  deadline.left_s(time.monotonic()))
        else:
            self._diagnostics_publisher.wait_for_all_acked(FINAL_ACK_TIMEOUT)
            wait_for_states_acked(self._states.publisher, self.get_logger())
        self.get_logger().info(f"stopped at t = {self.plant_time_s:.3f} s: "
                               f"{self.stats.summary(self.arm.timeouts)}")

    def close(self) -> None:
        self.executor_for_others.shutdown()

    def _publish_statistics(self, stamp: int) -> None:
        # The graph names the command publishers (a query of ~0.1 ms: once a second).
        self._command_publishers = self._commanders.command_publisher_names()
        self._commander_log.say(self.plant_time_s, self.stats)
        self._realtime_threads = self.scheduling.realtime_threads()
        self._cpu.update()
        self._diagnostics_publisher.publish(robot_diagnostics(self.statistics_status(), stamp))

    def _wait_for_subscribers(self) -> None:
        """The readers' handshake (:mod:`ptc_baxter_sim.ros.readers_handshake`)."""
        wait_for_state_readers(self, self.ingress, LIMITS.of(baxter.TOPIC_DIAGNOSTICS)[
            MESSAGE_BYTES], self._states.publisher, self.executor_for_others,
                               lambda: self.stop_requested, self.values["wait_for_subscribers"],
                               self.values["startup_timeout_s"], self.lease.required,
                               self._commanders.command_publisher_names)

    def run(self) -> None:
        """The 1 kHz loop, on the wall clock or in lock-step, until ``duration_s``.

        Start-up (the readers' match) runs at normal priority; the loop's thread then takes
        its real-time settings (:class:`LoopScheduling`), the middleware's threads never do.
        """
        self._wait_for_subscribers()
        self.scheduling.enter_loop()
        self._epoch_ns = LOCKSTEP_EPOCH_NS if self.lockstep else time.time_ns()
        self._sent.start(self._epoch_ns)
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
        if self._gripper_topics.pending:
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
                self._answer_wait.await_answer(stamp)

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
    from ptc_baxter_sim import parameters as tables

    return node_main(BaxterSimNode, "baxter_sim", argv, tables)


if __name__ == "__main__":
    sys.exit(main())
