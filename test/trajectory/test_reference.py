"""The pick-and-place reference and waypoint files: limits, C2 continuity, loader errors."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.errors import WaypointFileError
from ptc_trajectory.pick_and_place import (
    PICK_AND_PLACE_WAYPOINTS,
    check_admissible,
    pick_and_place_reference,
)
from ptc_trajectory.waypoints import load_waypoints, parse_waypoints


def test_pick_and_place_stays_inside_every_limit_with_torque_margin(model):
    reference = pick_and_place_reference()
    report = check_admissible(reference, model, sample_period_s=1e-3)
    assert report.position_violations == ()
    assert np.all(report.peak_velocity_ratio < 1.0)
    assert np.all(report.peak_torque_ratio < 0.8)
    assert report.problems(torque_margin=0.8) == []
    # The paper's 20-degree initial error must stay inside the joint ranges too.
    start = reference.sample(0.0).position + np.radians(20.0)
    assert np.all(start <= model.position_upper)


def test_pick_and_place_visits_its_waypoints_and_rests_there():
    reference = pick_and_place_reference()
    for _, time, pose in PICK_AND_PLACE_WAYPOINTS:
        sample = reference.sample(time)
        np.testing.assert_allclose(sample.position, pose, atol=1e-12)
        np.testing.assert_allclose(sample.velocity, 0.0, atol=1e-12)
    assert reference.end_time_s == PICK_AND_PLACE_WAYPOINTS[-1][1]


def _general_spline(rng) -> PiecewiseQuintic:
    """Knots with non-zero velocities and accelerations (a general C2 spline)."""
    times = np.array([0.0, 0.7, 1.5, 2.0, 3.1])
    return PiecewiseQuintic(RIGHT_ARM_JOINTS, times, rng.normal(size=(5, 7)),
                            rng.normal(size=(5, 7)), rng.normal(size=(5, 7)))


@pytest.mark.parametrize("make", ["pick_and_place", "general"])
def test_derivatives_match_finite_differences_and_are_continuous(make, rng):
    reference = pick_and_place_reference() if make == "pick_and_place" else _general_spline(rng)
    step = 1e-5
    times = np.linspace(reference.start_time_s + 0.01, reference.end_time_s - 0.01, 397)
    q, dq, ddq = reference.sample_many(times)
    q_plus, dq_plus, _ = reference.sample_many(times + step)
    q_minus, dq_minus, _ = reference.sample_many(times - step)
    np.testing.assert_allclose((q_plus - q_minus) / (2 * step), dq, atol=1e-6)
    np.testing.assert_allclose((dq_plus - dq_minus) / (2 * step), ddq, atol=1e-4)
    # C2 at every interior knot: left and right limits of q, dq, ddq agree.
    for knot in reference.times_s[1:-1]:
        left = reference.sample_many(np.array([knot - 1e-9]))
        right = reference.sample_many(np.array([knot + 1e-9]))
        for a, b in zip(left, right, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-6)


def test_scalar_and_vector_sampling_agree(rng):
    reference = _general_spline(rng)
    times = np.array([-1.0, 0.0, 0.3, 0.7, 1.99, 3.1, 5.0])
    q, dq, ddq = reference.sample_many(times)
    for i, t in enumerate(times):
        sample = reference.sample(float(t))
        np.testing.assert_allclose(sample.position, q[i], atol=1e-12)
        np.testing.assert_allclose(sample.velocity, dq[i], atol=1e-12)
        np.testing.assert_allclose(sample.acceleration, ddq[i], atol=1e-12)
    np.testing.assert_array_equal(dq[0], 0.0)  # rests before the first knot
    np.testing.assert_array_equal(ddq[-1], 0.0)  # and after the last


GOOD = textwrap.dedent("""\
    joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]
    waypoints:
      - {t: 0.0, q: [0.0, -0.55, 0.0, 1.2, 0.0, 0.9, 0.0]}
      - {t: 3.0, q: [0.5, -0.35, 0.2, 1.0, -0.2, 1.0, 0.3]}
      - {t: 4.0, q: [0.5, -0.35, 0.2, 1.0, -0.2, 1.0, 0.3]}
    """)


def test_waypoint_file_is_loaded_as_rest_to_rest_quintics(tmp_path, model):
    path = tmp_path / "task.yaml"
    path.write_text(GOOD)
    reference = load_waypoints(path, model)
    np.testing.assert_allclose(reference.sample(3.0).position,
                               [0.5, -0.35, 0.2, 1.0, -0.2, 1.0, 0.3])
    # Minimum jerk: halfway through a segment the position is halfway.
    np.testing.assert_allclose(reference.sample(1.5).position[0], 0.25)
    np.testing.assert_allclose(reference.sample(3.5).velocity, 0.0)  # a dwell


def test_joint_columns_are_mapped_by_name():
    reordered = GOOD.replace("[right_s0, right_s1,", "[right_s1, right_s0,")
    original, swapped = parse_waypoints(GOOD), parse_waypoints(reordered)
    np.testing.assert_allclose(swapped.positions[:, 0], original.positions[:, 1])
    np.testing.assert_allclose(swapped.positions[:, 1], original.positions[:, 0])


@pytest.mark.parametrize("edit, line, message", [
    (("right_w2]", "right_w9]"), 1, "unknown joint 'right_w9'"),
    (("right_w2]", "right_s0]"), 1, "listed twice"),
    (("0.9, 0.0]}", "0.9]}"), 3, "'q' has 6 values for 7 joints"),
    (("t: 3.0", "t: 0.0"), 4, "times must increase"),
    (("t: 4.0", "t: 2.0"), 5, "times must increase"),
    (("[0.0, -0.55", "[2.5, -0.55"), 3, "right_s0 = 2.5 rad is outside its range"),
    (("t: 3.0", "t: 0.2"), 4, "needs .* rad/s on right_s0"),
    (("t: 3.0", "t: soon"), 4, "t must be a number, got 'soon'"),
    (("{t: 3.0, q:", "{time: 3.0, q:"), 4, "needs both 't' and 'q'"),
    (("joints:", "joint:"), 1, "'joints' must be a list"),
])
def test_bad_waypoint_files_name_the_line(edit, line, message, model):
    old, new = edit
    assert old in GOOD
    with pytest.raises(WaypointFileError, match=f"task.yaml:{line}: .*{message}"):
        parse_waypoints(GOOD.replace(old, new, 1), "task.yaml", model)


def test_unreadable_or_invalid_yaml_is_a_clear_error(tmp_path):
    with pytest.raises(WaypointFileError, match="cannot read"):
        load_waypoints(tmp_path / "missing.yaml")
    path = tmp_path / "broken.yaml"
    path.write_text("joints: [right_s0\nwaypoints: {")
    with pytest.raises(WaypointFileError, match="broken.yaml:.*not valid YAML"):
        load_waypoints(path)
