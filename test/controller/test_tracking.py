"""TrackingController: the controller's per-state policy, without ROS (node and offline loop)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_controller.law import GainSchedule, PrescribedTimeLaw, PrescribedTimeParams
from ptc_controller.tracking import (
    Command,
    ControllerState,
    Rejection,
    TrackingController,
    TrackingPolicy,
)
from ptc_msgs_util.baxter import HOME_POSE_RAD, RIGHT_ARM_JOINTS
from ptc_msgs_util.gripper import GripperEvent
from ptc_msgs_util.spline import PiecewiseQuintic

MS = 1_000_000
HOME = np.array(HOME_POSE_RAD)
STILL = np.zeros(7)


def _reference() -> PiecewiseQuintic:
    moved = HOME + 0.1
    return PiecewiseQuintic(RIGHT_ARM_JOINTS, [0.0, 2.0, 4.0], [HOME, moved, HOME])


PAPER = PrescribedTimeParams()


def _controller(model, params=PAPER, **policy) -> TrackingController:
    controller = TrackingController(PrescribedTimeLaw(params, model), TrackingPolicy(**policy))
    controller.set_reference(_reference())
    return controller


def test_the_task_starts_at_the_first_state_and_samples_the_reference_at_its_stamp(model):
    controller = _controller(model)
    assert controller.state is ControllerState.WAITING
    first = controller.answer(5_000 * MS, 5_000 * MS, HOME, STILL)
    assert isinstance(first, Command) and first.task_time_s == 0.0
    assert controller.state is ControllerState.COMMANDING
    later = controller.answer(6_500 * MS, 6_500 * MS, HOME, STILL)
    assert later.task_time_s == pytest.approx(1.5)
    np.testing.assert_array_equal(later.reference.position, _reference().sample(1.5).position)
    # The torque is the law's, saturated at the estimate's limits.
    law = PrescribedTimeLaw(PrescribedTimeParams(), model)
    sample = _reference().sample(1.5)
    expected = law.compute(1.5, HOME, STILL, sample.position, sample.velocity,
                           sample.acceleration)
    np.testing.assert_array_equal(later.torque, model.saturate(expected.torque))


def test_no_reference_means_no_answer(model):
    controller = TrackingController(PrescribedTimeLaw(PrescribedTimeParams(), model))
    assert controller.answer(0, 0, HOME, STILL) is None
    assert controller.task_start_ns is None
    assert controller.start() == (False, "no reference yet")


def test_a_stale_state_is_rejected_and_does_not_start_the_task(model):
    controller = _controller(model, stale_after_ns=5 * MS)
    answer = controller.answer(0, 6 * MS, HOME, STILL)
    assert isinstance(answer, Rejection) and answer.kind == "stale_states"
    assert controller.task_start_ns is None
    assert isinstance(controller.answer(0, 5 * MS, HOME, STILL), Command)  # 5 ms: not stale


def test_without_auto_start_the_task_waits_for_start(model):
    controller = _controller(model, auto_start=False)
    assert controller.answer(0, 0, HOME, STILL) is None
    assert controller.start() == (True, "the task starts at the next state")
    assert controller.answer(7 * MS, 7 * MS, HOME, STILL).task_time_s == 0.0
    assert controller.start()[0] is False  # already running


def test_stop_then_start_resumes_the_task_clock_and_rearm_restarts_it(model):
    controller = _controller(model)
    controller.answer(0, 0, HOME, STILL)
    controller.stop()
    assert controller.state is ControllerState.STOPPED
    assert controller.answer(100 * MS, 100 * MS, HOME, STILL) is None
    assert controller.start()[0]
    assert controller.answer(300 * MS, 300 * MS, HOME, STILL).task_time_s == pytest.approx(0.3)
    controller.rearm()
    assert controller.answer(900 * MS, 900 * MS, HOME, STILL).task_time_s == 0.0


def test_gravity_compensation_is_suppressed_at_10_hz_while_commanding(model):
    controller = _controller(model)
    asks = [controller.answer(k * MS, k * MS, HOME, STILL).suppress_gravity
            for k in range(1000)]
    # Every 100 ms of stamps, from the first answer: 10 a second, twice the robot's 5 Hz.
    assert [k for k, ask in enumerate(asks) if ask] == list(range(0, 1000, 100))


def test_a_non_finite_torque_is_never_sent(model):
    controller = _controller(model)
    bad = HOME.copy()
    bad[2] = math.nan
    answer = controller.answer(0, 0, bad, STILL)
    assert isinstance(answer, Rejection) and answer.kind == "non_finite_torques"
    assert controller.commanding  # the next good state is answered
    assert isinstance(controller.answer(MS, MS, HOME, STILL), Command)


def test_the_unclipped_law_stops_the_controller_at_t(model):
    params = PrescribedTimeParams(terminal_time_s=1.0, schedule=GainSchedule.UNCLIPPED)
    controller = _controller(model, params)
    assert isinstance(controller.answer(0, 0, HOME, STILL), Command)
    assert isinstance(controller.answer(999 * MS, 999 * MS, HOME, STILL), Command)
    expired = controller.answer(1000 * MS, 1000 * MS, HOME, STILL)
    assert isinstance(expired, Rejection) and expired.kind == "expired"
    assert controller.state is ControllerState.STOPPED
    assert controller.answer(1001 * MS, 1001 * MS, HOME, STILL) is None


def test_offline_an_expired_law_leaves_the_arm_to_the_robots_timeout_and_hold(model):
    """The node's policy, offline: past T no command, the robot times out once and holds."""
    params = PrescribedTimeParams(terminal_time_s=2.0, schedule=GainSchedule.UNCLIPPED)
    scenario = Scenario(law=params, duration_s=3.0, initial_offset_deg=2.0)
    result = run_offline(scenario, _reference(), model)
    run = result.run
    answered = ~np.isnan(run.command_torque).any(axis=1)
    assert answered[run.time_s < 2.0].all() and not answered[run.time_s >= 2.0].any()
    assert result.robot.timeouts == 1
    assert result.robot.mode.value == "hold"
    assert result.controller.state is ControllerState.STOPPED


