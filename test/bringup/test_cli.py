"""The ``ptc`` command line: help, ``simulate`` outputs (JSON, figures, bag), bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from ptc_bringup import cli
from ptc_bringup.cli import COMMANDS, main
from ptc_msgs_util.baxter import BAXTER_JOINT_STATE_ORDER, CONTROLLER_SAMPLE_BATCH, RIGHT_ARM_JOINTS

PTC = Path(sys.executable).parent / "ptc"


def test_ptc_is_installed_and_lists_its_subcommands():
    result = subprocess.run([str(PTC), "--help"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0
    for name in COMMANDS:
        assert name in result.stdout


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    assert "usage: ptc " + command in capsys.readouterr().out


def test_the_tools_add_ptc_bench_through_the_entry_point(capsys):
    """``bench`` is not the product's: ptc_tools adds it (``ptc.commands``)."""
    assert "bench" not in COMMANDS and "bench" in cli._commands()
    with pytest.raises(SystemExit) as exit_info:
        main(["bench", "--help"])
    assert exit_info.value.code == 0 and "usage: ptc bench" in capsys.readouterr().out


def test_a_broken_command_entry_point_costs_only_itself(monkeypatch, capsys):
    class Broken:
        name, value = "broken", "nowhere.module"

        def load(self):
            raise ImportError("No module named 'nowhere'")

    monkeypatch.setattr(cli, "entry_points", lambda group: [Broken()])
    commands = cli._commands()
    assert set(commands) == set(COMMANDS)  # the product's commands still all there
    assert "command 'broken' (nowhere.module) not loaded" in capsys.readouterr().err


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("simulate")
    code = main(["simulate", "--duration", "3", "--json", str(out / "run.json"),
                 "--bag", str(out / "bag"), "--plots", str(out / "plots")])
    assert code == 0
    return out


def test_json_summary_has_every_field_per_joint(simulated):
    summary = json.loads((simulated / "run.json").read_text())
    assert summary["joints"] == list(RIGHT_ARM_JOINTS)
    assert summary["params"]["law"]["terminal_time_s"] == 6.0
    for key in ("after_zeta_T", "after_T"):
        assert len(summary["max_abs_error_deg"][key]) == 7
    for key in ("settling_time_s", "peak_abs_torque_nm", "torque_limit_nm",
                "saturated_fraction"):
        assert len(summary[key]) == 7
    assert summary["torque_limit_nm"] == [50.0] * 4 + [15.0] * 3
    assert summary["settling_band_deg"] == 0.2
    assert summary["real_time_factor"] > 1.0
    # 3 s < T: nothing after T yet, and that is said, not invented.
    assert summary["max_abs_error_deg"]["after_T"] == [None] * 7


def test_figures_are_written(simulated):
    names = {path.name for path in (simulated / "plots").iterdir()}
    assert {"fig3_end_effector_path.png", "fig4_joints.png", "fig5_errors.png",
            "fig5_errors_log.png", "fig6_torques.png", "mu1.png"} <= names


def test_bag_reads_back_through_rosbags_and_mcap(simulated):
    bag = simulated / "bag"
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        states = [c for c in reader.connections if c.topic == "/robot/joint_states"]
        stamps = []
        for connection, _, raw in reader.messages(connections=states):
            message = reader.deserialize(raw, connection.msgtype)
            stamps.append(message.header.stamp.sec * 10**9 + message.header.stamp.nanosec)
        assert message.name == list(BAXTER_JOINT_STATE_ORDER)
    assert counts["/robot/joint_states"] == 3001
    assert counts["/robot/limb/right/joint_command"] == 3001
    assert counts["/ptc/reference"] == 301  # batches of 10 states
    assert counts["/ptc/run_info"] == 1
    assert np.all(np.diff(stamps) == 1_000_000)  # every 1 kHz sample, none lost
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, _channel, _, decoded in reader.iter_decoded_messages(
                topics=["/ptc/reference"]):
            assert schema.encoding == "ros2msg"
            assert list(decoded.joint_names) == list(RIGHT_ARM_JOINTS)
            assert len(decoded.points) == CONTROLLER_SAMPLE_BATCH
            break


@pytest.mark.parametrize("argv, message", [
    (["--zeta", "1.2"], "--zeta 1.2: must be in (0, 1)"),
    (["--terminal-time", "0"], "--terminal-time 0: must be > 0"),
    (["--delay-ticks", "-2"], "--delay-ticks -2: must be an integer >= 0"),
    (["--mass-scale", "-1"], "--mass-scale -1: must be > 0"),
    (["--waypoints", "/nonexistent.yaml"], "cannot read"),
])
def test_bad_parameters_are_clear_errors(argv, message, capsys):
    assert main(["simulate", *argv]) == 2
    assert message in capsys.readouterr().err


def test_an_existing_bag_is_never_overwritten(tmp_path, capsys):
    (tmp_path / "bag").mkdir()
    assert main(["simulate", "--duration", "0.1", "--bag", str(tmp_path / "bag")]) == 2
    assert "never overwritten" in capsys.readouterr().err


def test_waypoints_file_drives_the_simulation(tmp_path, capsys):
    path = tmp_path / "task.yaml"
    path.write_text(
        "joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]\n"
        "waypoints:\n"
        "  - {t: 0.0, q: [0.1, -1.2, 0.0, 1.8, 0.0, 1.0, 0.0]}\n"
        "  - {t: 4.0, q: [0.5, -1.0, 0.1, 1.9, 0.0, 0.9, 0.2]}\n")
    assert main(["simulate", "--waypoints", str(path), "--json", str(tmp_path / "s.json")]) == 0
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["duration_s"] == pytest.approx(4.0)


def test_the_unclipped_law_stops_commanding_at_t_and_the_summary_says_so(tmp_path, capsys):
    """Eq. (9) is undefined at t = T: offline as in the node, commanding stops there.

    Its last torques, under a gain that grew without bound, throw the arm onto its stops
    before the robot's command timeout: the run fails (exit 1 but for --allow-divergence).
    """
    summary_path = tmp_path / "unclipped.json"
    assert main(["simulate", "--gain-schedule", "unclipped", "--duration", "7",
                 "--json", str(summary_path), "--allow-divergence"]) == 0
    summary = json.loads(summary_path.read_text())
    notes = summary["notes"]
    assert "stopped commanding at T" in notes[0] and notes[1:] == summary["problems"]
    assert any(problem.startswith("diverged: ") for problem in summary["problems"])
    assert "note: the unclipped law (9)" in capsys.readouterr().out
    clipped_path = tmp_path / "clipped.json"
    assert main(["simulate", "--duration", "7", "--json", str(clipped_path)]) == 0
    assert json.loads(clipped_path.read_text())["notes"] == []
