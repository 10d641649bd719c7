"""What the controller does with each joint state: the policy around the law, pure.

For every state (q, dq) stamped ``stamp_ns`` the :class:`TrackingController` decides whether
to answer and with what torque.  The ROS node (``pt_controller``) and the offline loop
(``ptc simulate``) drive this one class, so both behave the same:

1. No reference, or not commanding (``stop``, or the unclipped law expired): no answer.
2. A state older than ``stale_after_ns`` (``now_ns - stamp_ns``) is not answered: the
   robot's own command timeout takes over (rejection ``stale_states``).  A state stamped
   more than ``future_after_ns`` ahead of ``now_ns`` is not answered either, nor taken as
   the task's clock (rejection ``future_states``): one state stamped an hour ahead would
   otherwise start the task there, send every gripper event and stop the suppression.
3. Task time t = (stamp - task start) / 1e9 s; the task starts at the first state once a
   reference is present (``auto_start``) or at the first state after :meth:`start`.
4. The reference is sampled at the state's own t (q_r, dq_r, ddq_r), the law (21*) gives
   tau, saturated at the estimate's torque limits.
5. The unclipped law at t >= T stops the controller (rejection ``expired``); a non-finite
   torque is never sent (rejection ``non_finite_torques``).
6. While commanding, the robot's gravity compensation is suppressed: every answer at least
   ``suppression_period_ns`` after the last suppression asks for another (the robot's
   threshold is 5 Hz; the law carries G_hat itself), and so does one stamped before it
   (stamps that went back: the suppression never waits on a stamp from the future).
7. The task's gripper events (grip, release) go out with the first answer whose t reaches
   their time, in order (``Command.gripper``).  With a known payload
   (:meth:`TrackingController.know_payload`) the law's estimate carries the mass from the
   grip it sends to the release (the estimate with the payload); by default it does not
   (the payload is unknown: the law's robustness is what carries it).

Time, state and parameters are arguments; nothing here reads a clock or imports ROS.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ptc_controller.law import (
    LawOutput,
    PrescribedTimeExpired,
    PrescribedTimeLaw,
    PrescribedTimeParams,
)
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.gripper import GRIP, GripperEvent, check_event_order
from ptc_msgs_util.spline import Reference, ReferenceSample


@dataclass(frozen=True)
class TrackingPolicy:
    """When the controller answers.

    Attributes:
        auto_start: start the task at the first state once a reference is present (else
            wait for :meth:`TrackingController.start`).
        stale_after_ns: a state older than this is not answered; None: never stale.
        future_after_ns: a state stamped further ahead of the clock than this is not
            answered; None: any stamp.
        suppression_period_ns: period of the gravity-compensation suppression requests.
    """

    auto_start: bool = True
    stale_after_ns: float | None = None
    future_after_ns: float | None = None
    suppression_period_ns: int = 100_000_000  # 10 Hz, twice the robot's 5 Hz threshold


class ControllerState(enum.Enum):
    """What the controller is doing (its ``/diagnostics`` message)."""

    WAITING = "waiting"  #: no task running yet (no reference, or waiting for start)
    COMMANDING = "commanding"  #: answering states
    STOPPED = "stopped"  #: stopped (``~/stop``, or the unclipped law expired)


class Command(NamedTuple):
    """The answer to one state.

    Attributes:
        stamp_ns: the stamp of the state it answers.
        task_time_s: t of that state.
        torque: tau of (21*) after saturation, Nm.
        law: the law's output (unsaturated torque, mu1, w, z, psi).
        reference: q_r, dq_r, ddq_r used.
        suppress_gravity: ask the robot to suppress its gravity compensation with it.
        gripper: the task's gripper events due with it (sent before the torque).
    """

    stamp_ns: int
    task_time_s: float
    torque: np.ndarray
    law: LawOutput
    reference: ReferenceSample
    suppress_gravity: bool
    gripper: tuple[GripperEvent, ...] = ()


class TaskStep(NamedTuple):
    """A state the law is to answer.

    Its stamp, its task time t, the reference at t, and the gripper events due with it.
    """

    stamp_ns: int
    task_time_s: float
    reference: ReferenceSample
    gripper: tuple[GripperEvent, ...]


@dataclass(frozen=True)
class Rejection:
    """A state that is not answered, and why (``kind`` is a counter's name)."""

    kind: str
    reason: str


class TrackingController:
    """The per-state policy of the prescribed-time controller.

    Args:
        law: the law with the controller's estimate of the arm.
        policy: start, staleness and suppression rules.
    """

    def __init__(self, law: PrescribedTimeLaw, policy: TrackingPolicy = TrackingPolicy()) -> None:
        self.law = law
        self.policy = policy
        self.reference: Reference | None = None
        self.task_start_ns: int | None = None
        self.commanding = True
        self._start_requested = False
        self._last_suppression_ns: int | None = None
        self.gripper_events: tuple[GripperEvent, ...] = ()
        self._next_event, self._next_event_time_s = 0, math.inf
        self.holding = False
        self._estimate = law.estimate
        self._estimate_holding: ArmModel | None = None

    # --- the estimate, the payload, the gripper events ------------------------------------
    def set_law_params(self, params: PrescribedTimeParams) -> None:
        """New law parameters (a ``ros2 param set``), on the estimate in use now."""
        self.law = PrescribedTimeLaw(params, self.law.estimate)

    def know_payload(self, estimate_holding: ArmModel | None) -> None:
        """The estimate to use while the gripper holds the object.

        None: the payload is unknown, and the estimate never changes.
        """
        self._estimate_holding = estimate_holding
        self._use_estimate()

    def _use_estimate(self) -> None:
        wanted = self._estimate_holding if self.holding and self._estimate_holding else \
            self._estimate
        if self.law.estimate is not wanted:
            self.law = PrescribedTimeLaw(self.law.params, wanted)

    def set_gripper_events(self, events: tuple[GripperEvent, ...] | list[GripperEvent]) -> None:
        """The task's gripper events (ValueError if they do not alternate grip, release)."""
        events = tuple(events)
        check_event_order(list(events))
        self.gripper_events = events
        self._event_cursor(0)

    def _event_cursor(self, index: int) -> None:
        """The next event to send is ``index``; its time kept (inf: none left) for speed."""
        self._next_event = index
        self._next_event_time_s = self.gripper_events[index].time_s \
            if index < len(self.gripper_events) else math.inf

    def _due_events(self, t: float) -> tuple[GripperEvent, ...]:
        events, index = self.gripper_events, self._next_event
        due = []
        while index < len(events) and events[index].time_s <= t:
            due.append(events[index])
            index += 1
        self._event_cursor(index)
        if due:
            self.holding = due[-1].action == GRIP
            self._use_estimate()
        return tuple(due)

    @property
    def state(self) -> ControllerState:
        if not self.commanding:
            return ControllerState.STOPPED
        return ControllerState.WAITING if self.task_start_ns is None else \
            ControllerState.COMMANDING

    # --- inputs and commands -------------------------------------------------------------
    def set_reference(self, reference: Reference) -> None:
        """The reference q_r(t) to track (task time t, s)."""
        self.reference = reference

    def start(self) -> tuple[bool, str]:
        """Start the task at the next state; after :meth:`stop`, resume it.

        Its clock runs on.  Returns whether that was done, and a message saying what happens.
        """
        if self.reference is None:
            return False, "no reference yet"
        if self.commanding and self.task_start_ns is not None:
            return False, "the task is already running"
        self.commanding, self._start_requested = True, True
        return True, "the task starts at the next state"

    def stop(self) -> None:
        """Stop answering (the robot's timeout then holds the arm)."""
        self.commanding = False

    def rearm(self) -> None:
        """Restart the task at t = 0: at the next state (``auto_start``) or on start.

        The gripper events run again from the first (the gripper is as it was left).
        """
        self.task_start_ns = None
        self.commanding = True
        self._start_requested = self.policy.auto_start
        self._event_cursor(0)

    # --- one state -----------------------------------------------------------------------
    def _task_time_s(self, stamp_ns: int) -> float | None:
        """Task time of a state, starting the task if it may start now."""
        if self.task_start_ns is None:
            if not (self.policy.auto_start or self._start_requested):
                return None
            self.task_start_ns = stamp_ns
            self._start_requested = False
        return (stamp_ns - self.task_start_ns) * 1e-9

    def answer(self, stamp_ns: int, now_ns: int, q: np.ndarray, dq: np.ndarray
               ) -> Command | Rejection | None:
        """The answer to the state (q rad, dq rad/s) stamped ``stamp_ns``, seen at ``now_ns``.

        :meth:`begin`, the law (21*) at the state, :meth:`finish`.

        Returns:
            A :class:`Command` to send, a :class:`Rejection` (count it), or None when the
            controller has nothing to do (no reference, stopped, not started, t < 0).
        """
        step = self.begin(stamp_ns, now_ns)
        if type(step) is not TaskStep:
            return step
        sample = step.reference
        try:
            out = self.law.compute(step.task_time_s, q, dq, sample.position, sample.velocity,
                                   sample.acceleration)
        except PrescribedTimeExpired as error:
            return self.expire(error)
        return self.finish(step, out)

    def begin(self, stamp_ns: int, now_ns: int) -> TaskStep | Rejection | None:
        """Steps 1-3 and 7 for the state stamped ``stamp_ns``: whether the law is to answer it.

        Returns the :class:`TaskStep` to evaluate the law at, or what :meth:`answer` returns
        without it.  Consumes the gripper events due (they go with the answer).
        """
        if not self.commanding or self.reference is None:
            return None
        policy = self.policy
        stale = policy.stale_after_ns
        age = now_ns - stamp_ns
        if stale is not None and age > stale:
            return Rejection("stale_states", f"state is {age * 1e-6:.1f} ms old; not answered")
        future = policy.future_after_ns
        if future is not None and -age > future:
            return Rejection("future_states", f"state is stamped {-age * 1e-9:.3f} s ahead of "
                             "the clock; not answered")
        start = self.task_start_ns
        t = (stamp_ns - start) * 1e-9 if start is not None else self._task_time_s(stamp_ns)
        if t is None or t < 0.0:
            return None
        gripper = self._due_events(t) if t >= self._next_event_time_s else ()
        return TaskStep(stamp_ns, t, self.reference.sample(t), gripper)

    def expire(self, error: PrescribedTimeExpired) -> Rejection:
        """The unclipped law reached T: stop commanding (step 5)."""
        self.commanding = False
        return Rejection("expired", f"{error}; stopped commanding")

    def finish(self, step: TaskStep, out: LawOutput, torque: np.ndarray | None = None
               ) -> Command | Rejection:
        """Steps 4-6 with the law's output: saturate, refuse NaN, ask for suppression.

        ``torque``: ``out.torque`` already saturated at the estimate's limits, if known.
        """
        if torque is None:
            torque = self.law.estimate.saturate(out.torque)
        # Saturated, so only NaN is left to catch (a NaN makes the sum NaN); summed in Python
        # because a numpy reduction on seven values costs three times as much.
        if not math.isfinite(sum(torque.tolist())):
            return Rejection("non_finite_torques", f"law gave {torque}; not sent")
        stamp_ns = step.stamp_ns
        last = self._last_suppression_ns
        suppress = last is None or stamp_ns - last >= self.policy.suppression_period_ns \
            or stamp_ns < last
        if suppress:
            self._last_suppression_ns = stamp_ns
        return Command(stamp_ns, step.task_time_s, torque, out, step.reference, suppress,
                       step.gripper)
