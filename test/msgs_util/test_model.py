"""The right-arm model: joint order, limits, and the terms of eq. (1) against each other."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_configuration

from ptc_msgs_util.arm_model import ArmModel, ModelMismatch, default_urdf_path
from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS


def test_joints_are_the_right_arm_in_kinematic_order(model):
    assert model.joint_names == RIGHT_ARM_JOINTS
    assert model.nv == 7


def test_limits_match_the_paper_and_the_urdf(model):
    np.testing.assert_array_equal(model.torque_limit, [50, 50, 50, 50, 15, 15, 15])
    np.testing.assert_array_equal(model.velocity_limit, [1.5, 1.5, 1.5, 1.5, 4, 4, 4])
    assert model.position_lower[0] == pytest.approx(-1.70167993878)
    assert model.position_upper[3] == pytest.approx(2.618)
    assert np.all(model.position_lower < model.position_upper)
    np.testing.assert_allclose(model.viscous_friction, 0.7)


def test_mass_matrix_is_symmetric_positive_definite(model, rng):
    for _ in range(20):
        mass = model.mass_matrix(random_configuration(model, rng))
        np.testing.assert_allclose(mass, mass.T, atol=1e-12)
        assert np.linalg.eigvalsh(mass).min() > 0.0


def test_gravity_is_the_gradient_of_potential_energy(model, rng):
    step = 1e-6
    for _ in range(10):
        q = random_configuration(model, rng)
        gradient = np.array([
            (model.potential_energy(q + step * e) - model.potential_energy(q - step * e))
            / (2 * step) for e in np.eye(7)
        ])
        np.testing.assert_allclose(model.gravity(q), gradient, atol=1e-5)


def test_inverse_and_forward_dynamics_agree_with_eq_1(model, rng):
    for _ in range(10):
        q = random_configuration(model, rng)
        dq, ddq, disturbance = rng.normal(size=(3, 7))
        tau = (model.mass_matrix(q) @ ddq + model.coriolis_centripetal(q, dq)
               + model.gravity(q) + model.friction(dq))
        np.testing.assert_allclose(model.inverse_dynamics(q, dq, ddq), tau, atol=1e-9)
        np.testing.assert_allclose(
            model.forward_dynamics(q, dq, tau + disturbance, disturbance), ddq, atol=1e-8)


def test_coriolis_is_quadratic_in_velocity(model, rng):
    q = random_configuration(model, rng)
    dq = rng.normal(size=7)
    np.testing.assert_allclose(model.coriolis_centripetal(q, 2 * dq),
                               4 * model.coriolis_centripetal(q, dq), atol=1e-9)


def test_mismatch_scales_the_links_and_adds_rotor_inertia(model, rng):
    heavier = model.with_mismatch(ModelMismatch(mass_scale=1.2, rotor_inertia_kg_m2=0.05))
    q = random_configuration(model, rng)
    np.testing.assert_allclose(heavier.gravity(q), 1.2 * model.gravity(q), atol=1e-9)
    np.testing.assert_allclose(heavier.mass_matrix(q),
                               1.2 * model.mass_matrix(q) + 0.05 * np.eye(7), atol=1e-9)
    coulomb = model.with_mismatch(ModelMismatch(coulomb_friction_nm=0.3))
    np.testing.assert_allclose(coulomb.friction(np.full(7, 1.0)), 0.7 + 0.3, atol=1e-9)
    np.testing.assert_allclose(coulomb.friction(np.full(7, -1.0)), -1.0, atol=1e-9)


@pytest.mark.parametrize("field, value", [("mass_scale", 0.0), ("mass_scale", float("nan")),
                                          ("rotor_inertia_kg_m2", -1.0),
                                          ("coulomb_friction_nm", -0.1)])
def test_invalid_mismatch_is_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        ModelMismatch(**{field: value})


def test_saturate_clips_to_the_torque_limits(model):
    torque = np.array([80.0, -80.0, 10.0, -10.0, 20.0, -20.0, 1.0])
    np.testing.assert_array_equal(model.saturate(torque), [50, -50, 10, -10, 15, -15, 1])


def test_a_missing_or_wrong_urdf_is_a_clear_error(tmp_path):
    assert default_urdf_path().is_file()
    with pytest.raises(FileNotFoundError, match="URDF not found"):
        ArmModel(tmp_path / "nope.urdf")
    other = tmp_path / "other.urdf"
    other.write_text('<robot name="r"><link name="a"/><link name="b"/>'
                     '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                     '<axis xyz="0 0 1"/><limit effort="1" lower="-1" upper="1" velocity="1"/>'
                     '</joint></robot>')
    with pytest.raises(ValueError, match="has no joints"):
        ArmModel(other)


def test_end_effector_moves_with_the_shoulder(model):
    q = np.array([0.0, -0.9, 0.0, 1.9, 0.0, 0.6, 0.0])
    turned = q.copy()
    turned[0] = 0.5
    start, end = model.end_effector_position(q), model.end_effector_position(turned)
    # s0 is a vertical axis: a pure yaw keeps the height and changes the planar position.
    assert start[2] == pytest.approx(end[2], abs=1e-9)
    assert np.linalg.norm(start[:2] - end[:2]) > 0.1
