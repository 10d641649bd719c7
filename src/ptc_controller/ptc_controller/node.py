"""``ros2 run ptc_controller pt_controller``: the clipped prescribed-time law on Baxter's topics.

On every ``/robot/joint_states`` message of the robot (the newest valid one, when several
arrived at once): map the right arm by name, evaluate the reference
(``/ptc/reference_trajectory``, knots of C2 quintics) at the state's own stamp, run the law
with Pinocchio (M_hat, G_hat, F_hat from the URDF) and publish the torque on
``/robot/limb/right/joint_command`` stamped with the state it answers.  Task time t = 0 at
the first state once a reference is present (``auto_start``) or after ``~/start``;
``~/stop`` stops commanding (the robot's timeout then holds the arm), ``~/rearm`` restarts
the task at the next state.  The law carries G_hat, so the robot's own gravity compensation
is suppressed (``suppress_gravity_compensation`` at 10 Hz while commanding).  In real time the
process applies its own real-time settings (``realtime_priority``, ``cpu_affinity``).

Published alongside, for every answered state, in batches of ``sample_batch`` states
(JointTrajectory points, one per state, ``time_from_start`` its task time):
``/ptc/reference`` (the reference sample used) and ``/ptc/controller/diagnostics`` (named
channels: t, mu1, |z|, |w|, psi, compute time, errors).
The task's gripper events (``/ptc/gripper_events``, latched) are sent to the gripper on
``/robot/end_effector/right_gripper/command`` (EndEffectorCommand with Baxter's types, else
the std_msgs/String JSON fallback) with the first answer that reaches their time; with
``payload_known`` the law's estimate holds ``payload_mass_kg`` from grip to release.

Every input goes through the node's input boundary (:mod:`ptc_controller.ros.inputs`: the
states from ``robot`` only, the task from ``trajectory`` only, each within the limits of
``LIMITS``); services and parameter sets too.  Refusals are counted on ``/diagnostics``.
"""

from __future__ import annotations

import gc
import importlib
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty
from std_srvs.srv import Trigger

from ptc_controller.law import GainSchedule, PrescribedTimeLaw
from ptc_controller.parameters import LIMITS, PARAMETERS, law_params
from ptc_controller.ros.answer_samples import AnswerSamples
from ptc_controller.ros.gripper_commands import GripperCommands
from ptc_controller.ros.inputs import ControllerInputs
from ptc_controller.sampled_data import zeta_limit
from ptc_controller.tracking import Command, Rejection, TrackingController, TrackingPolicy
from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.boundary import STAMP_LEAD_S
from ptc_msgs_util.cdr import JointStateWriter
from ptc_msgs_util.metrics import RunningSummary
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.cpu_share import CpuShare
from ptc_msgs_util.ros.ingress import Ingress
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.params import declare, validating_callback
from ptc_msgs_util.ros.publisher_take import node_name, publisher_gid
from ptc_msgs_util.ros.rejections import RejectionLog
from ptc_msgs_util.ros.scheduling import LoopScheduling
from ptc_msgs_util.ros.wait_loop import HotSubscriptions
from ptc_msgs_util.shutdown import SHUTDOWN_BUDGET_S, Deadline
from ptc_msgs_util.status import CONTROLLER_STATUS, ControllerStatus

STATUS_PERIOD_S = 1.0
#: Longest wait for a state before the subscription is polled (HotSubscriptions.poll): a
#: missed wake-up then delays a state by at most this.
STATE_WAIT_NS = 2_000_000
#: No joint state for this long: a warning says what the controller waits for, s.
SILENCE_WARNING_S = 5.0


