"""The colcon workspace: valid ament_python packages that build into the `ros2 run` layout."""

from __future__ import annotations

import configparser
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("ptc_msgs_util", "ptc_controller", "ptc_baxter_sim", "ptc_trajectory", "ptc_bringup",
            "ptc_tools")
#: Executables each package installs under install/<pkg>/lib/<pkg>/ (what `ros2 run` finds).
EXECUTABLES = {
    "ptc_msgs_util": ["recorder"],
    "ptc_controller": ["pt_controller"],
    "ptc_baxter_sim": ["baxter_sim"],
    "ptc_trajectory": ["pick_and_place"],
    "ptc_bringup": ["ptc"],
    "ptc_tools": [],  # ptc bench, through ptc's ptc.commands entry point
}


@pytest.mark.parametrize("package", PACKAGES)
def test_package_is_a_valid_ament_python_package(package):
    source = ROOT / "src" / package
    manifest = ElementTree.parse(source / "package.xml").getroot()
    assert manifest.get("format") == "3"
    assert manifest.findtext("name") == package
    assert manifest.find("export/build_type").text == "ament_python"
    assert "@" in manifest.find("maintainer").get("email")
    assert manifest.findall("exec_depend"), "a package with no run dependencies declared"
    config = configparser.ConfigParser()
    config.read(source / "setup.cfg")
    assert config["install"]["install_scripts"] == f"$base/lib/{package}"
    assert (source / "resource" / package).is_file()


def test_colcon_build_installs_every_executable(tmp_path):
    colcon = Path(sys.executable).parent / "colcon"
    env = dict(os.environ, COLCON_LOG_PATH=str(tmp_path / "log"))
    result = subprocess.run(
        [str(colcon), "build", "--base-paths", str(ROOT / "src"),
         "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install")],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    for package, names in EXECUTABLES.items():
        for name in names:
            executable = tmp_path / "install" / package / "lib" / package / name
            assert executable.is_file() and os.access(executable, os.X_OK), executable
        share = tmp_path / "install" / package / "share" / package / "package.xml"
        assert share.is_file()
    ptc = tmp_path / "install" / "ptc_bringup" / "lib" / "ptc_bringup" / "ptc"
    started = subprocess.run(
        ["bash", "-c", f". {tmp_path}/install/setup.bash && {ptc} --help"],
        capture_output=True, text=True, timeout=120)
    assert started.returncode == 0, started.stderr
    assert "simulate" in started.stdout and "bench" in started.stdout  # ptc_tools adds it
    _installed_nodes_start_and_stop(tmp_path)


def _installed_nodes_start_and_stop(workspace: Path) -> None:
    """Each node, run from install/ as `ros2 run` would, comes up and exits 0 on SIGINT."""
    from ros_harness import isolated_env

    env = isolated_env()
    extra = {"recorder": f"--ros-args -p output_dir:={workspace / 'bag'}"}
    processes = {}
    for package, names in EXECUTABLES.items():
        for name in names:
            if name == "ptc":
                continue
            executable = workspace / "install" / package / "lib" / package / name
            log = open(workspace / f"{name}.log", "wb")
            processes[name] = subprocess.Popen(
                ["bash", "-c", f". {workspace}/install/setup.bash && exec {executable} "
                 f"{extra.get(name, '')}"], env=env, stdout=log, stderr=subprocess.STDOUT,
                start_new_session=True)
            log.close()
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not all(
                "]: " in (workspace / f"{name}.log").read_text() for name in processes):
            time.sleep(0.2)  # each node logs a line once it is up
        for name, process in processes.items():
            assert process.poll() is None, (workspace / f"{name}.log").read_text()
    finally:
        for process in processes.values():
            if process.poll() is None:
                os.kill(process.pid, signal.SIGINT)
        codes = {}
        for name, process in processes.items():
            try:
                codes[name] = process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(process.pid, signal.SIGKILL)
                codes[name] = process.wait()
    assert all(code == 0 for code in codes.values()), codes
