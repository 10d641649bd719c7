"""The plant: RK4 order, equilibrium, torque saturation, hard stops, the disturbance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptc_baxter_sim.plant import NO_DISTURBANCE, ArmPlant, Disturbance

POSE = np.array([0.092, -1.381, 0.038, 1.731, -0.008, 1.221, 0.132])


def _final_state(model, dt_s, torque, duration_s=0.2):
    plant = ArmPlant(model, dt_s, Disturbance(), POSE, np.zeros(7))
    for _ in range(int(round(duration_s / dt_s))):
        plant.step(torque)
    return plant.q


def test_rk4_converges_with_fourth_order(model):
    torque = model.gravity(POSE) + np.array([3.0, -4.0, 1.0, 2.0, 0.3, -0.2, 0.1])
    exact = _final_state(model, 1.25e-4, torque)
    coarse = np.abs(_final_state(model, 2e-3, torque) - exact).max()
    fine = np.abs(_final_state(model, 1e-3, torque) - exact).max()
    assert coarse / fine > 12.0  # 2^4 = 16 for a fourth-order method
    assert fine < 1e-9


def test_gravity_torque_holds_the_arm_still(model):
    plant = ArmPlant(model, 1e-3, NO_DISTURBANCE, POSE, np.zeros(7))
    for _ in range(1000):
        plant.step(model.gravity(POSE))
    np.testing.assert_allclose(plant.q, POSE, atol=1e-9)
    assert plant.time_s == pytest.approx(1.0)


def test_torque_is_saturated_at_the_limits(model):
    plant = ArmPlant(model, 1e-3, NO_DISTURBANCE, POSE, np.zeros(7))
    applied = plant.step(np.array([500.0, -500.0, 0.0, 0.0, 100.0, -100.0, 0.0]))
    np.testing.assert_array_equal(applied[[0, 1, 4, 5]], [50.0, -50.0, 15.0, -15.0])


def test_joint_limits_are_hard_stops(model):
    start = POSE.copy()
    start[0] = model.position_upper[0] - 0.01
    plant = ArmPlant(model, 1e-3, NO_DISTURBANCE, start, np.zeros(7))
    push = model.gravity(start)
    push[0] = 20.0  # drive right_s0 into its upper stop
    for _ in range(500):
        plant.step(push)
        assert plant.q[0] <= model.position_upper[0]
    assert plant.q[0] == model.position_upper[0]  # held on the stop, not bouncing off it
    assert plant.dq[0] == 0.0
    assert plant.limit_hits > 0
    push[0] = -20.0  # pulled back, it leaves the stop
    for _ in range(100):
        plant.step(push)
    assert plant.q[0] < model.position_upper[0] - 0.1


def test_disturbance_is_a_sine_plus_bias():
    disturbance = Disturbance(0.1, 5.0, 0.05)
    assert disturbance.at(0.0) == pytest.approx(0.05)
    assert disturbance.at(math.pi / 10) == pytest.approx(0.15)
    with pytest.raises(ValueError, match="amplitude_nm"):
        Disturbance(math.nan)


def test_bad_step_or_state_is_rejected(model):
    with pytest.raises(ValueError, match="dt_s"):
        ArmPlant(model, 0.0)
    with pytest.raises(ValueError, match="7 joints"):
        ArmPlant(model, 1e-3, q0=np.zeros(6))
    with pytest.raises(ValueError, match="finite"):
        ArmPlant(model, 1e-3, q0=np.full(7, math.nan))


def test_the_disturbances_phase_shifts_it_alike_in_one_arm_a_batch_and_the_parameters():

    from ptc_baxter_sim.parameters import PARAMETERS, disturbance, plant_values
    from ptc_baxter_sim.plant import DisturbanceColumns
    from ptc_msgs_util.arm_model import ModelMismatch
    from ptc_msgs_util.parameters import defaults

    shifted = Disturbance(0.1, 5.0, 0.05, phase_rad=math.pi / 2)
    assert shifted.at(0.0) == pytest.approx(0.15)  # a sin(pi/2) + b
    assert shifted.at(0.3) == pytest.approx(0.1 * math.cos(1.5) + 0.05)
    columns = DisturbanceColumns([Disturbance(), shifted])
    np.testing.assert_array_equal(columns.at(0.3)[:, 0], [Disturbance().at(0.3), shifted.at(0.3)])
    values = {**defaults(PARAMETERS), **plant_values(shifted, ModelMismatch())}
    assert disturbance(values) == shifted  # the robot's parameters carry it to the node
