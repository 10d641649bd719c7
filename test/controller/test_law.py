"""The clipped prescribed-time law: derivation, prescribed-time convergence, gain bounds."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ptc_baxter_sim.plant import NO_DISTURBANCE
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_controller.law import (
    GainSchedule,
    LawOutput,
    PrescribedTimeExpired,
    PrescribedTimeLaw,
    PrescribedTimeParams,
    scaling_gain_mu1,
)
from ptc_controller.tracking import TrackingController
from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.pick_and_place import PICK_AND_PLACE_WAYPOINTS

HOME = np.array(PICK_AND_PLACE_WAYPOINTS[0][2])


class PrintedLaw21(PrescribedTimeLaw):
    """Eq. (21) exactly as printed: tau = -M_hat [(k+theta+eta psi^2) z + ddq_r] + G + F."""

    def compute(self, t_s, q, dq, q_r, dq_r, ddq_r):
        return super().compute(t_s, q, dq, q_r, dq_r, -ddq_r)


class PrintedLaw42(PrescribedTimeLaw):
    """Eq. (42) exactly as printed: the feed-forward also scaled by -mu1^2."""

    def compute(self, t_s, q, dq, q_r, dq_r, ddq_r):
        mu1 = scaling_gain_mu1(t_s, self.params)
        return super().compute(t_s, q, dq, q_r, dq_r, -mu1 * mu1 * ddq_r)


class LawWithCoriolis(PrescribedTimeLaw):
    """The derived law plus C(q, dq) dq: isolates the feed-forward from what (21) omits."""

    def compute(self, t_s, q, dq, q_r, dq_r, ddq_r):
        out = super().compute(t_s, q, dq, q_r, dq_r, ddq_r)
        coriolis = (pin.nonLinearEffects(self._model, self._data, q, dq)
                    - pin.computeGeneralizedGravity(self._model, self._data, q))
        return LawOutput(out.torque + coriolis, out.mu1, out.w, out.z, out.psi)


def _run_with_law(law_class, scenario, reference, model):
    controller = TrackingController(law_class(scenario.law, model))
    return run_offline(scenario, reference, model, controller=controller)


def _s0_only_reference() -> PiecewiseQuintic:
    """right_s0 turns 0.8 rad in 3 s and back; every other joint rests at home."""
    moved = HOME.copy()
    moved[0] += 0.8
    return PiecewiseQuintic(RIGHT_ARM_JOINTS, [0.0, 3.0, 6.0], [HOME, moved, HOME])


IDEAL = Scenario(disturbance=NO_DISTURBANCE, initial_offset_deg=0.0, delay_ticks=0,
                 duration_s=6.0)


def test_derived_feed_forward_tracks_and_the_printed_law_does_not(model):
    reference = _s0_only_reference()
    errors = {}
    for law_class in (PrescribedTimeLaw, PrintedLaw21, PrintedLaw42, LawWithCoriolis):
        run = _run_with_law(law_class, IDEAL, reference, model).run
        errors[law_class.__name__] = np.degrees(np.abs(run.error)).max(axis=0)
    derived_s0 = errors["PrescribedTimeLaw"][0]
    # As printed, the feed-forward has the wrong sign: degrees of error on s0.
    assert errors["PrintedLaw21"][0] > 1.0
    assert errors["PrintedLaw42"][0] > 1.0
    assert errors["PrintedLaw21"][0] > 50 * derived_s0
    # The derived law: what is left on s0 is the uncompensated Coriolis coupling (the pitch
    # joints' centripetal motion feeds back through dM11/dq), hundredths of a degree ...
    assert derived_s0 < 0.05
    # ... and with C(q, dq) dq supplied, the feed-forward alone is exact to < 0.01 deg on
    # every joint at 1 kHz (only the zero-order hold of the torque remains).
    assert errors["LawWithCoriolis"].max() < 0.01


STILL_POSE = np.array([0.0, -1.9, 0.0, 1.9, 0.0, 1.25, 0.0])  # gravity < 32 % of limits


@pytest.mark.parametrize("offset_deg", [5.0, 30.0])
def test_prescribed_time_convergence_beats_a_fixed_gain_baseline(offset_deg):
    reference = PiecewiseQuintic(RIGHT_ARM_JOINTS, [0.0, 10.0], [STILL_POSE, STILL_POSE])

    def relative_error(schedule):
        law = PrescribedTimeParams(terminal_time_s=1.0, zeta=0.99, schedule=schedule)
        scenario = Scenario(law=law, disturbance=NO_DISTURBANCE, initial_offset_deg=offset_deg,
                            dt_s=2e-5, delay_ticks=0, duration_s=1.0)
        run = run_offline(scenario, reference).run
        norm = np.linalg.norm(run.error, axis=1)
        at = {fraction: norm[np.searchsorted(run.time_s, fraction - 1e-9)] / norm[0]
              for fraction in (0.9, 0.99)}
        assert np.all(np.abs(run.command_torque) < run.torque_limit_nm)  # never saturated
        return at

    prescribed = relative_error(GainSchedule.CLIPPED)
    baseline = relative_error(GainSchedule.FIXED)
    assert prescribed[0.9] <= 0.01
    assert prescribed[0.99] <= 0.001
    assert baseline[0.99] > 0.05


def test_mu1_rises_to_its_clip_and_holds():
    params = PrescribedTimeParams(terminal_time_s=6.0, zeta=0.4)
    times = np.linspace(0.0, 30.0, 3001)
    values = np.array([scaling_gain_mu1(t, params) for t in times])
    assert values[0] == 1.0
    assert np.all(np.diff(values) >= 0.0)
    assert values.max() == pytest.approx(1.0 / (1.0 - 0.4))
    assert np.all(values <= params.mu1_max + 1e-12)
    assert scaling_gain_mu1(2.4, params) == pytest.approx(params.mu1_max)
    assert scaling_gain_mu1(1.2, params) == pytest.approx(6.0 / 4.8)  # eq. (9) below zeta T


def test_unclipped_law_is_refused_at_and_after_t():
    params = PrescribedTimeParams(terminal_time_s=2.0, schedule=GainSchedule.UNCLIPPED)
    assert scaling_gain_mu1(1.5, params) == pytest.approx(4.0)
    for t in (2.0, 3.0):
        with pytest.raises(PrescribedTimeExpired, match="undefined at t"):
            scaling_gain_mu1(t, params)


def test_time_before_the_task_is_refused():
    with pytest.raises(ValueError, match="task time"):
        scaling_gain_mu1(-0.001, PrescribedTimeParams())
    with pytest.raises(ValueError, match="task time"):
        scaling_gain_mu1(math.nan, PrescribedTimeParams())


@pytest.mark.parametrize("field, value", [
    ("terminal_time_s", 0.0), ("terminal_time_s", -6.0), ("k_plus_theta", 0.0),
    ("eta", -0.005), ("alpha", 0.0), ("zeta", 0.0), ("zeta", 1.0), ("zeta", 1.5),
    ("terminal_time_s", math.inf), ("alpha", math.nan), ("eta", "0.005"), ("zeta", True),
])
def test_invalid_parameters_raise(field, value):
    with pytest.raises(ValueError, match=field):
        PrescribedTimeParams(**{field: value})


def test_scaled_state_matches_eqs_11_to_14(model):
    params = PrescribedTimeParams()
    law = PrescribedTimeLaw(params, model)
    t, error, error_rate = 1.0, np.full(7, 0.01), np.full(7, -0.02)
    q = HOME + error
    out = law.compute(t, q, error_rate, HOME, np.zeros(7), np.zeros(7))
    mu1 = 6.0 / 5.0
    np.testing.assert_allclose(out.w, mu1**2 * error)
    np.testing.assert_allclose(out.z, mu1**2 * ((2.0 + 2.0 * mu1 / 6.0) * error + error_rate))
    speed = np.linalg.norm(error_rate)
    assert out.psi == pytest.approx(speed**2 + speed + 1.0)
    gain = 5.0 + 0.005 * out.psi**2
    expected = (model.mass_matrix(q) @ (-gain * out.z) + model.gravity(q)
                + model.friction(error_rate))
    np.testing.assert_allclose(out.torque, expected, atol=1e-9)


def _random_state(seed: int):
    rng = np.random.default_rng(seed)
    q = HOME + rng.uniform(-0.3, 0.3, 7)
    return (q, rng.uniform(-1, 1, 7), q + rng.uniform(-0.2, 0.2, 7), rng.uniform(-1, 1, 7),
            rng.uniform(-2, 2, 7))


def test_the_held_baseline_is_the_clipped_law_past_zeta_t_from_t_0(model):
    clipped = PrescribedTimeLaw(PrescribedTimeParams(), model)
    held = PrescribedTimeLaw(PrescribedTimeParams(schedule=GainSchedule.HELD), model)
    state = _random_state(1)
    assert held.compute(0.0, *state).mu1 == pytest.approx(1.0 / (1.0 - 0.4))
    np.testing.assert_array_equal(held.compute(0.1, *state).torque,
                                  clipped.compute(3.0, *state).torque)  # 3.0 > zeta T = 2.4
    assert not np.allclose(held.compute(0.1, *state).torque, clipped.compute(0.1, *state).torque)


def test_computed_torque_adds_coriolis_and_drops_the_nonlinear_damping(model):
    ct = PrescribedTimeLaw(PrescribedTimeParams(schedule=GainSchedule.COMPUTED_TORQUE), model)
    held_no_damping = PrescribedTimeLaw(PrescribedTimeParams(schedule=GainSchedule.HELD,
                                                             eta=1e-12), model)
    q, dq, q_r, dq_r, ddq_r = _random_state(2)
    data = model.new_data()
    coriolis = (pin.nonLinearEffects(model.pin_model, data, q, dq)
                - pin.computeGeneralizedGravity(model.pin_model, data, q))
    np.testing.assert_allclose(ct.compute(1.0, q, dq, q_r, dq_r, ddq_r).torque,
                               held_no_damping.compute(1.0, q, dq, q_r, dq_r, ddq_r).torque
                               + coriolis, atol=1e-6)


@pytest.mark.parametrize("schedule", list(GainSchedule))
def test_the_batched_law_equals_the_single_one_for_every_schedule(model, schedule):
    from ptc_controller.law import GainColumns, evaluate_batch

    params = PrescribedTimeParams(schedule=schedule)
    law = PrescribedTimeLaw(params, model)
    states = [_random_state(seed) for seed in range(3)]
    t_s = 1.0
    single = np.array([law.compute(t_s, *state).torque for state in states])
    mu1 = np.full((3, 1), scaling_gain_mu1(t_s, params))
    columns = [np.array([state[i] for state in states]) for i in range(5)]
    batched = evaluate_batch(GainColumns.of([params] * 3), mu1, model,
                             pin.ModelPool(model.pin_model, 1), 1, *columns)
    np.testing.assert_allclose(batched.torque, single, rtol=0, atol=1e-9)
