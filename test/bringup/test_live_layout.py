"""The Foxglove layout of ``ptc demo --live``: installed, and plotting fields the view sends."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ptc_msgs_util import baxter
from ptc_msgs_util.live_scene import controller_message, torque_message

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / "src" / "ptc_bringup" / "config" / "foxglove_layout.json"


def _field(message: dict, path: str):
    for key in path.split("."):
        message = message[key]
    return message


def test_the_layout_is_installed_with_the_package():
    setup = (ROOT / "src" / "ptc_bringup" / "setup.py").read_text()
    assert 'glob("config/*.json")' in setup
    assert json.loads(LAYOUT.read_text())["layout"]


def test_the_layout_shows_the_arm_in_base_and_plots_what_the_live_view_sends():
    from ptc_msgs_util.ros.live_view import CHANNELS

    layout = json.loads(LAYOUT.read_text())
    panels = layout["configById"]
    three_d = next(config for key, config in panels.items() if key.startswith("3D!"))
    assert three_d["followTf"] == "base"
    urdf = next(layer for layer in three_d["layers"].values()
                if layer["layerId"] == "foxglove.Urdf")
    assert urdf["topic"] == baxter.TOPIC_ROBOT_DESCRIPTION in CHANNELS
    arm = list(baxter.RIGHT_ARM_JOINTS)
    samples = {
        "/ptc/live/controller": controller_message(
            0, baxter.CONTROLLER_DIAGNOSTIC_CHANNELS,
            np.zeros(len(baxter.CONTROLLER_DIAGNOSTIC_CHANNELS))),
        "/ptc/live/torques": torque_message(0, arm, np.zeros(len(arm)))}
    plotted = []
    for key, config in panels.items():
        if key.startswith("Plot!"):
            for path in config["paths"]:
                topic, field = path["value"].split(".", 1)
                assert topic in CHANNELS, path
                _field(samples[topic], field)  # a field the message has
                plotted.append(path["value"])
    for joint in arm:
        assert f"/ptc/live/controller.error_deg.{joint}" in plotted
        assert f"/ptc/live/torques.torque.{joint}" in plotted
    assert "/ptc/live/controller.mu1" in plotted
    limits = {_field(samples["/ptc/live/torques"], v.split(".", 1)[1])
              for v in plotted if "limit" in v}
    assert limits == {50.0, -50.0, 15.0, -15.0}
