"""The reviewer's checks of ``ptc paper``: Table 1 vs the URDF, mu1's 2.78, joint 7's torque."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ptc_baxter_sim.plant import Disturbance
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_bringup.paper.checks import (
    PAPER_TABLE_1,
    dh_check,
    mu1_peak,
    torque_spectrum_at,
)
from ptc_bringup.paper.dh import urdf_dh_frames
from ptc_msgs_util.run_data import RunData

#: Past zeta T = 2.4 s by almost four periods of 5 rad/s, so the clipped gain is reached.
DURATION_S = 7.0


@pytest.fixture(scope="module")
def paper_runs(model):
    """The paper's scenario (D = 0.1 sin 5t, T = 6, zeta = 0.4, 20 deg off) and D = 0."""
    return {amplitude: run_offline(Scenario(disturbance=Disturbance(amplitude_nm=amplitude),
                                            duration_s=DURATION_S), estimate=model).run
            for amplitude in (0.1, 0.0)}


def synthetic_run(time_s, torque7=None, mu1=None, params=None) -> RunData:
    """A 7-joint run whose only content is the given joint-7 torque and mu1."""
    time_s = np.asarray(time_s, dtype=float)
    n = time_s.size
    zeros = np.zeros((n, 7))
    torque = zeros.copy()
    if torque7 is not None:
        torque[:, 6] = torque7
    return RunData("synthetic", tuple(f"j{i}" for i in range(1, 8)), time_s, zeros, zeros,
                   zeros, zeros, zeros, torque, torque, {} if mu1 is None else {"mu1": mu1},
                   np.full(7, 15.0), params if params is not None else {})


# --- mu1 and the paper's 2.78 ----------------------------------------------------------------
def test_mu1_peaks_at_the_clipped_bound_whose_square_is_the_papers_2_78(paper_runs):
    peak = mu1_peak(paper_runs[0.1])
    assert peak.measured and peak.law_recorded
    assert peak.peak_mu1 == pytest.approx(1.0 / (1.0 - 0.4), rel=1e-12)  # (45)
    assert peak.peak_mu1 == pytest.approx(peak.analytic_mu1, rel=1e-12)
    assert peak.peak_mu == pytest.approx(2.7778, abs=1e-4)
    assert peak.peak_time_s == pytest.approx(2.4, abs=1.5e-3)  # from zeta T on
    assert peak.rounds_to_paper and peak.paper_value == 2.78
    assert "1.6667" in peak.description and "2.7778" in peak.description


def test_a_run_shorter_than_zeta_t_peaks_below_the_bound(model):
    run = run_offline(Scenario(duration_s=1.5), estimate=model).run
    peak = mu1_peak(run)
    assert peak.analytic_mu1 == pytest.approx(6.0 / (6.0 - 1.5), rel=1e-12)  # (46) at 1.5 s
    assert peak.peak_mu1 == pytest.approx(peak.analytic_mu1, rel=1e-12)
    assert peak.peak_mu1 < peak.mu1_bar and not peak.rounds_to_paper
    assert "does not round" in peak.description


def test_mu1_against_a_doctored_paper_value_does_not_round(paper_runs):
    assert not mu1_peak(paper_runs[0.1], paper_value=2.5).rounds_to_paper


# --- joint 7's torque at the disturbance's frequency ------------------------------------------
def test_joint_7_torque_oscillates_at_5_rad_s_with_the_disturbance_only(paper_runs, model):
    on = torque_spectrum_at(paper_runs[0.1], 7, 5.0, model=model)
    off = torque_spectrum_at(paper_runs[0.0], 7, 5.0, model=model)
    assert on.measured and off.measured
    assert on.window_start_s == pytest.approx(2.4, abs=1e-3)  # after zeta T by default
    assert on.amplitude_nm > 8.0 * off.amplitude_nm
    assert off.amplitude_nm < 0.01
    assert all(a < 0.5 * on.amplitude_nm for a in on.neighbour_amplitudes_nm)
    # The clipped PD alone would pass 1.11 D; the law's friction compensation follows the
    # wrist's oscillation and takes part of it back: the linearised loop predicts ~0.063 Nm.
    assert on.pd_amplitude_nm == pytest.approx(0.111, abs=1e-3)
    assert on.amplitude_nm == pytest.approx(on.expected_amplitude_nm, rel=0.15)
    assert on.expected_amplitude_nm < 0.75 * on.pd_amplitude_nm
    assert off.pd_amplitude_nm == 0.0
    assert f"{on.amplitude_nm:.4f}" in on.description


def test_subtracting_the_undisturbed_run_leaves_the_linearised_loops_amplitude(paper_runs,
                                                                                model):
    part = torque_spectrum_at(paper_runs[0.1], 7, model=model, baseline=paper_runs[0.0])
    assert part.series == "command - baseline"
    assert part.amplitude_nm == pytest.approx(part.expected_amplitude_nm, rel=0.05)
    assert part.sinusoid_share == pytest.approx(1.0, abs=0.05)
    assert max(part.neighbour_amplitudes_nm) < 0.1 * part.amplitude_nm


def test_a_known_sinusoid_on_a_trend_is_measured(model):
    t = np.arange(0.0, 8.0, 1e-3)
    torque = 0.1 * np.sin(5.0 * t + 0.3) + 0.5 + 0.2 * t - 0.01 * t**2
    spectrum = torque_spectrum_at(synthetic_run(t, torque), 7, 5.0, start_s=1.0, model=model)
    assert spectrum.amplitude_nm == pytest.approx(0.1, rel=1e-3)
    assert max(spectrum.neighbour_amplitudes_nm) < 1e-3
    assert math.isnan(spectrum.expected_amplitude_nm)  # the run records no disturbance


