"""The 1 kHz loop in company (issue 8): ``ptc demo`` with visitors on its ROS domain.

The visitors are plain rclpy processes (``ptc_tools.visitors``) standing in for people
with the ``ros2`` command line: (a) a slow RELIABLE reader of the joint states (10 ms per
message) joining mid-run, twice; (b) a best-effort reader of states and commands started
with the demo, while the suite starts up; (c) a new participant every second that lists
the graph and reads a parameter of the controller.

Behaviour, not speed: no command timeout, nothing lost, a recording complete from the first
state, the visitors really ran, and the tracking the same as an undisturbed run of the same
demo in the same test.  A visit that fails is bracketed: an undisturbed run straight after
it (the test skips if that fails: the machine is too busy) and a second visit, which must
hold.  (How fresh the commands are and how long a round trip takes in
company is measured by ``ptc bench loop``, not asserted here.)
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_harness import isolated_env
from ros_streams import recorded_states

from ptc_bringup.launcher import DemoProcess
from ptc_tools.visitors import final_report, read_reports, start_visitor, stop_visitor

pytestmark = pytest.mark.ros

#: Seconds of pick-and-place of each demo (past zeta T = 2.4 s, room for two visits).
DURATION_S = 14.0
#: Start-up, the run and the analysis of one demo on a loaded 2-core machine.
DEMO_TIMEOUT_S = 120.0 + DURATION_S
#: The tracking in company may differ from the undisturbed run's by this much, deg.
TRACKING_TOLERANCE_DEG = 0.05
#: The slow reader: joins this long after the loop is seen running, reads, leaves, rejoins.
SLOW_JOIN_AFTER_S, SLOW_VISIT_S, SLOW_GAP_S = 1.0, 2.5, 1.5


class Demo:
    """``ptc demo`` of DURATION_S on the test's domain, writing its summary as JSON."""

    def __init__(self, env: dict[str, str], run_dir: Path) -> None:
        self.json_path = run_dir.parent / f"{run_dir.name}.json"
        self._process = DemoProcess(
            [sys.executable, "-m", "ptc_bringup.cli", "demo", "--duration", str(DURATION_S),
             "--no-plots", "--output", str(run_dir), "--json", str(self.json_path),
             "--domain-id", env["ROS_DOMAIN_ID"]], env=env)

    def wait_running(self, timeout_s: float) -> None:
        assert self._process.wait_running(timeout_s), \
            f"the demo's loop never ran:\n{self._process.tail(40)}"

    def finish(self, timeout_s: float) -> dict:
        """Wait for the demo to end; its summary."""
        assert self._process.finish(timeout_s) == 0, self._process.tail(40)
        return json.loads(self.json_path.read_text())

    def kill(self) -> None:
        """SIGINT (the demo stops its nodes), SIGKILL by PID to it and any node it leaves."""
        self._process.stop()


def _run_alone(env: dict[str, str], run_dir: Path) -> dict:
    demo = Demo(env, run_dir)
    try:
        return demo.finish(DEMO_TIMEOUT_S)
    finally:
        demo.kill()


#: An undisturbed demo below this share of fresh commands means the machine itself is too
#: busy for a verdict on company (a quiet host gives 97-99 % alone; seen under host
#: contention: 41 % alone).  Company needs ~0.4 of a core more than the demo alone, of the
#: 2: in a stretch where the controls ran 95.4 % and 92.5 %, both visits failed (fresh 62 %);
#: with controls at 98-99 %, a failed visit was followed by one that held.
BUSY_FRESH_RATIO = 0.95


def _loop_problems(summary: dict) -> list[str]:
    """What says the loop did not hold (empty: it held)."""
    loop = summary["loop"]
    problems = []
    if loop["timeouts"] != 0:
        problems.append(f"{loop['timeouts']} command timeouts")
    if loop["rejected_commands"] != 0:  # the visitors command nothing
        problems.append(f"{loop['rejected_commands']} rejected commands")
    if not summary["lost_messages"] or any(summary["lost_messages"].values()):
        problems.append(f"lost messages {summary['lost_messages']}")
    # Complete from the first state: the bag holds every state the robot published, one a
    # millisecond of plant time, starting with the plant at rest (the robot's first state).
    stamps, first_velocity = recorded_states(Path(summary["bag"]))
    if stamps.size != loop["states_published"] or stamps.size == 0:
        problems.append(f"{stamps.size} states recorded of {loop['states_published']}")
    elif not np.all(np.diff(stamps) == 1_000_000):
        problems.append("gaps or repeats in the recorded states")
    if stamps.size and not np.all(first_velocity == 0.0):
        problems.append("the recording does not start at the robot's first state")
    return problems


def _figures(summary: dict) -> str:
    loop = summary["loop"]
    return (f"fresh {loop['fresh_command_ratio']:.4f}, missed ticks {loop['missed_ticks']}, "
            f"round trip max {loop['round_trip_ms']['max']:.1f} ms")


