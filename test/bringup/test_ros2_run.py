"""The four nodes as a user starts them with ``ros2 run`` (issue 8), no ``ptc demo``.

The installed executables (``install/<pkg>/lib/<pkg>/<exe>``, found through
``AMENT_PREFIX_PATH`` as ``ros2 run`` finds them, with ``install/setup.bash`` sourced), with
the parameters of docs/ros-nodes.md's ``ros2 run`` lines ("On a full ROS 2 Jazzy install")
only and no ``chrt``/``taskset``: the loop nodes set their own SCHED_FIFO priority and core
(``realtime_priority``, ``cpu_affinity``, defaults).  The
recorder, the reference and the controller first, the robot last, with ``duration_s`` and
``wait_for_subscribers:=2`` (controller and recorder) as a user recording a run sets them,
and again without it (the robot's default: the readers the graph shows).  Then the same
assertions as the in-company test (``test_company.py``), without visitors: no command
timeout, nothing lost, a recording complete from the robot's first state; and both loop
nodes at SCHED_FIFO 50, and the tracking converged.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from bag_scene import check_scene
from ros_harness import (
    INSTALL,
    START_TIMEOUT_S,
    NodeRunner,
    isolated_env,
    package_prefix,
    ros_args,
    sourced_env,
    wait_for_line,
)
from ros_streams import recorded_states

from ptc_bringup.analyze import summarize_recording
from ptc_bringup.launcher import find_executable
from ptc_controller.parameters import LAW_PARAMETERS
from ptc_msgs_util.bag import read_run
from ptc_msgs_util.metrics import DEFAULT_SETTLING_BAND_DEG
from ptc_msgs_util.parameters import defaults

pytestmark = pytest.mark.ros

#: Seconds of pick-and-place (past zeta T = 2.4 s and into the first transfer).
DURATION_S = 8.0
#: Max |error| after zeta T, deg, on every joint: loose.  `ptc demo` (17 s, the paper's
#: D = 0.1 sin 5t, 20 deg initial error) leaves 0.34-0.63 deg on s0..w0, 1.38 on w1 and
#: 2.51 on w2 (the light wrist under the disturbance; docs/law.md, "Results on the
#: paper's scenario").
MAX_ERROR_AFTER_ZETA_T_DEG = 4.0
#: (package, executable) of the four nodes.
NODES = (("ptc_msgs_util", "recorder"), ("ptc_trajectory", "pick_and_place"),
         ("ptc_controller", "pt_controller"), ("ptc_baxter_sim", "baxter_sim"))
#: Each node logs this once it is up (the controller: once it has the reference).
READY_LINES = {"recorder": "recording ", "pick_and_place": "published ",
               "pt_controller": "reference: "}
#: What the robot's loop runs with when its realtime parameters are the defaults.
EXPECTED_POLICY = "SCHED_FIFO 50"


#: The robot's wait for its readers: ``wait_for_subscribers:=2`` (controller and recorder,
#: docs/ros-nodes.md, "On a full ROS 2 Jazzy install"), and the default (no parameter: the
#: readers the graph shows, issue 16; before, the default 0 lost the recorder the first
#: 31 to 2 917 states).
WAITS = {"wait_for_two": {"wait_for_subscribers": 2}, "default": {}}


@pytest.fixture(scope="module", params=list(WAITS))
def ros2_run(tmp_path_factory, request):
    """One run of the four nodes, ``ros2 run`` style: (summary, node logs)."""
    if not (INSTALL / "setup.bash").is_file():
        pytest.skip("no colcon workspace (install/): `make build` first")
    tmp = tmp_path_factory.mktemp("ros2_run")
    env = sourced_env(isolated_env())
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("AMENT_PREFIX_PATH", env["AMENT_PREFIX_PATH"])
        executables = {name: find_executable(package, name) for package, name in NODES}
    for package, name in NODES:  # not the venv's console scripts
        assert Path(executables[name]) == INSTALL / package / "lib" / package / name
    params_file = (package_prefix(env, "ptc_controller") / "share" / "ptc_controller" / "config"
                   / "pt_controller.yaml")
    bag = tmp / "bag"

    runner = NodeRunner(env, tmp)
    codes: dict[str, int] = {}
    try:
        # As docs/ros-nodes.md's "ros2 run" lines, one terminal each; the robot last.
        runner.start("recorder", executables["recorder"], *ros_args(output_dir=str(bag)))
        runner.start("pick_and_place", executables["pick_and_place"])
        runner.start("pt_controller", executables["pt_controller"],
                     "--ros-args", "--params-file", str(params_file))
        for name, text in READY_LINES.items():
            wait_for_line(runner, name, text, 2 * START_TIMEOUT_S)
        runner.start("baxter_sim", executables["baxter_sim"], *ros_args(
            disturbance_amplitude_nm=0.1, duration_s=DURATION_S, **WAITS[request.param]))
        robot = runner.processes["baxter_sim"]
        codes["baxter_sim"] = robot.wait(timeout=2 * START_TIMEOUT_S + 3 * DURATION_S)
        for name in ("pt_controller", "pick_and_place", "recorder"):  # as ptc demo stops them
            codes[name] = runner.stop(name, timeout_s=20.0)
    finally:
        final = runner.close()  # anything still alive: SIGINT, then SIGKILL by PID
    logs = {name: runner.log(name) for name in runner.processes}
    codes = {**final, **codes}
    assert all(code == 0 for code in codes.values()), \
        {name: (code, logs[name][-2000:]) for name, code in codes.items() if code != 0}

    run = read_run(bag, label="ros2 run", law_defaults=defaults(LAW_PARAMETERS))
    return summarize_recording(run, DEFAULT_SETTLING_BAND_DEG).to_dict(), logs


def test_the_loop_holds_and_the_recording_is_complete(ros2_run):
    summary, _ = ros2_run
    loop = summary["loop"]
    assert loop["timeouts"] == 0, loop
    assert loop["rejected_commands"] == 0, loop
    assert summary["lost_messages"] and not any(summary["lost_messages"].values()), \
        summary["lost_messages"]
    # Complete from the first state: every state the robot published, one a millisecond of
    # plant time, starting with the plant at rest (the robot's first state).
    stamps, first_velocity = recorded_states(Path(summary["bag"]))
    assert stamps.size == loop["states_published"] == round(DURATION_S * 1000), \
        (stamps.size, loop)
    assert np.all(np.diff(stamps) == 1_000_000), "gaps or repeats in the recorded states"
    assert np.all(first_velocity == 0.0), "the recording does not start at the first state"


def test_the_tracking_converges(ros2_run):
    summary, _ = ros2_run
    errors = np.asarray(summary["max_abs_error_deg"]["after_zeta_T"], dtype=float)
    assert errors.shape == (7,) and np.all(np.isfinite(errors)), summary["max_abs_error_deg"]
    assert np.all(errors < MAX_ERROR_AFTER_ZETA_T_DEG), \
        dict(zip(summary["joints"], errors.round(3), strict=True))


def test_the_loop_nodes_set_their_own_real_time_scheduling(ros2_run):
    summary, logs = ros2_run
    scheduling = summary["loop"]["scheduling"]
    reported = {"baxter_sim": scheduling["robot"], "pt_controller": scheduling["controller"]}
    refused = {name: line for name in reported for line in logs[name].splitlines()
               if "refused by the OS" in line}
    if refused and not all((s or "").startswith(EXPECTED_POLICY) for s in reported.values()):
        pytest.skip(f"the OS refused the real-time settings here: {refused}")
    assert all((s or "").startswith(EXPECTED_POLICY) for s in reported.values()), reported
    allowed = sorted(os.sched_getaffinity(0))  # the nodes' too: inherited
    if len(allowed) >= 2:  # cpu_affinity:=auto: the robot the first core, the controller the second
        assert reported["baxter_sim"].endswith(f"cpus [{allowed[0]}]"), reported
        assert reported["pt_controller"].endswith(f"cpus [{allowed[1]}]"), reported


def test_the_recording_carries_the_scene(ros2_run):
    """The recorder's live /tf: the FK of the states it recorded, one per 10 ms of stamps."""
    summary, _ = ros2_run
    check = check_scene(Path(summary["bag"]))
    assert check.static_messages == 1 and check.description.startswith("<?xml")
    # every /tf is a recorded state's (check_scene keeps those) and has a period to itself
    periods = (check.tf_stamps_ns - check.tf_stamps_ns[0]) // 10_000_000
    assert check.tf_messages == check.tf_stamps_ns.size >= 0.9 * DURATION_S * 100
    assert np.all(np.diff(periods) >= 1)
    np.testing.assert_allclose(check.composed, check.forward_kinematics, rtol=0, atol=1e-9)
    assert check.reference_paths == 1  # the reference's gripper path, as markers
