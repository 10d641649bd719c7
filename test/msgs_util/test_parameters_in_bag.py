"""Parameters travel with the data (issue 9): recorded by the nodes, used by the analysis.

- Pure: the timeline of recorded parameter events; T and zeta T under mid-run changes
  (worked by hand); ROS parameter files; ``ptc analyze``'s law flags and where each value
  came from.
- ROS: the installed executables, the controller with non-default law parameters, the
  recorder started after it (so the start-up record must be latched), and a
  ``ros2 param set``-style call of ``/pt_controller/set_parameters`` mid-run: the analysis
  uses the recorded values and the change, and the controller's own mu1 agrees with it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_harness import (
    INSTALL,
    START_TIMEOUT_S,
    NodeRunner,
    Probe,
    isolated_env,
    ros_args,
    sourced_env,
    wait_for_line,
)
from trajectory_msgs.msg import JointTrajectory

from ptc_bringup.cli import main
from ptc_bringup.launcher import find_executable
from ptc_controller.parameters import LAW_PARAMETERS
from ptc_msgs_util import baxter
from ptc_msgs_util.bag import read_run
from ptc_msgs_util.metrics import law_times
from ptc_msgs_util.parameter_history import (
    TOPIC_PARAMETER_EVENTS,
    TOPIC_PARAMETERS,
    ParameterChange,
    ParameterHistory,
    changes_of_event,
    parameter_value,
)
from ptc_msgs_util.parameters import defaults, load_parameter_file
from ptc_msgs_util.run_data import RunData


# --- pure ---------------------------------------------------------------------------------
def _event(stamp_ns: int, node: str, new=(), changed=()):
    def parameter(name, value):
        kind = {bool: 1, int: 2, float: 3, str: 4}[type(value)]
        fields = {"type": kind, "bool_value": False, "integer_value": 0, "double_value": 0.0,
                  "string_value": ""}
        fields[{1: "bool_value", 2: "integer_value", 3: "double_value",
                4: "string_value"}[kind]] = value
        return SimpleNamespace(name=name, value=SimpleNamespace(**fields))

    return SimpleNamespace(
        stamp=SimpleNamespace(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), node=node,
        new_parameters=[parameter(*item) for item in new],
        changed_parameters=[parameter(*item) for item in changed])


def test_history_gives_the_value_in_effect_at_each_stamp():
    events = [_event(5, "/pt_controller", new=[("zeta", 0.4), ("terminal_time_s", 6.0)]),
              _event(2_000_000_000, "/pt_controller", changed=[("zeta", 0.6)]),
              _event(2_000_000_100, "/pt_controller", changed=[("zeta", 0.6)]),  # same set, twice
              _event(9, "/other", new=[("zeta", 0.9)])]
    history = ParameterHistory(change for event in events
                               for change in changes_of_event(event, TOPIC_PARAMETERS))
    assert history.nodes_with(["zeta", "terminal_time_s"]) == ["/pt_controller"]
    assert history.at("/pt_controller", "zeta", 0).value == 0.4  # before the first: the first
    assert history.at("/pt_controller", "zeta", 1_999_999_999).value == 0.4
    assert history.at("/pt_controller", "zeta", 2_000_000_000).value == 0.6
    assert [c.value for c in history.timeline("/pt_controller", "zeta")] == [0.4, 0.6]
    assert [c.stamp_ns for c in history.changes_after("/pt_controller", "zeta", 10)] == \
        [2_000_000_000]
    assert history.at("/pt_controller", "alpha", 0) is None
    assert history.at("/other", "zeta", 0).value == 0.9


def test_parameter_values_of_every_type():
    def value(kind, **fields):
        return SimpleNamespace(type=kind, **fields)

    assert parameter_value(value(ParameterType.PARAMETER_NOT_SET)) is None
    assert parameter_value(value(ParameterType.PARAMETER_DOUBLE, double_value=np.float64(2.5))) \
        == 2.5
    assert parameter_value(value(ParameterType.PARAMETER_STRING, string_value="auto")) == "auto"
    assert parameter_value(value(ParameterType.PARAMETER_INTEGER_ARRAY,
                                 integer_array_value=np.array([2, 3]))) == [2, 3]


def _run(law: dict, changes: list[dict]) -> RunData:
    empty = np.zeros((0, 7))
    return RunData("r", baxter.RIGHT_ARM_JOINTS, np.zeros(0), empty, empty, empty, empty,
                   empty, empty, empty, {}, np.ones(7), params={"law": law,
                                                                 "law_changes": changes})


@pytest.mark.parametrize(("changes", "expected"), [
    ([], (6.0, 2.4)),
    # zeta 0.4 -> 0.7 at 1 s, before 0.4 T = 2.4: clipped from 0.7 T = 4.2.
    ([{"time_s": 1.0, "name": "zeta", "value": 0.7}], (6.0, 4.2)),
    # ... at 5 s, after 2.4: clipped from 2.4 already (mu1 then jumps to 1/(1 - 0.7)).
    ([{"time_s": 5.0, "name": "zeta", "value": 0.7}], (6.0, 2.4)),
    # zeta 0.7 from the start, 0.4 at 3 s: 4.2 not reached, 0.4 T = 2.4 passed: clipped at 3.
    ([{"time_s": 0.5, "name": "zeta", "value": 0.7},
      {"time_s": 3.0, "name": "zeta", "value": 0.4}], (6.0, 3.0)),
    # T 6 -> 3 at 4 s: T is already past, so reached at 4; zeta T = 1.2 < 2.4 (before: 2.4).
    ([{"time_s": 4.0, "name": "terminal_time_s", "value": 3.0}], (4.0, 2.4)),
    # T 6 -> 8 at 1 s: T = 8, zeta T = 3.2.
    ([{"time_s": 1.0, "name": "terminal_time_s", "value": 8.0}], (8.0, 3.2)),
])
def test_law_times_follow_mid_run_changes(changes, expected):
    terminal, clip = law_times(_run({"terminal_time_s": 6.0, "zeta": 0.4}, changes))
    assert (terminal, clip) == pytest.approx(expected, abs=1e-12)


def test_parameter_files_nested_namespaces_and_wildcards(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("/robot:\n  pt_controller:\n    ros__parameters:\n      zeta: 0.6\n"
                    "/**:\n  ros__parameters:\n    use_sim_time: true\n")
    assert load_parameter_file(path) == {"/robot/pt_controller": {"zeta": 0.6},
                                         "/**": {"use_sim_time": True}}
    (tmp_path / "bad.yaml").write_text("just: [a, list]\n")
    with pytest.raises(ValueError, match="no ros__parameters"):
        load_parameter_file(tmp_path / "bad.yaml")


@pytest.fixture(scope="module")
def offline_bag(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("params_offline")
    assert main(["simulate", "--duration", "3", "--bag", str(out / "bag"), "--json",
                 str(out / "simulate.json")]) == 0
    return out / "bag"


def _strip_law(bag: Path, destination: Path) -> Path:
    """``bag`` without ``/ptc/run_info`` (a bag recorded by other tools)."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import Writer

    with AnyReader([bag]) as reader, Writer(destination, version=9) as writer:
        copies = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                              rihs01=c.digest)
                  for c in reader.connections if c.topic != "/ptc/run_info"}
        for connection, log_time, raw in reader.messages():
            if connection.id in copies:
                writer.write(copies[connection.id], log_time, raw)
    return destination