def _skip_if_the_control_fails(env: dict[str, str], run_dir: Path) -> dict:
    """An undisturbed demo; skip the test when it fails on its own (the machine too busy).

    Then other loads on these cores starve the loop and the recorder, and a comparison
    says nothing about company.
    """
    alone = _run_alone(env, run_dir)
    control = _loop_problems(alone)
    if alone["loop"]["fresh_command_ratio"] < BUSY_FRESH_RATIO:
        control.append(f"fresh commands {alone['loop']['fresh_command_ratio']:.2%} alone")
    if control:
        pytest.skip(f"the undisturbed demo did not hold ({'; '.join(control)}; "
                    f"{_figures(alone)}): machine too busy")
    return alone


def _visit(env: dict[str, str], run_dir: Path) -> tuple[dict, Path]:
    """A demo in company; its summary and the visitors' logs (each visitor ended well)."""
    logs = run_dir.parent / f"{run_dir.name}-visitors"
    visitors: dict[str, subprocess.Popen] = {}
    demo = None
    codes: dict[str, int] = {}
    try:
        lifetime = DEMO_TIMEOUT_S  # stopped when the demo is done
        visitors["best-effort-reader"] = start_visitor(
            "best-effort-reader", env, logs / "best-effort-reader.log", duration=lifetime)
        visitors["graph-visitor"] = start_visitor(
            "graph-visitor", env, logs / "graph-visitor.log", duration=lifetime, period=1.0)
        demo = Demo(env, run_dir)
        demo.wait_running(DEMO_TIMEOUT_S)
        visitors["slow-reader"] = start_visitor(
            "slow-reader", env, logs / "slow-reader.log", callback_s=0.010,
            join_after=SLOW_JOIN_AFTER_S, duration=SLOW_VISIT_S, repeat=2, gap=SLOW_GAP_S)
        company = demo.finish(DEMO_TIMEOUT_S)
    finally:
        for name, process in visitors.items():
            # A visitor that ended by itself must have ended well; one stopped here may be
            # killed if it hangs in its own shutdown, and one that wrote its final report
            # may die in the middleware's teardown (seen once under load: no output, a
            # non-zero code after its final report): a visitor's problem, not the loop's.
            ended_by_itself = process.poll() is not None
            code = stop_visitor(process)
            finished = final_report(logs / f"{name}.log") is not None
            codes[name] = 0 if (code == -signal.SIGKILL and not ended_by_itself) or finished \
                else code
        if demo is not None:
            demo.kill()
    assert all(code == 0 for code in codes.values()), {
        name: (logs / f"{name}.log").read_text(errors="replace")[-2000:]
        for name, code in codes.items() if code != 0}
    return company, logs


def _company_problems(company: dict, alone: dict) -> list[str]:
    """What says the loop did not hold in company, or tracked otherwise than alone."""
    problems = _loop_problems(company)
    joints = alone["joints"]
    if company["joints"] != joints:
        return [*problems, f"joints {company['joints']} against {joints} alone"]
    difference = np.abs(np.subtract(company["max_abs_error_deg"]["after_zeta_T"],
                                    alone["max_abs_error_deg"]["after_zeta_T"]))
    if np.any(difference > TRACKING_TOLERANCE_DEG):
        problems.append(f"tracking after zeta T differs from the undisturbed run's by "
                        f"{dict(zip(joints, difference.round(4).tolist(), strict=True))} deg")
    return problems


def test_the_loop_holds_in_company(tmp_path):
    env = isolated_env()
    alone = _skip_if_the_control_fails(env, tmp_path / "alone")
    company, logs = _visit(env, tmp_path / "company")
    problems = _company_problems(company, alone)
    if problems:
        # Bracket the company run: the host's load changes within minutes (seen on this
        # 2-vCPU VM: the same commit 99 % and 57 % fresh in company ten minutes apart, and
        # the code of a month before alike; in company the suite and its visitors use ~1.9
        # of the 2 cores).  A control run straight after that fails too says the machine,
        # not company, broke the loop.  One that holds gets company a second time: a loop
        # that company breaks fails both visits (seen: 1 visit in ~15 failed on its own,
        # with both controls holding).
        after = _skip_if_the_control_fails(env, tmp_path / "alone-after")
        company, logs = _visit(env, tmp_path / "company-again")
        again = _company_problems(company, after)
        if again:
            pytest.fail(f"in company: {'; '.join(problems)}; again: {'; '.join(again)} "
                        f"(undisturbed before: {_figures(alone)}; after: {_figures(after)}; "
                        f"in company again: {_figures(company)})")

    # The visitors did what they are for.
    # (A reader matched while 1 kHz samples flow may get nothing for a while,
    # docs/known-limits.md, a reader that joins a running loop: a visit can be nearly
    # empty; both together must have read.)
    slow = final_report(logs / "slow-reader.log")
    assert slow is not None and slow["visits"] == 2 and slow["received"] > 0, slow
    best_effort = final_report(logs / "best-effort-reader.log")
    assert best_effort is not None and all(best_effort["received"].values()), best_effort
    graph = [r for r in read_reports(logs / "graph-visitor.log") if "visit" in r]
    terminal_time = company["params"]["law"]["terminal_time_s"]
    assert any(r["ok"] and r["value"] == pytest.approx(terminal_time) for r in graph), graph