class PrescribedTimeControllerNode(StoppableNode):
    """The controller: ROS in and out around :class:`TrackingController`.

    :meth:`run` serves the state input with a lean wait.
    """

    def __init__(self) -> None:
        super().__init__("pt_controller")
        self.values = declare(self, PARAMETERS)
        self.estimate = ArmModel(self.values["urdf_path"] or None)
        self.controller = TrackingController(
            PrescribedTimeLaw(law_params(self.values), self.estimate), self._policy(self.values))
        self._know_payload(self.values)
        self._warn_past_rate_limit(self.values)
        self.ingress = Ingress(self)
        self.ingress.on_set_parameters(validating_callback(
            PARAMETERS, lambda: self.values, law_params, self._apply_parameters))
        self.counts = dict.fromkeys(ControllerStatus.COUNTS, 0)
        self._policy_log = RejectionLog(self.get_logger())
        self._compute_ns_max = 0
        self._compute_ns_sum = 0
        self.tracking = self._new_tracking_summary()
        self._arm_names = list(baxter.RIGHT_ARM_JOINTS)

        baxter_command = self.values["command_type"] == "baxter_core_msgs"
        if baxter_command:
            command_type = importlib.import_module("baxter_core_msgs.msg").JointCommand
        else:
            command_type = JointState
        self._command_publisher = self.create_publisher(command_type, baxter.TOPIC_JOINT_COMMAND,
                                                        qos.STREAM_PUBLISHER)
        gid = publisher_gid(self._command_publisher)
        self._command_gid = gid.hex() if gid is not None else None
        if baxter_command:
            self._joint_command = command_type(mode=baxter.TORQUE_MODE, names=self._arm_names)
        self._command_writer = JointStateWriter(self._arm_names, effort_size=len(self._arm_names))
        self._gripper = GripperCommands(self, baxter_command)
        self._baxter_command = baxter_command
        self._suppress_publisher = self.create_publisher(Empty, baxter.TOPIC_SUPPRESS_GRAVITY,
                                                         qos.CONTROL)
        self._samples = AnswerSamples(self, self.values["sample_batch"])
        self._status_publisher = self.create_publisher(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS,
                                                       qos.CONTROL)
        simulated_time = self.get_parameter("use_sim_time").value
        self.inputs = ControllerInputs(
            self, self.ingress, LIMITS, node_name(self.values["robot"]),
            node_name(self.values["trajectory"]), simulated_time, self._on_state,
            self._on_reference, self._on_gripper_events)
        self._state_subscription = self.inputs.state_subscription
        self.ingress.serve(Trigger, "~/start", "start", self._on_start)
        self.ingress.serve(Trigger, "~/stop", "stop", self._on_stop)
        self.ingress.serve(Trigger, "~/rearm", "rearm", self._on_rearm)
        self.create_timer(STATUS_PERIOD_S, self._publish_status,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.executor_for_others = SingleThreadedExecutor()
        self.executor_for_others.add_node(self)
        # The executor (parameters, ~/stop, ~/rearm, the reference, the 1 Hz status) runs every
        # 50 ms as the robot's does: each spin_once rebuilds a wait set over every entity of
        # the node, ~0.5-0.8 ms of the loop's core here, 6 % of it at the former 10 ms.
        self._hot = HotSubscriptions(self, self.inputs.hot, self.executor_for_others,
                                     service_period_s=0.05, takers=self.inputs.takers,
                                     polled=self.inputs.polled)
        #: The newest valid state taken and not yet answered: (perf counter, stamp, q, dq).
        self._newest_state: tuple[int, int, np.ndarray, np.ndarray] | None = None
        self.scheduling = LoopScheduling(self, self.values, "controller",
                                         real_time=not simulated_time)
        #: The ROS clock, ns: the system clock's own reading outside simulated time (rclpy's
        #: clock builds two objects a call, ~5 us on the loop's path).
        self._now_ns = (lambda: self.get_clock().now().nanoseconds) if simulated_time \
            else time.time_ns
        self._realtime_threads = 0
        self._cpu = CpuShare()
        self._last_state_ns = time.monotonic_ns()
        self._next_silence_warning_ns = 0
        self._next_reference_warning_ns = time.monotonic_ns() + int(SILENCE_WARNING_S * 1e9)
        self.get_logger().info(
            f"prescribed-time controller: {self.controller.law.params}, commands as "
            f"{self.values['command_type']}, auto_start={self.values['auto_start']}")

    # --- parameters and services -------------------------------------------------------------
    @staticmethod
    def _policy(values: dict) -> TrackingPolicy:
        return TrackingPolicy(
            auto_start=values["auto_start"],
            stale_after_ns=values["stale_after_periods"] * values["state_period_s"] * 1e9,
            future_after_ns=LIMITS.of(baxter.TOPIC_JOINT_STATES)[STAMP_LEAD_S] * 1e9)

    def _new_tracking_summary(self) -> RunningSummary:
        params = self.controller.law.params
        return RunningSummary(self.estimate.torque_limit, params.terminal_time_s,
                              params.clip_time_s)

    def _warn_past_rate_limit(self, values: dict) -> None:
        """Warn when zeta is past the sampled-data limit for ``state_period_s``.

        One tick of delay, as on the loop; past it the clipped gain makes the loop unstable.
        """
        params = law_params(values)
        if params.schedule is not GainSchedule.CLIPPED:
            return
        limit = zeta_limit(params, values["state_period_s"], 1)
        if params.zeta >= limit:
            self.get_logger().warn(
                f"zeta = {params.zeta:g} is past the sampled-data limit {limit:.4f} for "
                f"state_period_s = {values['state_period_s']:g} s (one tick of delay): past "
                f"zeta T the clipped gain makes the loop unstable at this rate (ptc "
                f"check-rate --period {values['state_period_s']:g})")

    def _know_payload(self, values: dict) -> None:
        known = values["payload_known"] and values["payload_mass_kg"] > 0.0
        self.controller.know_payload(
            self.estimate.with_payload(values["payload_mass_kg"]) if known else None)

    def _apply_parameters(self, values: dict) -> None:
        self.values = values
        self.controller.set_law_params(law_params(values))
        self._know_payload(values)
        self._warn_past_rate_limit(values)
        self.controller.policy = self._policy(values)
        self.tracking = self._new_tracking_summary()
        self.get_logger().info(f"parameters set: {self.controller.law.params}")

    def _on_start(self, _request, response):
        response.success, response.message = self.controller.start()
        if self.controller.reference is None:
            response.message = f"no reference on {baxter.TOPIC_REFERENCE_TRAJECTORY} yet"
        return response

    def _on_stop(self, _request, response):
        self.controller.stop()
        self._samples.flush()
        response.success, response.message = True, "stopped commanding; the robot times out"
        self.get_logger().info(response.message)
        return response

    def _on_rearm(self, _request, response):
        self.controller.rearm()
        self.tracking = self._new_tracking_summary()
        response.success = True
        response.message = "re-armed: the task restarts at t = 0 " + (
            "at the next state" if self.values["auto_start"] else "on ~/start")
        self.get_logger().info(response.message)
        return response

    # --- inputs (their checks: ptc_controller.ros.inputs) ------------------------------------
    def _on_reference(self, parsed) -> None:
        reference, knots = parsed
        self.controller.set_reference(reference)
        self.get_logger().info(f"reference: {knots} knots over {reference.end_time_s:.2f} s")

    def _on_gripper_events(self, events) -> None:
        self.controller.set_gripper_events(events)
        self.get_logger().info("gripper events: " + (", ".join(
            f"{event.action} at {event.time_s:g} s" for event in events) or "none"))

    def _on_state(self, state: tuple[int, int, np.ndarray, np.ndarray]) -> None:
        """A valid state of the robot (checked); the newest valid is answered."""
        self._newest_state = state
        self._last_state_ns = time.monotonic_ns()

    def _answer_newest_state(self) -> None:
        """Answer the newest valid state taken (the hot path): law, command, diagnostics."""
        if self._newest_state is None:
            return
        started, stamp_ns, q, dq = self._newest_state
        self._newest_state = None
        starting = self.controller.task_start_ns is None
        answer = self.controller.answer(stamp_ns, self._now_ns(), q, dq)
        if isinstance(answer, Rejection):  # the policy's (stale, from the future, ...)
            self.counts[answer.kind] = self._policy_log.reject(
                answer.kind, answer.reason, answer.kind.replace("_", " "))
            return
        if answer is None:
            return
        if starting:
            self.get_logger().info("task started (t = 0)")
        if answer.gripper:
            self._gripper.send(answer.gripper)
        if answer.suppress_gravity:
            self._suppress_publisher.publish(Empty())
        if self._baxter_command:
            self._joint_command.command = answer.torque.tolist()
            self._command_publisher.publish(self._joint_command)
        else:
            self._command_publisher.publish(
                self._command_writer.write(answer.stamp_ns, effort=answer.torque))
        # State in to command out: conversion, reference, law, publication.
        self._publish_diagnostics(q, answer, time.perf_counter_ns() - started)

    def _publish_diagnostics(self, q: np.ndarray, answer: Command, compute_ns: int) -> None:
        """The answer in the status's counts and tracking; its sample and channels sent."""
        self.counts["answered"] += 1
        self._compute_ns_sum += compute_ns
        self._compute_ns_max = max(self._compute_ns_max, compute_ns)
        error = q - answer.reference.position
        self.tracking.update(answer.task_time_s, error, answer.torque)
        self._samples.add(answer, self.controller.task_start_ns, error, compute_ns)

    def _publish_status(self) -> None:
        self._realtime_threads = self.scheduling.realtime_threads()
        self._warn_if_silent()
        answered = self.counts["answered"]
        self.counts["missed_wakeups"] = self._hot.missed_wakeups
        self.counts["responses_held"] = self._hot.responses.held
        self.counts["responses_dropped"] = self._hot.responses.dropped
        values = ControllerStatus(
            state=self.controller.state.value, counts=dict(self.counts),
            task_start_stamp_ns=self.controller.task_start_ns,
            compute_mean_ms=self._compute_ns_sum / answered * 1e-6 if answered else None,
            compute_max_ms=self._compute_ns_max * 1e-6, tracking=self.tracking.snapshot(),
            scheduling=self.scheduling.description, realtime_threads=self._realtime_threads,
            state_publishers=self._state_subscription.get_publisher_count(),
            command_gid=self._command_gid, cpu_share=self._cpu.update(),
            state_source=self.inputs.state_source.holder(), rejections=self.ingress.totals,
            rejection_details=self.ingress.details)
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK, name=CONTROLLER_STATUS, hardware_id="pt_controller",
            message=values.state,
            values=[KeyValue(key=k, value=v) for k, v in values.key_values().items()])
        message = DiagnosticArray(status=[status])
        message.header.stamp = self.get_clock().now().to_msg()
        self._status_publisher.publish(message)

    def _warn_if_silent(self) -> None:
        """Say so (every SILENCE_WARNING_S at most) when no state or no reference came."""
        now = time.monotonic_ns()
        if self.controller.reference is None and now >= self._next_reference_warning_ns:
            self._next_reference_warning_ns = now + int(SILENCE_WARNING_S * 1e9)
            self.get_logger().warn(
                f"no reference on {baxter.TOPIC_REFERENCE_TRAJECTORY} yet "
                f"({self.inputs.reference_publishers()}); the task waits for one")
        silent_s = (now - self._last_state_ns) * 1e-9
        if silent_s >= SILENCE_WARNING_S and now >= self._next_silence_warning_ns:
            self._next_silence_warning_ns = now + int(SILENCE_WARNING_S * 1e9)
            self.get_logger().warn(
                f"no joint state on {baxter.TOPIC_JOINT_STATES} for {silent_s:.0f} s "
                f"({self._state_subscription.get_publisher_count()} publisher(s) matched); "
                "waiting for the robot")

    def run(self) -> None:
        """Answer every newest state; the loop thread takes its real-time settings first.

        Every wait blocks (at most STATE_WAIT_NS, then a poll): at real-time priority the
        loop never spins, and the middleware's threads (normal scheduling) get the cores.
        """
        self.scheduling.enter_loop()
        gc.freeze()  # start-up objects leave the collector's scans: no long pauses
        while not self.stop_requested and self.context.ok():
            if not self._hot.wait(STATE_WAIT_NS):
                self._hot.poll()  # a wait that timed out: make sure nothing is held back
            self._answer_newest_state()
            self._hot.service_others(time.monotonic_ns())

    def finish(self) -> None:
        """The last samples and final counts, so a recording holds the run's every number.

        The readers get what is left of :data:`SHUTDOWN_BUDGET_S` to acknowledge them, all
        together (a reader that never acknowledges cannot keep the node past its budget).
        """
        self._samples.flush()
        self._publish_status()
        deadline = Deadline(time.monotonic())
        for publisher in (self._status_publisher, self._command_publisher,
                          self._samples.reference_publisher, self._samples.diagnostics_publisher):
            left = deadline.left_s(time.monotonic())
            if not left or not publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                self.get_logger().warning(
                    f"a reader of {publisher.topic_name} did not acknowledge the last messages "
                    f"within the {SHUTDOWN_BUDGET_S:g} s of the shutdown; leaving")
                break

    def close(self) -> None:
        self.executor_for_others.shutdown()


def main(argv: list[str] | None = None) -> int:
    from ptc_controller import parameters as tables

    return node_main(PrescribedTimeControllerNode, "pt_controller", argv, tables)


if __name__ == "__main__":
    sys.exit(main())
