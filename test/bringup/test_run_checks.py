"""A failed run is said and fails (simulate, demo), a sweep marks it; a short run is warned of.

The rule (:mod:`ptc_bringup.run_checks`) on numbers, then as a user meets it: an unknown
0.5 kg payload on a posture that needs 99 % of right_s1's torque diverges to ~164 deg and
``ptc simulate`` exits 1 with the note (0 with ``--allow-divergence``, the note kept), while
the paper's run exits 0 without one; ``ptc demo``'s report applies the same rule.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from ptc_bringup.cli import main
from ptc_bringup.demo.report import report_run
from ptc_bringup.run_checks import (
    DIVERGENCE_BOUND_DEG,
    SATURATION_SHARE_BOUND,
    run_problems,
    short_run_warning,
)
from ptc_bringup.sweep.command import short_runs_warning
from ptc_bringup.sweep.spec import load_spec
from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS
from ptc_msgs_util.metrics import RunningSummary
from ptc_msgs_util.status import CONTROLLER_STATUS, ROBOT_STATUS, ControllerStatus

JOINTS = list(RIGHT_ARM_JOINTS)
#: A user's first task: a posture that needs 99 % of right_s1's 50 Nm, the object gripped
#: at once (3 s, shorter than T).
HEAVY_TASK = (
    "joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]\n"
    "waypoints:\n"
    "  - {t: 0.0, q: [0.0, -0.55, 0.0, 1.2, 0.0, 0.9, 0.0], gripper: grip}\n"
    "  - {t: 3.0, q: [0.5, -0.35, 0.2, 1.0, -0.2, 1.0, 0.3]}\n")


def _problems(errors=(2.0,) * 7, saturated=(0.0,) * 7, initial=20.0, hits=0) -> list[str]:
    return run_problems(JOINTS, list(errors), list(saturated), initial, hits)


def test_the_rule_passes_a_bounded_run_and_names_each_failure():
    assert _problems() == []
    assert _problems(errors=(28.2,) * 7) == []  # the worst bounded residual measured
    diverged = _problems(errors=(1.0, 1.0, DIVERGENCE_BOUND_DEG + 1, 1.0, 1.0, 1.0, None))
    assert len(diverged) == 1 and diverged[0].startswith("diverged: ")
    assert "46.0 deg on right_e0" in diverged[0]
    # Larger than the bound but not than the initial error: it shrank, it did not diverge.
    assert _problems(errors=(50.0,) * 7, initial=60.0) == []
    assert len(_problems(errors=(61.0,) * 7, initial=60.0)) == 1
    assert _problems(errors=(None,) * 7) == []  # ended before zeta T: nothing to judge
    hits = _problems(hits=3)
    assert len(hits) == 1 and "3 step(s) ended on a joint stop" in hits[0]
    assert _problems(hits=None) == []  # not reported
    assert _problems(saturated=(0.0, SATURATION_SHARE_BOUND) + (0.0,) * 5) == []
    saturated = _problems(saturated=(0.0, 0.3) + (0.0,) * 5)
    assert len(saturated) == 1 and "right_s1's torque was at its limit in 30.0 %" in \
        saturated[0]


def test_a_payload_run_that_diverges_exits_1_with_the_note_unless_allowed(tmp_path, capsys):
    task = tmp_path / "heavy.yaml"
    task.write_text(HEAVY_TASK)
    summary = tmp_path / "run.json"
    argv = ["simulate", "--waypoints", str(task), "--payload-kg", "0.5", "--json", str(summary)]
    assert main(argv) == 1
    printed = capsys.readouterr()
    notes = [line for line in printed.out.splitlines() if line.startswith("note: ")]
    assert any(note.startswith("note: diverged: max |e| after zeta T is ") for note in notes)
    assert any("ended on a joint stop" in note for note in notes)
    assert "ptc simulate: error: the run failed" in printed.err
    written = json.loads(summary.read_text())
    assert written["plant_limit_hits"] > 0
    assert max(written["max_abs_error_deg"]["after_zeta_T"]) > 150.0
    assert written["problems"] and set(written["problems"]) <= set(written["notes"])
    assert main([*argv, "--allow-divergence"]) == 0
    allowed = capsys.readouterr()
    assert [line for line in allowed.out.splitlines() if line.startswith("note: ")] == notes
    assert "error" not in allowed.err
    # The same task without the object stays bounded: the payload made it diverge.
    assert main(["simulate", "--waypoints", str(task)]) == 0
    assert "note:" not in capsys.readouterr().out


def test_the_papers_run_exits_0_without_a_note_or_a_short_run_warning(tmp_path, capsys):
    summary = tmp_path / "paper.json"
    assert main(["simulate", "--json", str(summary)]) == 0
    printed = capsys.readouterr()
    assert "note:" not in printed.out and "warning" not in printed.err
    written = json.loads(summary.read_text())
    assert written["problems"] == [] and written["notes"] == []


def test_a_run_shorter_than_t_is_warned_of_before_it_runs(tmp_path, capsys):
    assert main(["simulate", "--duration", "3"]) == 0
    printed = capsys.readouterr()
    warning = ("ptc simulate: warning: the run is 3 s long (the task is 17 s), shorter than "
               "T = 6 s: its after-T columns will be empty (n/a)")
    assert warning in printed.err.splitlines()
    assert "n/a" in printed.out  # as warned
    task = tmp_path / "short.yaml"
    task.write_text(HEAVY_TASK.replace(", gripper: grip", ""))
    assert main(["simulate", "--waypoints", str(task), "--terminal-time", "4"]) == 0
    assert "warning: the run is 3 s long, shorter than T = 4 s: its after-T columns" in \
        capsys.readouterr().err
    assert short_run_warning(6.0, 17.0, 6.0, 2.4) is None  # one sample at T: not empty
    assert "after-T and after-zeta-T columns" in short_run_warning(2.0, 17.0, 6.0, 2.4)


def test_a_sweep_names_its_runs_that_end_before_t_once(tmp_path):
    spec = tmp_path / "short.yaml"
    spec.write_text("duration_s: 1.5\ngrid: {terminal_time_s: [1.0, 2.0, 4.0]}\n")
    warning = short_runs_warning(load_spec(spec))
    assert warning.startswith("2 of 3 runs end before their T (1 run of 1.5 s with T = 2 s, "
                              "1 run of 1.5 s with T = 4 s): their after-T columns")
    assert "before zeta T also the after-zeta-T ones" in warning  # 1.5 < 0.4 * 4
    spec.write_text("duration_s: 8\ngrid: {terminal_time_s: [1.0, 2.0, 4.0]}\n")
    assert short_runs_warning(load_spec(spec)) is None


def _demo_statuses(after_zeta_t_deg: float, limit_hits: int) -> dict:
    """The live statuses of a demo whose controller saw ``after_zeta_t_deg`` after zeta T."""
    summary = RunningSummary(np.array([50.0] * 4 + [15.0] * 3), 6.0, 2.4)
    for t, error_deg in ((0.0, 20.0), (3.0, after_zeta_t_deg), (7.0, 1.0)):
        summary.update(t, np.radians(np.full(7, error_deg)), np.ones(7))
    controller = ControllerStatus(state="commanding", tracking=summary.snapshot())
    robot = {"state_rate_hz": "1000.0", "fresh_command_ratio": "0.99", "stale_ticks": "0",
             "missed_ticks": "0", "commander_policy": "off", "limit_hits": str(limit_hits)}
    return {CONTROLLER_STATUS: controller.key_values(), ROBOT_STATUS: robot}


@pytest.mark.parametrize(("error_deg", "hits", "allow", "code", "notes"), [
    (1.0, 0, False, 0, 0),
    (120.0, 4, False, 1, 2),
    (120.0, 4, True, 0, 2),
])
def test_the_demos_report_applies_the_same_rule(tmp_path, capsys, model, error_deg, hits,
                                                 allow, code, notes):
    args = SimpleNamespace(json=None, min_fresh=90.0, allow_divergence=allow)
    assert report_run(args, tmp_path, False, _demo_statuses(error_deg, hits), model) == code
    printed = capsys.readouterr()
    assert len([line for line in printed.out.splitlines() if line.startswith("note: ")]) == notes
    problems = json.loads((tmp_path / "summary.json").read_text())["problems"]
    assert len(problems) == notes
    if notes:
        assert problems[0].startswith("the arm left its joint range: 4 step(s)")
        assert problems[1].startswith("diverged: max |e| after zeta T is 120.0 deg")
        assert ("ptc demo: error: the run failed" in printed.err) is not allow
