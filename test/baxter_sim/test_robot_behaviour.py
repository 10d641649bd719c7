"""Baxter's command behaviours around the plant (ptc_baxter_sim.robot), against the Rethink spec.

Spec (real Baxter, Rethink SDK): in TORQUE mode the newest command is applied with a
zero-order hold plus the robot's own gravity compensation G(q), unless
``suppress_gravity_compensation`` arrived within the last 0.2 s; with no new command for
longer than the command timeout (default 0.2 s) the arm leaves torque mode and holds the
position it had at that moment; disabled: no motor torque, commands ignored; enabling again:
HOLD at the current position.  Plant step 1e-3 s; the plant and the robot share one model,
so the robot's gravity compensation is exact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptc_baxter_sim.plant import NO_DISTURBANCE, ArmPlant, Disturbance
from ptc_baxter_sim.robot import ArmMode, RobotConfig, SimulatedRightArm, validate_timeout
from ptc_msgs_util.baxter import DEFAULT_COMMAND_TIMEOUT_S, HOME_POSE_RAD

DT = 1e-3
HOME = np.array(HOME_POSE_RAD)
ZERO = np.zeros(7)
PAPER_DISTURBANCE = Disturbance(0.1, 5.0, 0.0)
ONE_DEGREE = math.radians(1.0)


def make_arm(model, q0=HOME, disturbance=NO_DISTURBANCE, enabled=True, **config):
    plant = ArmPlant(model, DT, disturbance, np.array(q0, dtype=float), np.zeros(7))
    return SimulatedRightArm(plant, RobotConfig(**config), enabled=enabled)


def ticks(seconds: float) -> int:
    return int(round(seconds / DT))


def run_commanding(arm, torque, seconds, suppress_period_s=None):
    """Command ``torque`` at every tick (and suppress every ``suppress_period_s``); results."""
    results = []
    last_suppression = -math.inf
    for _ in range(ticks(seconds)):
        t = arm.plant.time_s
        if suppress_period_s is not None and t - last_suppression >= suppress_period_s - 1e-12:
            arm.suppress_gravity_compensation(t)
            last_suppression = t
        arm.command_torque(t, torque)
        results.append(arm.step(t))
    return results


# --- TORQUE mode and gravity compensation -----------------------------------------------------
def test_default_timeout_is_the_robots():
    assert RobotConfig().command_timeout_s == DEFAULT_COMMAND_TIMEOUT_S == 0.2
    assert RobotConfig().gravity_suppression_window_s == pytest.approx(0.2)


def test_zero_command_without_suppression_is_gravity_compensated(model):
    arm = make_arm(model)
    for _ in range(ticks(1.0)):
        t = arm.plant.time_s
        q = arm.plant.q.copy()
        arm.command_torque(t, ZERO)
        result = arm.step(t)
        assert result.mode is ArmMode.TORQUE
        assert not result.timed_out
        np.testing.assert_allclose(result.gravity_torque, model.gravity(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(result.motor_torque, model.gravity(q), rtol=0, atol=1e-12)
    assert np.abs(arm.plant.q - HOME).max() < 1e-6
    assert arm.timeouts == 0
    # The test is meaningful: G(HOME) is far from zero (the shoulder carries ~26 Nm).
    assert np.abs(model.gravity(HOME)).max() > 10.0


def test_torque_command_is_applied_on_top_of_gravity(model, rng):
    arm = make_arm(model)
    for _ in range(20):
        t = arm.plant.time_s
        command = rng.uniform(-3.0, 3.0, 7)
        q = arm.plant.q.copy()
        arm.command_torque(t, command)
        result = arm.step(t)
        np.testing.assert_allclose(result.motor_torque, command + model.gravity(q), atol=1e-12)
        np.testing.assert_allclose(result.applied_torque,
                                   model.saturate(command + model.gravity(q)), atol=1e-12)


def test_newest_command_is_held_between_commands(model):
    """Zero-order hold: ticks without a new message (within the timeout) reuse the last one."""
    arm = make_arm(model)
    command = np.array([1.0, -2.0, 0.5, 1.5, 0.2, -0.1, 0.05])
    arm.command_torque(arm.plant.time_s, command)
    arm.suppress_gravity_compensation(arm.plant.time_s)
    for _ in range(ticks(0.15)):
        result = arm.step(arm.plant.time_s)
        assert result.mode is ArmMode.TORQUE
        np.testing.assert_array_equal(result.motor_torque, command)
    newer = -command
    arm.command_torque(arm.plant.time_s, newer)
    np.testing.assert_array_equal(arm.step(arm.plant.time_s).motor_torque, newer)


def test_zero_command_with_suppression_lets_the_arm_fall(model):
    arm = make_arm(model)
    results = run_commanding(arm, ZERO, 0.5, suppress_period_s=0.1)
    for result in results:
        assert result.mode is ArmMode.TORQUE
        np.testing.assert_array_equal(result.gravity_torque, ZERO)
        np.testing.assert_array_equal(result.motor_torque, ZERO)
    assert np.abs(arm.plant.q - HOME).max() > ONE_DEGREE
    # It falls the way gravity pulls: potential energy goes down.
    assert model.potential_energy(arm.plant.q) < model.potential_energy(HOME)


def test_suppression_lasts_the_window_after_each_message(model):
    arm = make_arm(model)
    arm.suppress_gravity_compensation(1.0)
    assert arm.gravity_compensation_suppressed(1.0)
    assert arm.gravity_compensation_suppressed(1.19)
    assert not arm.gravity_compensation_suppressed(1.21)
    arm.suppress_gravity_compensation(1.15)  # a refresh extends it
    assert arm.gravity_compensation_suppressed(1.34)
    assert not arm.gravity_compensation_suppressed(1.36)


def test_suppression_that_stops_gives_compensation_back(model):
    arm = make_arm(model)
    run_commanding(arm, ZERO, 0.3, suppress_period_s=0.1)  # last suppression at t = 0.2
    last_suppression = 0.2
    assert arm.gravity_compensation_suppressed(arm.plant.time_s)
    compensated = suppressed = 0
    for _ in range(ticks(0.4)):
        t = arm.plant.time_s
        q = arm.plant.q.copy()
        arm.command_torque(t, ZERO)
        result = arm.step(t)
        assert result.mode is ArmMode.TORQUE
        age = t - last_suppression
        if age < 0.2 - DT / 2:
            np.testing.assert_array_equal(result.gravity_torque, ZERO)
            suppressed += 1
        elif age > 0.2 + DT / 2:
            np.testing.assert_allclose(result.gravity_torque, model.gravity(q), atol=1e-12)
            np.testing.assert_allclose(result.motor_torque, model.gravity(q), atol=1e-12)
            compensated += 1
    assert suppressed >= ticks(0.1) - 2 and compensated >= ticks(0.2) - 2


# --- command timeout -----------------------------------------------------------------------------
@pytest.mark.parametrize("timeout_s", [DEFAULT_COMMAND_TIMEOUT_S, 0.0205])
def test_timeout_happens_within_one_tick_after_the_timeout(model, timeout_s):
    arm = make_arm(model)
    arm.set_command_timeout(timeout_s)
    command = np.array([2.0, 3.0, -1.0, 2.0, 0.3, 0.2, -0.2])
    run_commanding(arm, command, 0.3)
    t_c = arm.plant.time_s - DT  # time of the last command
    seen_timeout = None
    for _ in range(ticks(timeout_s) + 5):
        t = arm.plant.time_s
        result = arm.step(t)
        if seen_timeout is None:
            if result.timed_out:
                seen_timeout = t
                assert result.mode is ArmMode.HOLD
            else:
                assert result.mode is ArmMode.TORQUE
                assert t - t_c <= timeout_s + 1e-12  # not later than timeout + 1 tick
        else:
            assert not result.timed_out  # one timeout, reported once
            assert result.mode is ArmMode.HOLD
    assert seen_timeout is not None
    assert seen_timeout - t_c > timeout_s - 1e-12  # not earlier
    assert seen_timeout - t_c <= timeout_s + DT + 1e-9  # within timeout + 1 tick
    assert arm.timeouts == 1


def _run_until_timeout(arm):
    """Step without commands until the timeout; q at the start of the timeout step."""
    while True:
        t = arm.plant.time_s
        q_before = arm.plant.q.copy()
        result = arm.step(t)
        if result.timed_out:
            assert result.mode is ArmMode.HOLD
            return q_before
        assert result.mode is ArmMode.TORQUE
        assert t < 5.0, "no timeout"


def test_after_a_timeout_the_arm_holds_under_the_papers_disturbance(model):
    arm = make_arm(model, disturbance=PAPER_DISTURBANCE)
    run_commanding(arm, ZERO, 0.3)  # gravity-compensated, only D(t) moves it
    q_hold = _run_until_timeout(arm)
    assert arm.timeouts == 1
    worst = 0.0
    for _ in range(ticks(2.0)):
        result = arm.step(arm.plant.time_s)
        assert result.mode is ArmMode.HOLD
        assert not result.timed_out
        worst = max(worst, np.abs(arm.plant.q - q_hold).max())
    assert worst < math.radians(0.5)
    assert arm.timeouts == 1


def test_without_the_hold_the_disturbance_would_move_the_arm(model):
    """Control for the test above: without the hold servo the arm drifts further.

    The same 2 s with a zero (compensated) torque command drift further than the hold
    allows, so the hold servo is what keeps the arm there.
    """
    arm = make_arm(model, disturbance=PAPER_DISTURBANCE)
    run_commanding(arm, ZERO, 2.3)
    assert np.abs(arm.plant.q - HOME).max() > math.radians(0.5)


def test_hold_position_is_the_one_at_the_timeout_not_at_the_last_command(model):
    arm = make_arm(model, command_timeout_s=0.05)
    run_commanding(arm, np.array([3.0, 5.0, 0.0, 3.0, 0.0, 0.4, 0.0]), 0.1)
    q_at_last_command = arm.plant.q.copy()
    q_hold = _run_until_timeout(arm)
    # The held command kept the arm moving until the timeout: the two positions differ.
    assert np.abs(q_hold - q_at_last_command).max() > 0.2 * ONE_DEGREE
    for _ in range(ticks(1.0)):
        arm.step(arm.plant.time_s)
    # Damped at 40 rad/s per joint: after 1 s nothing measurable of the motion is left.
    np.testing.assert_allclose(arm.plant.q, q_hold, atol=1e-6)
    np.testing.assert_allclose(arm.plant.dq, ZERO, atol=1e-6)


def test_hold_servo_stops_a_moving_arm_quickly_and_without_much_overshoot(model):
    """The hold servo is critically damped at hold_frequency_rad_s.

    Unsaturated, each joint of the PD + G servo is a critically damped second-order loop
    at w = hold_frequency_rad_s if it were alone: the excursion from the hold position peaks
    at |v0| / (w e).  The joints are coupled through M(q), so allow twice that (in norm), and
    require the error to be gone (< 1 % of the peak) after 10 / w.
    """
    omega = RobotConfig().hold_frequency_rad_s
    arm = make_arm(model, command_timeout_s=0.02)
    run_commanding(arm, np.array([0.3, 0.5, -0.3, 0.3, 0.03, 0.03, -0.03]), 0.05)
    while True:
        q0, v0 = arm.plant.q.copy(), arm.plant.dq.copy()
        result = arm.step(arm.plant.time_s)
        if result.timed_out:
            break
    errors = []
    for _ in range(int(round(10.0 / omega / DT))):
        errors.append(np.abs(arm.plant.q - q0))
        np.testing.assert_array_equal(result.applied_torque, result.motor_torque)  # unsaturated
        result = arm.step(arm.plant.time_s)
    peak = np.linalg.norm(v0) / (omega * math.e)  # the joints are coupled: compare norms
    excursion = np.linalg.norm(np.array(errors), axis=1)
    assert peak > 3e-4  # the arm was moving: a real transient
    assert excursion.max() < 2.0 * peak
    assert excursion[-1] < 0.01 * peak


def test_hold_brings_a_fast_arm_back_to_the_timeout_position(model):
    """Even when stopping it saturates the motors (~2.6 rad/s at the timeout)."""
    arm = make_arm(model)
    run_commanding(arm, np.array([4.0, 6.0, -2.0, 4.0, 0.5, 0.5, -0.5]), 0.2)
    q_hold = _run_until_timeout(arm)
    assert np.abs(arm.plant.dq).max() > 1.0
    for _ in range(ticks(2.0)):
        arm.step(arm.plant.time_s)
    np.testing.assert_allclose(arm.plant.q, q_hold, atol=0.01 * ONE_DEGREE)


def test_a_new_command_after_the_timeout_reenters_torque_mode(model):
    arm = make_arm(model)
    run_commanding(arm, ZERO, 0.05)
    for _ in range(ticks(0.3)):
        arm.step(arm.plant.time_s)
    assert arm.mode is ArmMode.HOLD and arm.timeouts == 1
    t = arm.plant.time_s
    command = np.array([1.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1])
    q = arm.plant.q.copy()
    arm.command_torque(t, command)
    result = arm.step(t)
    assert result.mode is ArmMode.TORQUE and not result.timed_out
    np.testing.assert_allclose(result.motor_torque, command + model.gravity(q), atol=1e-12)
    # and it times out again, counted a second time
    for _ in range(ticks(0.3)):
        arm.step(arm.plant.time_s)
    assert arm.mode is ArmMode.HOLD and arm.timeouts == 2


def test_start_up_mode_is_hold_and_holds_still(model):
    arm = make_arm(model)
    assert arm.mode is ArmMode.HOLD
    for _ in range(ticks(0.5)):
        result = arm.step(arm.plant.time_s)
        assert result.mode is ArmMode.HOLD and not result.timed_out
    assert np.abs(arm.plant.q - HOME).max() < 1e-6
    assert arm.timeouts == 0  # HOLD at start-up is not a timeout


@pytest.mark.parametrize("bad", [0.0, -0.1, -math.inf, math.nan, math.inf])
def test_set_command_timeout_rejects_non_positive_or_non_finite(model, bad):
    arm = make_arm(model)
    with pytest.raises(ValueError):
        arm.set_command_timeout(bad)
    assert arm.command_timeout_s == DEFAULT_COMMAND_TIMEOUT_S  # unchanged
    with pytest.raises(ValueError):
        RobotConfig(command_timeout_s=bad)
    with pytest.raises(ValueError):
        validate_timeout(bad)


def test_set_command_timeout_accepts_a_short_one_and_uses_it(model):
    arm = make_arm(model)
    arm.set_command_timeout(0.02)
    assert arm.command_timeout_s == 0.02
    run_commanding(arm, ZERO, 0.01)
    modes = [arm.step(arm.plant.time_s).mode for _ in range(ticks(0.05))]
    # 20 ms after the last command (+1 tick at most) the arm is in HOLD, not after 200 ms.
    assert modes[ticks(0.02) + 1] is ArmMode.HOLD
    assert modes[ticks(0.02) - 2] is ArmMode.TORQUE
    assert arm.timeouts == 1


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_hold_frequency_must_be_positive_and_finite(bad):
    with pytest.raises(ValueError):
        RobotConfig(hold_frequency_rad_s=bad)


# --- enable / disable ------------------------------------------------------------------------
def test_disabled_arm_ignores_commands_and_sags(model):
    arm = make_arm(model, enabled=False)
    assert arm.mode is ArmMode.DISABLED
    for _ in range(ticks(0.5)):
        t = arm.plant.time_s
        arm.command_torque(t, model.gravity(arm.plant.q))  # would hold it if applied
        result = arm.step(t)
        assert result.mode is ArmMode.DISABLED
        assert arm.mode is ArmMode.DISABLED
        np.testing.assert_array_equal(result.motor_torque, ZERO)
        np.testing.assert_array_equal(result.applied_torque, ZERO)
        np.testing.assert_array_equal(result.gravity_torque, ZERO)
    assert np.abs(arm.plant.q - HOME).max() > ONE_DEGREE
    assert model.potential_energy(arm.plant.q) < model.potential_energy(HOME)
    assert arm.timeouts == 0


def test_disabling_a_commanded_arm_removes_torque_and_enabling_holds(model):
    arm = make_arm(model)
    run_commanding(arm, np.full(7, 0.5), 0.05)
    arm.set_enabled(False)
    for _ in range(ticks(0.05)):  # a short sag (see the xfail below for a longer one)
        t = arm.plant.time_s
        arm.command_torque(t, np.full(7, 0.5))
        result = arm.step(t)
        assert result.mode is ArmMode.DISABLED
        np.testing.assert_array_equal(result.applied_torque, ZERO)
    # Enabling: HOLD at the current position, not TORQUE with the old or the ignored command.
    q_enable = arm.plant.q.copy()
    arm.set_enabled(True)
    assert arm.mode is ArmMode.HOLD
    result = arm.decide(arm.plant.time_s)
    assert result.mode is ArmMode.HOLD
    for _ in range(ticks(1.0)):
        result = arm.step(arm.plant.time_s)
        assert result.mode is ArmMode.HOLD
    np.testing.assert_allclose(arm.plant.q, q_enable, atol=1e-6)
    # it had sagged (and was still moving): holding HOME or the old command would fail above
    assert np.abs(q_enable - HOME).max() > 0.2 * ONE_DEGREE
    assert arm.timeouts == 0  # disabling is not a command timeout


def test_the_e_stop_disables_and_enabling_waits_for_a_reset(model):
    arm = make_arm(model)
    run_commanding(arm, np.full(7, 0.5), 0.05)
    arm.stop()
    assert arm.stopped and arm.mode is ArmMode.DISABLED
    arm.command_torque(arm.plant.time_s, np.full(7, 0.5))  # ignored while stopped
    np.testing.assert_array_equal(arm.step(arm.plant.time_s).applied_torque, ZERO)
    assert not arm.set_enabled(True) and arm.mode is ArmMode.DISABLED
    arm.reset()
    assert not arm.stopped and arm.mode is ArmMode.DISABLED  # reset alone does not enable
    assert arm.set_enabled(True) and arm.mode is ArmMode.HOLD


def test_enabling_at_rest_holds_exactly_there(model):
    arm = make_arm(model, enabled=False)
    for _ in range(ticks(0.2)):
        arm.step(arm.plant.time_s)
    arm.plant.reset(arm.plant.q.copy(), np.zeros(7), arm.plant.time_s)  # come to rest there
    q_enable = arm.plant.q.copy()
    arm.set_enabled(True)
    for _ in range(ticks(0.5)):
        arm.step(arm.plant.time_s)
    np.testing.assert_allclose(arm.plant.q, q_enable, atol=1e-6)


# --- saturation, decide vs step ------------------------------------------------------------
def test_huge_command_is_applied_at_the_torque_limits(model):
    arm = make_arm(model)
    huge = np.array([1e4, -1e4, 1e4, -1e4, 1e4, -1e4, 1e4])
    arm.command_torque(0.0, huge)
    result = arm.step(0.0)
    np.testing.assert_array_equal(result.applied_torque, np.sign(huge) * model.torque_limit)
    np.testing.assert_array_equal(model.torque_limit, [50, 50, 50, 50, 15, 15, 15])
    # the motor request itself is not clipped (command + gravity)
    np.testing.assert_allclose(result.motor_torque, huge + model.gravity(HOME), atol=1e-9)


def test_saturated_command_moves_the_plant_like_the_limit_torque(model):
    """What the plant receives is sat(motor): a huge command and the limit torque agree."""
    huge = make_arm(model)
    limit = make_arm(model)
    command = np.array([1e4, -1e4, 1e4, -1e4, 1e4, -1e4, 1e4])
    for arm in (huge, limit):
        arm.suppress_gravity_compensation(0.0)
    for _ in range(5):
        t = huge.plant.time_s
        huge.command_torque(t, command)
        limit.command_torque(t, np.sign(command) * model.torque_limit)
        huge.step(t)
        limit.step(t)
    np.testing.assert_array_equal(huge.plant.q, limit.plant.q)


def test_decide_does_not_move_the_plant(model):
    arm = make_arm(model)
    arm.command_torque(0.0, np.full(7, 3.0))
    q, dq, steps = arm.plant.q.copy(), arm.plant.dq.copy(), arm.plant.steps
    first = arm.decide(0.0)
    second = arm.decide(0.0)
    np.testing.assert_array_equal(arm.plant.q, q)
    np.testing.assert_array_equal(arm.plant.dq, dq)
    assert arm.plant.steps == steps
    np.testing.assert_array_equal(first.motor_torque, second.motor_torque)


def test_step_is_decide_then_plant_step(model, rng):
    stepped = make_arm(model, disturbance=PAPER_DISTURBANCE, command_timeout_s=0.03)
    manual = make_arm(model, disturbance=PAPER_DISTURBANCE, command_timeout_s=0.03)
    for k in range(200):
        t = stepped.plant.time_s
        assert manual.plant.time_s == t
        if k < 50 and k % 3 == 0:  # commands, then silence (a timeout at ~80 ms)
            command = rng.uniform(-5.0, 5.0, 7)
            stepped.command_torque(t, command)
            manual.command_torque(t, command)
        if k % 100 == 0:
            stepped.suppress_gravity_compensation(t)
            manual.suppress_gravity_compensation(t)
        result = stepped.step(t)
        decided = manual.decide(t)
        applied = manual.plant.step(decided.motor_torque)
        assert result.mode is decided.mode and result.timed_out == decided.timed_out
        np.testing.assert_array_equal(result.motor_torque, decided.motor_torque)
        np.testing.assert_array_equal(result.applied_torque, applied)
        np.testing.assert_array_equal(stepped.plant.q, manual.plant.q)
        np.testing.assert_array_equal(stepped.plant.dq, manual.plant.dq)
    assert stepped.timeouts == manual.timeouts == 1


def test_enabling_a_falling_arm_brings_it_to_rest_where_it_was(model):
    arm = make_arm(model, enabled=False)
    for _ in range(ticks(0.2)):  # sag for 0.2 s: ~3 rad/s on the shoulder
        arm.step(arm.plant.time_s)
    assert np.abs(arm.plant.dq).max() > 2.0
    q_enable = arm.plant.q.copy()
    arm.set_enabled(True)
    fastest = 0.0
    for _ in range(ticks(3.0)):
        arm.step(arm.plant.time_s)
        fastest = max(fastest, np.abs(arm.plant.dq).max())
    # A stopping servo never needs more than a few times the speed it started with.
    assert fastest < 10.0
    np.testing.assert_allclose(arm.plant.q, q_enable, atol=0.5 * ONE_DEGREE)