def test_a_state_from_the_future_is_refused_and_never_becomes_the_task_clock(model):
    """A state an hour ahead is not answered, nor taken as the task's clock.

    Issue 22, case 4: it started the task there, sent every gripper event and stopped the
    suppression for an hour (max error after zeta T 99 deg).
    """
    controller = _controller(model, stale_after_ns=5 * MS, future_after_ns=50 * MS)
    controller.set_gripper_events([GripperEvent(1.0, "grip"), GripperEvent(2.0, "release")])
    hour = 3600 * 10**9
    answer = controller.answer(hour, 0, HOME, STILL)
    assert isinstance(answer, Rejection) and answer.kind == "future_states"
    assert controller.task_start_ns is None and controller.state is ControllerState.WAITING
    first = controller.answer(0, 0, HOME, STILL)
    assert first.task_time_s == 0.0 and first.gripper == ()
    assert isinstance(controller.answer(hour, MS, HOME, STILL), Rejection)  # mid-task too
    assert controller.answer(2 * MS, 2 * MS, HOME, STILL).gripper == ()  # no event sent early
    assert isinstance(controller.answer(50 * MS, 0, HOME, STILL), Command)  # within the lead


def test_the_suppression_never_waits_on_a_stamp_that_went_back(model):
    """A stamp ahead that was answered must not hold back the next requests."""
    controller = _controller(model)
    asks = {k: controller.answer(k * MS, k * MS, HOME, STILL).suppress_gravity
            for k in (0, 1, 150)}
    assert asks == {0: True, 1: False, 150: True}
    assert controller.answer(2 * MS, 2 * MS, HOME, STILL).suppress_gravity  # went back: ask
    later = [k for k in range(3, 200)
             if controller.answer(k * MS, k * MS, HOME, STILL).suppress_gravity]
    assert later == [102]  # 100 ms after the last request, not 100 ms after the 150 ms one


def test_the_controllers_limits_table_says_what_its_policy_does():
    from ptc_controller.node import PrescribedTimeControllerNode
    from ptc_controller.parameters import LIMITS, PARAMETERS
    from ptc_msgs_util.boundary import STAMP_LAG_S, STAMP_LEAD_S
    from ptc_msgs_util.parameters import defaults

    values = defaults(PARAMETERS)
    policy = PrescribedTimeControllerNode._policy(values)
    states = LIMITS.of("/robot/joint_states")
    assert policy.stale_after_ns == pytest.approx(states[STAMP_LAG_S] * 1e9)
    assert policy.future_after_ns == pytest.approx(states[STAMP_LEAD_S] * 1e9)