def test_analyze_takes_the_law_from_flags_and_files_and_says_so(offline_bag, tmp_path,
                                                                  capsys):
    foreign = _strip_law(offline_bag, tmp_path / "foreign")
    # A bag that records none: every value assumed, and said so.
    assert main(["analyze", str(foreign), "--json", str(tmp_path / "assumed.json")]) == 0
    assumed = json.loads((tmp_path / "assumed.json").read_text())
    assert set(assumed["params"]["law_sources"].values()) == {
        "assumed: the controller's default"}
    assert any("assumed" in note for note in assumed["notes"])
    # The controller's parameter file, and a flag over it.
    params_file = tmp_path / "pt_controller.yaml"
    params_file.write_text("pt_controller:\n  ros__parameters:\n    terminal_time_s: 5.0\n"
                           "    zeta: 0.5\n    eta: 0.01\n")
    capsys.readouterr()
    assert main(["analyze", str(foreign), "--params", str(params_file), "--zeta", "0.6",
                 "--json", str(tmp_path / "given.json")]) == 0
    printed = capsys.readouterr().out
    given = json.loads((tmp_path / "given.json").read_text())
    law, sources = given["params"]["law"], given["params"]["law_sources"]
    assert (law["terminal_time_s"], law["zeta"], law["eta"]) == (5.0, 0.6, 0.01)
    assert sources["zeta"] == "--zeta"
    assert sources["terminal_time_s"].startswith(f"--params {params_file}")
    assert sources["alpha"] == "assumed: the controller's default"
    assert "zeta = 0.6 from --zeta" in printed
    assert "T = 5 s, zeta T = 3 s" in printed
    # The "after zeta T" figure is taken from 3.0 s: the same as the summary of a run with it.
    run = read_run(foreign, law_defaults=defaults(LAW_PARAMETERS),
                   law_overrides={"terminal_time_s": (5.0, "test"), "zeta": (0.6, "test")})
    after = np.abs(np.degrees(run.error[run.time_s >= 3.0])).max(axis=0)
    np.testing.assert_allclose(given["max_abs_error_deg"]["after_zeta_T"], after, rtol=1e-12)