# --- Table 1 against the URDF -------------------------------------------------------------
def test_table_1_against_the_urdf(model):
    check = dh_check(model)
    assert check.measured and len(check.rows) == 7
    assert [row.joint_name for row in check.rows] == list(model.joint_names)
    for row in check.rows:
        assert abs(row.a_diff_mm) < 1e-6 and abs(row.alpha_diff_deg) < 1e-6
        assert abs(row.theta_offset_diff_deg) < 1e-6
    d = [row.d_diff_mm for row in check.rows]
    assert d[2] == pytest.approx(0.07, abs=1e-6)  # URDF 102 + 262.42 mm vs 364.35
    assert d[6] == pytest.approx(387.225 - 394.5, abs=1e-6)  # to right_gripper
    assert max(abs(x) for x in d[:6]) < 0.1
    assert check.max_length_diff_at == "d7"
    assert check.rows[5].fk_position_error_mm < 0.1  # the wrist, before the tool offset
    hand = dh_check(model, tool_frame="right_hand_link")
    assert hand.rows[6].urdf_d_mm == pytest.approx(229.525, abs=1e-6)


def test_the_urdfs_own_table_reproduces_its_kinematics(model):
    own, _ = urdf_dh_frames(model)
    check = dh_check(model, table=own)
    assert check.max_length_diff_mm < 1e-9 and check.max_angle_diff_deg < 1e-9
    assert check.max_fk_position_error_mm < 1e-9
    assert max(row.fk_rotation_error_deg for row in check.rows) < 1e-9


def test_a_doctored_table_value_shows_as_that_difference(model):
    base = dh_check(model)
    doctored = list(PAPER_TABLE_1)
    doctored[2] = dataclasses.replace(doctored[2], d_m=doctored[2].d_m + 0.010)
    check = dh_check(model, table=tuple(doctored))
    assert check.rows[2].d_diff_mm - base.rows[2].d_diff_mm == pytest.approx(-10.0, abs=1e-9)
    assert check.max_length_diff_mm == pytest.approx(9.93, abs=1e-6)
    assert check.max_length_diff_at == "d3"
    assert check.rows[2].fk_position_error_mm > 9.9  # frame 3 moves with d3
    flipped = list(PAPER_TABLE_1)
    flipped[3] = dataclasses.replace(flipped[3], alpha_rad=-flipped[3].alpha_rad)
    twisted = dh_check(model, table=tuple(flipped))
    assert abs(twisted.rows[3].alpha_diff_deg) == pytest.approx(180.0)
    assert twisted.rows[4].fk_position_error_mm > 100.0


# --- nothing measured is never a pass --------------------------------------------------------
def test_nan_or_empty_inputs_are_not_measured(model):
    t = np.arange(0.0, 8.0, 1e-3)
    no_mu1 = mu1_peak(synthetic_run(t, mu1=np.full(t.size, np.nan)))
    assert not no_mu1.measured and not no_mu1.rounds_to_paper
    assert no_mu1.description.startswith("not measured") and math.isnan(no_mu1.peak_mu1)
    assert not no_mu1.law_recorded and "paper's T, zeta" in no_mu1.description
    empty = synthetic_run(np.zeros(0))
    assert not mu1_peak(empty).measured
    for run in (empty, synthetic_run(t, np.full(t.size, np.nan)),
                synthetic_run(t, np.sin(5.0 * t))):
        spectrum = torque_spectrum_at(run, 7, start_s=7.0 if run.num_samples else None)
        assert not spectrum.measured and spectrum.description.startswith("not measured")
        assert math.isnan(spectrum.amplitude_nm)
    short = dh_check(model, table=PAPER_TABLE_1[:6])
    assert not short.measured and short.description.startswith("not measured")
    with pytest.raises(ValueError, match="1..7"):
        torque_spectrum_at(synthetic_run(t, np.sin(5.0 * t)), 0)


def test_the_monte_carlos_random_tasks_are_admissible_variants_of_the_built_in(tmp_path):
    import argparse

    from ptc_bringup.paper import runs
    from ptc_msgs_util.arm_model import ArmModel
    from ptc_trajectory.pick_and_place import check_admissible, pick_and_place_task
    from ptc_trajectory.waypoints import load_task

    paths = runs.random_tasks(tmp_path, 2, seed=3)
    built_in = pick_and_place_task()
    model = ArmModel()
    for path in paths:
        task = load_task(path)
        assert not check_admissible(task.reference, model).problems(0.8)
        assert [e.time_s for e in task.gripper_events] == \
            [e.time_s for e in built_in.gripper_events]
        moved = np.abs(task.reference.sample(3.0).position
                       - built_in.reference.sample(3.0).position)
        assert 0 < moved.max() <= runs.TASK_SPREAD_RAD + 1e-9
    assert paths[0].read_text() != paths[1].read_text()
    args = runs.scenario_parser().parse_args([])
    spec = runs.monte_carlo_spec(argparse.Namespace(**vars(args)), 4, 8.0, paths)
    assert spec["random"]["waypoints"] == {"choice": ["pick-and-place", *map(str, paths)]}
    assert {"offset_deg", "offset_direction", "disturbance_phase_rad", "terminal_time_s"} <= \
        set(spec["random"])
