"""The pick-and-place picks something (issue 11): payload dynamics, gripper, task events.

Pure tests: the point mass's generalized gravity and inertia against the model's Jacobian;
the plant carries it while the robot's own model does not; the gripper's command checks
and its object; waypoint files with gripper events; the controller's events and its
estimate; and offline runs: the error while carrying grows with the mass, vanishes with the
payload known, and the prescribed-time law beside the fixed-gain baseline.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from ptc_baxter_sim.plant import NO_DISTURBANCE, ArmPlant
from ptc_baxter_sim.simulated_gripper import SimulatedGripper
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_controller.law import GainSchedule, PrescribedTimeLaw, PrescribedTimeParams
from ptc_controller.tracking import Command, TrackingController
from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import END_EFFECTOR_FRAME, ArmModel
from ptc_msgs_util.gripper import (
    ELECTRIC_GRIPPER_ID,
    GRIP,
    RELEASE,
    GripperCommand,
    GripperCommandError,
    GripperEvent,
    carry_intervals,
    check_event_order,
    command_json,
    parse_command,
    parse_command_json,
    state_from_json,
)
from ptc_msgs_util.metrics import summarize
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.errors import WaypointFileError
from ptc_trajectory.pick_and_place import pick_and_place_task
from ptc_trajectory.waypoints import (
    AT_REST_ACCELERATION_RAD_S2,
    AT_REST_SPEED_RAD_S,
    moving_event_warnings,
    parse_task,
)

MASS_KG = 1.0
G = 9.81


@pytest.fixture(scope="module")
def model() -> ArmModel:
    return ArmModel()


@pytest.fixture(scope="module")
def loaded(model) -> ArmModel:
    return model.with_payload(MASS_KG)


def _translation_jacobian(model: ArmModel, q: np.ndarray) -> np.ndarray:
    data = model.new_data()
    frame = model.pin_model.getFrameId(END_EFFECTOR_FRAME)
    jacobian = pin.computeFrameJacobian(model.pin_model, data, q, frame,
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return jacobian[:3]


# --- the payload's dynamics -------------------------------------------------------------
def test_payload_gravity_is_the_jacobian_transpose_of_its_weight(model, loaded):
    rng = np.random.default_rng(3)
    gravity_acceleration = float(-model.pin_model.gravity.linear[2])
    assert gravity_acceleration == pytest.approx(G, rel=1e-3)
    for _ in range(20):
        q = rng.uniform(model.position_lower, model.position_upper)
        weight = np.array([0.0, 0.0, -MASS_KG * gravity_acceleration])  # N, at the frame
        # G(q) is on the left of eq. (1): the weight's generalized force with the sign flipped
        expected = -_translation_jacobian(model, q).T @ weight
        np.testing.assert_allclose(loaded.gravity(q) - model.gravity(q), expected, rtol=0,
                                   atol=1e-9)


def test_payload_inertia_is_a_point_mass(model, loaded):
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = rng.uniform(model.position_lower, model.position_upper)
        jacobian = _translation_jacobian(model, q)
        np.testing.assert_allclose(loaded.mass_matrix(q) - model.mass_matrix(q),
                                   MASS_KG * jacobian.T @ jacobian, rtol=0, atol=1e-9)


def test_payload_mass_must_be_non_negative(model):
    with pytest.raises(ValueError, match="payload_mass_kg"):
        model.with_payload(-0.1)


def test_plant_carries_the_payload_and_the_robot_model_does_not(model, loaded):
    q = np.array(baxter.HOME_POSE_RAD)
    plant = ArmPlant(model, 1e-3, NO_DISTURBANCE, q, np.zeros(7))
    holding = model.gravity(q)
    plant.step(holding)
    np.testing.assert_allclose(plant.dq, 0.0, atol=1e-9)  # G(q) holds the empty arm
    plant.reset(q, np.zeros(7))
    plant.set_payload(MASS_KG)
    plant.step(holding)
    # with the mass, G(q) of the empty arm no longer holds it: it falls as an arm built
    # with the mass does, step for step
    reference = ArmPlant(loaded, 1e-3, NO_DISTURBANCE, q, np.zeros(7))
    reference.step(holding)
    np.testing.assert_allclose(plant.dq, reference.dq, rtol=0, atol=1e-12)
    assert np.abs(plant.dq).max() > 1e-3
    assert plant.model is model and plant.model.payload_mass_kg == 0.0  # the robot's own
    plant.set_payload(0.0)
    plant.reset(q, np.zeros(7))
    plant.step(holding)
    np.testing.assert_allclose(plant.dq, 0.0, atol=1e-9)


# --- the gripper ----------------------------------------------------------------------------
@pytest.mark.parametrize(("gripper_id", "command", "args", "match"), [
    (65537, "grip", "", "not the electric gripper"),
    (ELECTRIC_GRIPPER_ID, "squeeze", "", "unknown command"),
    (ELECTRIC_GRIPPER_ID, "go", "{position: 5}", "not JSON"),
    (ELECTRIC_GRIPPER_ID, "go", "[1, 2]", "JSON object"),
    (ELECTRIC_GRIPPER_ID, "go", '{"position": 150}', "0-100"),
    (ELECTRIC_GRIPPER_ID, "go", '{"position": NaN}', "NaN"),
    (ELECTRIC_GRIPPER_ID, "go", "{}", "0-100"),
])
def test_bad_gripper_commands_are_refused_with_the_reason(gripper_id, command, args, match):
    with pytest.raises(GripperCommandError, match=match):
        parse_command(gripper_id, command, args)


def test_gripper_commands_and_states_round_trip_as_json():
    command = parse_command_json(command_json("go", '{"position": 25.0}', "me", 7))
    assert command == GripperCommand("go", 25.0, "me", 7)
    for text in ("not json", "[]", '{"id": "65538", "command": "grip"}',
                 '{"id": 65538, "command": 5}'):
        with pytest.raises(GripperCommandError):
            parse_command_json(text)
    state = SimulatedGripper(1.0).state(123, True)
    assert state_from_json(state.to_json()) == state


def test_the_gripper_holds_the_object_from_grip_to_release():
    gripper = SimulatedGripper(0.8)
    pick, place = np.array([0.6, -0.5, 0.0]), np.array([0.6, -0.15, 0.0])
    grip = GripperCommand(GRIP, None, "", 1)
    release = GripperCommand(RELEASE, None, "", 2)
    assert gripper.apply(grip, pick) and gripper.holding and gripper.carried_mass_kg == 0.8
    assert gripper.state(0).gripping
    assert gripper.apply(release, place) and not gripper.holding
    np.testing.assert_array_equal(gripper.object_position, place)  # left where released
    assert not gripper.apply(grip, pick)  # nothing there any more: a miss
    assert gripper.missed and gripper.state(0).position == 0.0
    assert gripper.apply(grip, place + [0.0, 0.0, 0.03])  # within reach of where it lies


def test_an_uncalibrated_gripper_moves_only_after_calibration():
    gripper = SimulatedGripper(0.5, calibrated=False)
    assert not gripper.apply(GripperCommand(GRIP, None, "", 1), np.zeros(3))
    assert gripper.missed and not gripper.holding
    gripper.apply(GripperCommand("calibrate", None, "", 2), np.zeros(3))
    assert gripper.apply(GripperCommand(GRIP, None, "", 3), np.zeros(3))


def test_nothing_to_pick_closes_on_air():
    gripper = SimulatedGripper(0.0)
    assert not gripper.apply(GripperCommand(GRIP, None, "", 1), np.zeros(3))
    assert gripper.carried_mass_kg == 0.0 and gripper.position == 0.0


# --- task events ---------------------------------------------------------------------------
HEAD = ("joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]\n"
        "waypoints:\n")
A = "[0.0, -0.55, 0.0, 1.2, 0.0, 0.9, 0.0]"
B = "[0.3, -0.45, 0.1, 1.1, 0.0, 0.9, 0.1]"


def test_waypoint_events_are_read_with_their_times():
    task = parse_task(HEAD + f"  - {{t: 0.0, q: {A}}}\n  - {{t: 2.0, q: {B}, gripper: grip}}\n"
                      f"  - {{t: 3.0, q: {B}}}\n  - {{t: 5.0, q: {A}}}\n"
                      f"  - {{t: 6.0, q: {A}, gripper: release}}\n", "task.yaml")
    assert task.gripper_events == (GripperEvent(2.0, GRIP), GripperEvent(6.0, RELEASE))
    assert task.warnings == ()  # both at an end of a dwell


@pytest.mark.parametrize(("rows", "match"), [
    ([f"{{t: 0.0, q: {A}, gripper: release}}", f"{{t: 1.0, q: {B}}}"],
     r"task.yaml:3: release at t = 0.0 without an earlier grip"),
    ([f"{{t: 0.0, q: {A}, gripper: grip}}", f"{{t: 1.0, q: {B}, gripper: grip}}"],
     r"task.yaml:4: grip at t = 1.0 while already gripping"),
    ([f"{{t: 0.0, q: {A}, gripper: squeeze}}", f"{{t: 1.0, q: {B}}}"],
     r"task.yaml:3: 'gripper' must be one of"),
])
def test_bad_event_sequences_name_the_line(rows, match):
    with pytest.raises(WaypointFileError, match=match):
        parse_task(HEAD + "".join(f"  - {row}\n" for row in rows), "task.yaml")


def test_a_grip_where_two_rest_to_rest_segments_meet_is_not_warned_of():
    """Between two different waypoints, but the reference rests there: dq_r = ddq_r = 0."""
    task = parse_task(HEAD + f"  - {{t: 0.0, q: {A}}}\n  - {{t: 2.0, q: {B}, gripper: grip}}\n"
                      f"  - {{t: 4.0, q: {A}, gripper: release}}\n", "task.yaml")
    assert task.warnings == ()
    sample = task.reference.sample(2.0)
    assert np.abs(sample.velocity).max() == 0.0 and np.abs(sample.acceleration).max() == 0.0


def test_an_event_while_the_reference_moves_gets_a_warning():
    reference = parse_task(HEAD + f"  - {{t: 0.0, q: {A}}}\n  - {{t: 2.0, q: {B}}}\n",
                           "task.yaml").reference
    mid_motion = moving_event_warnings(reference, [GripperEvent(1.0, GRIP)], ["task.yaml:4"])
    assert len(mid_motion) == 1 and mid_motion[0].startswith(
        "task.yaml:4: grip at t = 1.0 s while the arm is moving: the reference's right_s0 has "
        "dq_r = 0.281 rad/s")
    assert moving_event_warnings(reference, [GripperEvent(2.0, GRIP)]) == []  # at rest
    # Just inside and just outside the stated tolerances, at a knot that carries them.
    times, positions = np.array([0.0, 1.0, 2.0]), np.zeros((3, 7))
    for velocity, acceleration, warned in (
            (0.9 * AT_REST_SPEED_RAD_S, 0.9 * AT_REST_ACCELERATION_RAD_S2, False),
            (1.1 * AT_REST_SPEED_RAD_S, 0.0, True),
            (0.0, 1.1 * AT_REST_ACCELERATION_RAD_S2, True)):  # about to move: not at rest
        knots = np.zeros((3, 7))
        velocities, accelerations = knots.copy(), knots.copy()
        velocities[1, 3], accelerations[1, 3] = velocity, acceleration
        turning = PiecewiseQuintic(baxter.RIGHT_ARM_JOINTS, times, positions, velocities,
                                   accelerations)
        found = moving_event_warnings(turning, [GripperEvent(1.0, RELEASE)])
        assert len(found) == int(warned), (velocity, acceleration)
        if warned:
            assert "reference's right_e1" in found[0]


def test_the_built_in_task_grips_at_the_pick_and_releases_at_the_place():
    task = pick_and_place_task()
    assert [e.action for e in task.gripper_events] == [GRIP, RELEASE]
    reference = task.reference
    for event in task.gripper_events:  # the arm is at rest there: the start of a dwell
        sample = reference.sample(event.time_s)
        np.testing.assert_allclose(sample.velocity, 0.0, atol=1e-12)
        later = reference.sample(event.time_s + 0.5)
        np.testing.assert_allclose(later.position, sample.position, atol=1e-12)
    check_event_order(list(task.gripper_events))
    assert carry_intervals(list(task.gripper_events)) == [(4.5, 11.5)]


# --- the controller's events and estimate ---------------------------------------------------
def test_controller_sends_events_once_with_the_first_answer_reaching_them(model, loaded):
    task = pick_and_place_task()
    controller = TrackingController(PrescribedTimeLaw(PrescribedTimeParams(), model))
    controller.set_reference(task.reference)
    controller.set_gripper_events(task.gripper_events)
    controller.know_payload(loaded)
    q, dq = task.reference.sample(0.0).position, np.zeros(7)
    sent = {}
    for k in range(0, 12_001, 10):  # 100 Hz states
        answer = controller.answer(k * 1_000_000, k * 1_000_000, q, dq)
        assert isinstance(answer, Command)
        for event in answer.gripper:
            sent[event.action] = answer.task_time_s
        expected = loaded if 4.5 <= answer.task_time_s < 11.5 else model
        assert controller.law.estimate is expected, answer.task_time_s
    assert sent == {GRIP: 4.5, RELEASE: 11.5}
    with pytest.raises(ValueError, match="without an earlier grip"):
        controller.set_gripper_events([GripperEvent(1.0, RELEASE)])


def test_an_unknown_payload_never_changes_the_estimate(model):
    controller = TrackingController(PrescribedTimeLaw(PrescribedTimeParams(), model))
    task = pick_and_place_task()
    controller.set_reference(task.reference)
    controller.set_gripper_events(task.gripper_events)
    q = task.reference.sample(0.0).position
    for k in range(0, 6_000, 500):
        controller.answer(k * 1_000_000, k * 1_000_000, q, np.zeros(7))
    assert controller.holding and controller.law.estimate is model


# --- offline runs with a payload -------------------------------------------------------------
def _carry(mass: float, known: bool = False,
           schedule: GainSchedule = GainSchedule.CLIPPED) -> tuple[np.ndarray, np.ndarray]:
    """Per joint max |e| (deg) over the built-in carry interval [4.5, 11.5) s, and peak tau."""
    task = pick_and_place_task()
    scenario = Scenario(law=PrescribedTimeParams(schedule=schedule), duration_s=12.0,
                        gripper_events=task.gripper_events, payload_mass_kg=mass,
                        payload_known=known)
    run = run_offline(scenario, task.reference).run
    window = (run.time_s >= 4.5) & (run.time_s < 11.5)
    if mass:
        np.testing.assert_array_equal(run.carrying[window][1:], True)  # held from the grip on
    return (np.degrees(np.abs(run.error[window])).max(axis=0),
            np.abs(run.command_torque[window]).max(axis=0))


@pytest.fixture(scope="module")
def carried():
    return {"none": _carry(0.0), "0.5": _carry(0.5), "1.0": _carry(1.0),
            "1.0 known": _carry(1.0, known=True),
            "fixed none": _carry(0.0, schedule=GainSchedule.FIXED),
            "fixed 1.0": _carry(1.0, schedule=GainSchedule.FIXED)}


def test_error_while_carrying_grows_with_the_mass(carried):
    none, half, full = carried["none"][0], carried["0.5"][0], carried["1.0"][0]
    loaded_joints = [1, 3, 5]  # s1, e1, w1 carry the weight
    assert np.all(half[loaded_joints] > none[loaded_joints] + 0.5)
    assert np.all(full[loaded_joints] > half[loaded_joints] + 0.5)


def test_a_known_payload_leaves_the_no_payload_residual(carried):
    none, known, unknown = carried["none"][0], carried["1.0 known"][0], carried["1.0"][0]
    # What the payload adds on the joints that carry it is gone (< 10 % of it is left) ...
    loaded_joints = [1, 3, 5]
    assert np.all(np.abs(known - none)[loaded_joints]
                  < 0.1 * (unknown - none)[loaded_joints])
    # ... and no joint is worse than without a payload by more than the light wrist's
    # disturbance response changes with its inertia (0.2 deg on w0 here)
    assert np.all(known <= none + 0.3), (known, none)
    # and it is the model that carries it: more shoulder torque than without the mass
    assert carried["1.0 known"][1][1] > carried["none"][1][1] + 2.0


def test_the_prescribed_time_law_beside_the_fixed_gain_baseline_under_the_payload(carried):
    prescribed, fixed = carried["1.0"][0], carried["fixed 1.0"][0]
    assert np.all(prescribed < fixed)  # the clipped gain (mu1 = 1/(1 - zeta)) holds it better
    # the payload adds to the baseline's error too: it is the model error, not the schedule
    assert np.all(carried["fixed 1.0"][0][[1, 3, 5]] > carried["fixed none"][0][[1, 3, 5]])


def test_simulate_reports_the_carry(tmp_path):
    from ptc_bringup.cli import main

    assert main(["simulate", "--payload-kg", "0.5", "--duration", "12", "--json",
                 str(tmp_path / "s.json")]) == 0
    carrying = json.loads((tmp_path / "s.json").read_text())["carrying"]
    assert carrying["intervals_s"] == [[4.501, 11.5]]
    assert len(carrying["max_abs_error_deg"]) == 7 and len(carrying["peak_abs_torque_nm"]) == 7


def test_summary_has_no_carry_without_a_gripper_record():
    run = run_offline(Scenario(duration_s=0.5)).run
    assert run.carrying is None
    summary = summarize(run, 6.0, 2.4)
    assert summary.carry_intervals_s == [] and summary.max_abs_error_carrying_deg is None