@pytest.mark.parametrize("arguments", [["--zeta", "1.5"], ["--gain-schedule", "wild"],
                                       ["--terminal-time", "-1"]])
def test_analyze_rejects_bad_law_values(offline_bag, arguments, capsys):
    assert main(["analyze", str(offline_bag), *arguments]) == 2
    assert "ptc analyze: error:" in capsys.readouterr().err


# --- ROS: the installed executables, a parameter set mid-run -------------------------------
RUN_S = 6.0
START_LAW = {"terminal_time_s": 4.0, "zeta": 0.5}
NEW_ZETA = 0.7
SET_AT_TASK_TIME_S = 1.0


def _set_zeta_mid_run(probe: Probe, value: float, at_task_time_s: float) -> float:
    """As ``ros2 param set /pt_controller zeta VALUE`` once the task time passes a point.

    Returns the task time of the newest controller step seen when the set was sent.
    """
    task_time = [math.nan]

    def on_diagnostics(message: JointTrajectory) -> None:  # a batch: its newest point's t
        task_time[0] = message.points[-1].positions[
            list(message.joint_names).index("task_time_s")]

    client = probe.client(SetParameters, "/pt_controller/set_parameters")
    probe.node.create_subscription(JointTrajectory, baxter.TOPIC_CONTROLLER_DIAGNOSTICS,
                                   on_diagnostics, 10)
    probe.wait_for(lambda: task_time[0] >= at_task_time_s, 3 * START_TIMEOUT_S,
                   f"task time {at_task_time_s} s")
    request = SetParameters.Request(parameters=[Parameter(name="zeta", value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
    assert client.service_is_ready()
    asked_at = task_time[0]
    result = probe.call(SetParameters, "/pt_controller/set_parameters", request)
    assert result.results[0].successful, result.results[0].reason
    return asked_at


@pytest.fixture(scope="module")
def recorded_with_a_set(tmp_path_factory):
    if not (INSTALL / "setup.bash").is_file():
        pytest.skip("no colcon workspace (install/): `make build` first")
    tmp = tmp_path_factory.mktemp("params_ros")
    env = sourced_env(isolated_env())
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("AMENT_PREFIX_PATH", env["AMENT_PREFIX_PATH"])
        executables = {name: find_executable(package, name) for package, name in (
            ("ptc_msgs_util", "recorder"), ("ptc_trajectory", "pick_and_place"),
            ("ptc_controller", "pt_controller"), ("ptc_baxter_sim", "baxter_sim"))}
    bag = tmp / "bag"
    runner = NodeRunner(env, tmp)
    probe = Probe(env, "param_setter")
    try:
        probe.client(SetParameters, "/pt_controller/set_parameters")
        runner.start("pick_and_place", executables["pick_and_place"])
        runner.start("pt_controller", executables["pt_controller"], *ros_args(**START_LAW))
        wait_for_line(runner, "pt_controller", "reference: ", 2 * START_TIMEOUT_S)
        # The recorder only now: the controller's start-up record reaches it latched.
        runner.start("recorder", executables["recorder"], *ros_args(output_dir=str(bag)))
        wait_for_line(runner, "recorder", "recording ", 2 * START_TIMEOUT_S)
        runner.start("baxter_sim", executables["baxter_sim"], *ros_args(
            duration_s=RUN_S, wait_for_subscribers=2))
        set_at = _set_zeta_mid_run(probe, NEW_ZETA, SET_AT_TASK_TIME_S)
        assert runner.processes["baxter_sim"].wait(timeout=2 * START_TIMEOUT_S + 3 * RUN_S) == 0
        for name in ("pt_controller", "pick_and_place", "recorder"):
            assert runner.stop(name, timeout_s=20.0) == 0, runner.log(name)[-2000:]
    finally:
        probe.close()
        runner.close()
    return read_run(bag, law_defaults=defaults(LAW_PARAMETERS)), set_at


def test_the_analysis_uses_the_recorded_parameters_and_the_change(recorded_with_a_set):
    run, set_at = recorded_with_a_set
    assert run.params["law"]["terminal_time_s"] == START_LAW["terminal_time_s"]
    assert run.params["law"]["zeta"] == START_LAW["zeta"]
    assert run.params["law_sources"]["zeta"] == f"{TOPIC_PARAMETERS} (/pt_controller)"
    assert not any("assumed" in note for note in run.extra["notes"]), run.extra["notes"]
    changes = run.params["law_changes"]
    assert [(c["name"], c["value"]) for c in changes] == [("zeta", NEW_ZETA)], changes
    # Stamped when the controller accepted it: between the task time the setter saw and
    # that plus the service round trip.
    assert set_at <= changes[0]["time_s"] <= set_at + 1.0, (set_at, changes)
    terminal, clip = law_times(run)
    assert (terminal, clip) == pytest.approx((4.0, NEW_ZETA * 4.0))  # set before 0.5 T = 2 s


def test_the_controllers_mu1_agrees_with_the_analysed_law(recorded_with_a_set):
    run, _ = recorded_with_a_set
    _, clip = law_times(run)
    mu1 = run.mu1
    reached = np.flatnonzero(mu1 >= 1.0 / (1.0 - NEW_ZETA) - 1e-9)
    assert reached.size, "the controller never clipped at the new zeta"
    assert run.time_s[reached[0]] == pytest.approx(clip, abs=2e-3)
    assert np.nanmax(mu1) == pytest.approx(1.0 / (1.0 - NEW_ZETA), rel=1e-9)


def test_ros_parameter_events_carry_the_change_too(recorded_with_a_set):
    from ptc_msgs_util.bag.source import open_bag

    run, _ = recorded_with_a_set
    bag = open_bag(Path(run.extra["bag"]))
    changes = [change for raw in bag.topics[TOPIC_PARAMETER_EVENTS].raw
               for change in changes_of_event(
                   bag.deserialize(raw, bag.topics[TOPIC_PARAMETER_EVENTS].msgtype),
                   TOPIC_PARAMETER_EVENTS)]
    assert ParameterChange in {type(change) for change in changes}
    assert ("/pt_controller", "zeta", NEW_ZETA) in {(c.node, c.name, c.value) for c in changes}


def test_a_recording_that_joined_late_still_finds_the_task_start(offline_bag, tmp_path):
    """No run_info and no reference sample at t = 0: stamp - time_from_start says it."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import Writer

    late = tmp_path / "late"
    with AnyReader([offline_bag]) as reader, Writer(late, version=9) as writer:
        copies = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                              rihs01=c.digest)
                  for c in reader.connections if c.topic != "/ptc/run_info"}
        for connection, log_time, raw in reader.messages():
            if connection.id not in copies:
                continue
            if connection.topic == baxter.TOPIC_REFERENCE_SAMPLE and log_time < 500_000_000:
                continue  # the recorder was not matched yet
            writer.write(copies[connection.id], log_time, raw)
    full = read_run(offline_bag)
    joined = read_run(late, law_defaults=defaults(LAW_PARAMETERS))
    assert "joined after the task started" in joined.extra["task_start_source"]
    np.testing.assert_array_equal(joined.time_s, full.time_s)  # the same task clock
