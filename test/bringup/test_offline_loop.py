"""The paper's scenario through the offline loop: convergence, torque, chatter, bias."""

from __future__ import annotations

import numpy as np
import pytest

from ptc_baxter_sim.plant import Disturbance
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_controller.law import PrescribedTimeParams
from ptc_msgs_util.metrics import summarize

PAPER = PrescribedTimeParams()


@pytest.fixture(scope="module")
def paper_runs(model):
    """The paper's two cases: D = 0.1 sin 5t and D = 0.1 sin 5t + 0.05 (Figs. 5 and 7)."""
    return {bias: run_offline(Scenario(disturbance=Disturbance(bias_nm=bias)), estimate=model)
            for bias in (0.0, 0.05)}


@pytest.mark.parametrize("bias", [0.0, 0.05])
def test_paper_scenario_converges_without_saturating_or_chattering(paper_runs, bias):
    run = paper_runs[bias].run
    summary = summarize(run, PAPER.terminal_time_s, PAPER.clip_time_s).to_dict()
    error_norm = np.linalg.norm(np.degrees(run.error), axis=1)
    assert error_norm[0] == pytest.approx(20.0 * np.sqrt(7), rel=1e-9)  # 20 deg on every joint
    # By zeta T = 2.4 s the gain is clipped and the 53-degree error norm is down by > 90 %.
    at_clip = np.searchsorted(run.time_s, PAPER.clip_time_s)
    assert error_norm[at_clip] < 0.1 * error_norm[0]
    # After T it stays small on every joint (the wrists carry the disturbance; see
    # docs/law.md, "Results on the paper's scenario", cause 2).
    assert max(summary["max_abs_error_deg"]["after_T"]) < 0.3 * 20.0
    assert max(summary["max_abs_error_deg"]["after_T"][:4]) < 1.0  # shoulder and elbow
    # Torque: inside the limits all along, and smooth (no chattering): < 0.1 Nm per tick.
    assert max(summary["saturated_fraction"]) == 0.0
    assert np.all(np.array(summary["peak_abs_torque_nm"]) < 0.9 * run.torque_limit_nm)
    assert max(summary["max_torque_step_nm"]) < 0.1


def test_bias_shifts_the_error_by_the_clipped_pd_static_deflection(paper_runs, model):
    """A constant disturbance deflects the error as the clipped PD predicts.

    After zeta T the law is a PD with Kp = K mu1^2 (alpha + 2 mu1 / T), so a constant
    disturbance b deflects the error by -M(q)^-1 b / Kp (quasi-static).
    """
    mu1 = PAPER.mu1_max
    stiffness = PAPER.k_plus_theta * mu1**2 * (PAPER.alpha + 2 * mu1 / PAPER.terminal_time_s)
    with_bias, without = paper_runs[0.05].run, paper_runs[0.0].run
    after = with_bias.time_s >= PAPER.terminal_time_s
    measured = (with_bias.error - without.error)[after].mean(axis=0)
    predicted = np.mean([-np.linalg.solve(model.mass_matrix(q), np.full(7, 0.05)) / stiffness
                         for q in with_bias.position[after][::50]], axis=0)
    np.testing.assert_allclose(measured, predicted, rtol=0.2, atol=2e-4)


def test_delay_of_one_tick_changes_little(model):
    short = dict(duration_s=4.0)
    delayed = run_offline(Scenario(**short), estimate=model).run
    immediate = run_offline(Scenario(delay_ticks=0, **short), estimate=model).run
    after = delayed.time_s >= PAPER.clip_time_s
    difference = np.degrees(np.abs(delayed.error - immediate.error)[after]).max()
    assert difference < 0.05


def test_model_mismatch_leaves_a_residual_proportional_to_it(model):
    """Assumption 1: the law does not cancel a model error, it bounds its effect (ISS).

    Heavier links leave a gravity error G - G_hat that the clipped PD deflects against, so
    the extra residual grows linearly with the mismatch and nothing saturates.
    """
    from ptc_msgs_util.arm_model import ModelMismatch

    def extra_error(mass_scale):
        run = run_offline(Scenario(mismatch=ModelMismatch(mass_scale=mass_scale),
                                   duration_s=8.0), estimate=model).run
        assert np.all(np.abs(run.command_torque) < run.torque_limit_nm)
        return run

    exact = run_offline(Scenario(duration_s=8.0), estimate=model).run
    after = exact.time_s >= PAPER.terminal_time_s
    extra = {scale: np.abs(extra_error(scale).error - exact.error)[after].mean(axis=0)
             for scale in (1.05, 1.10)}
    loaded = extra[1.10] > np.radians(0.5)  # the joints gravity loads: s1, e1, w1
    assert loaded.sum() >= 2
    np.testing.assert_allclose(extra[1.10][loaded] / extra[1.05][loaded], 2.0, rtol=0.2)


@pytest.mark.parametrize("kwargs, message", [
    ({"dt_s": 0.0}, "dt_s"), ({"delay_ticks": -1}, "delay_ticks"),
    ({"duration_s": -1.0}, "duration_s"), ({"initial_offset_deg": float("nan")}, "offset"),
])
def test_invalid_scenarios_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Scenario(**kwargs)
