"""Test helper: build the `baxter_core_msgs` fixture package and give the environment to use it.

Baxter's messages (`baxter_core_msgs/msg/JointCommand`, `EndEffectorCommand`,
`EndEffectorState`, `AssemblyState`, `SEAJointState`) are on no package registry, so
the tests build a minimal copy of them (test/fixtures/baxter_core_msgs, an ament_cmake rosidl
package) with the venv's colcon, into a scratch directory.  That needs the ament_cmake and
rosidl generator wheels listed in requirements.in, plus cmake and a C/C++ compiler from the
machine.  It takes about 20 s here.

The venv need not be activated (tests run as `.venv/bin/python -m pytest`): the venv that runs
this module is the ROS prefix, and it is put on AMENT_PREFIX_PATH, CMAKE_PREFIX_PATH and PATH.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

#: The fixture package's source directory.
FIXTURE_DIR = Path(__file__).resolve().parent / "fixtures" / "baxter_core_msgs"

#: Variables whose values are lists of paths (empty entries are dropped from them).
_PATH_VARIABLES = ("PATH", "PYTHONPATH", "LD_LIBRARY_PATH", "AMENT_PREFIX_PATH",
                   "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH")


class FixtureBuildError(RuntimeError):
    """The fixture package did not build (the message carries colcon's output)."""


def _venv_prefix() -> Path:
    """The prefix of the Python running this module: the venv, where the ROS wheels live."""
    return Path(sys.prefix)


def _prepend(env: dict[str, str], name: str, *entries: str) -> None:
    """Put `entries` in front of the path list `env[name]`, dropping duplicates and empties."""
    existing = [part for part in env.get(name, "").split(os.pathsep) if part]
    merged = list(entries) + [part for part in existing if part not in entries]
    env[name] = os.pathsep.join(dict.fromkeys(merged))


def ros_base_environment() -> dict[str, str]:
    """os.environ plus what an activated venv with the ROS wheels would have.

    The ROS wheels find their shared libraries through LD_LIBRARY_PATH, which their
    `ros_wheels_bootstrapper` .pth sets by re-executing Python; a process started with this
    environment gets the same directories directly (the bootstrapper is not imported here:
    importing it in a process that was not bootstrapped would re-exec that process).
    """
    env = dict(os.environ)
    prefix = _venv_prefix()
    site_packages = prefix / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" \
        / "site-packages"
    libs = sorted(str(path) for path in site_packages.glob("ros_*.libs") if path.is_dir())
    _prepend(env, "PATH", str(Path(sys.executable).parent))
    _prepend(env, "AMENT_PREFIX_PATH", str(prefix))
    _prepend(env, "CMAKE_PREFIX_PATH", str(prefix))
    _prepend(env, "LD_LIBRARY_PATH", str(prefix / "lib"), *libs)
    return env


def _run(command: list[str], env: dict[str, str], cwd: Path,
         timeout_s: float) -> tuple[int, str, str]:
    """Run `command` in its own process group; on timeout kill the whole group (cmake, make).

    Returns:
        The exit code, the standard output and the standard error.
    """
    process = subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        output, errors = process.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        output, errors = process.communicate()
        raise FixtureBuildError(f"{command[0]} did not finish within {timeout_s:.0f} s:\n"
                                f"{output}\n{errors}") from None
    return process.returncode, output, errors


def build_baxter_core_msgs(workdir: Path, timeout_s: float = 300.0) -> dict[str, str]:
    """Build the fixture into `workdir` and return the environment that can use it.

    Args:
        workdir: scratch directory; colcon's build/, install/ and log/ go there.
        timeout_s: limit for the colcon build and for sourcing its setup script.

    Returns:
        A full environment (os.environ plus the ROS venv plus install/setup.bash) in which a
        subprocess of this venv's Python (sys.executable) can
        `from baxter_core_msgs.msg import JointCommand` and publish it:
        PATH, PYTHONPATH, LD_LIBRARY_PATH, AMENT_PREFIX_PATH, CMAKE_PREFIX_PATH and
        COLCON_PREFIX_PATH are set.

    Raises:
        FixtureBuildError: colcon failed or timed out (with its output), or the setup script
            could not be sourced.
    """
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    colcon = Path(sys.executable).parent / "colcon"
    if not colcon.is_file():
        raise FixtureBuildError(f"no colcon next to {sys.executable}; is the venv complete?")
    base = ros_base_environment()
    env = dict(base, COLCON_HOME=str(workdir / "colcon_home"))  # no user defaults.yaml
    env.pop("VIRTUAL_ENV", None)  # whichever venv this is, the prefix above is what counts
    command = [
        str(colcon), "--log-base", str(workdir / "log"), "build",
        "--base-paths", str(FIXTURE_DIR),
        "--build-base", str(workdir / "build"),
        "--install-base", str(workdir / "install"),
        "--event-handlers", "console_direct+", "desktop_notification-", "status-",
        "--cmake-args", "-DBUILD_TESTING=OFF", f"-DPython3_EXECUTABLE={sys.executable}",
    ]
    returncode, output, errors = _run(command, env, workdir, timeout_s)
    if returncode != 0:
        raise FixtureBuildError(f"colcon build of {FIXTURE_DIR.name} failed (exit {returncode})"
                                f" in {workdir}:\n{output}\n--- stderr:\n{errors}")

    setup = workdir / "install" / "setup.bash"
    returncode, dump, errors = _run(
        ["bash", "-c", 'source "$1" 1>&2 && env -0', "bash", str(setup)], base, workdir, timeout_s)
    if returncode != 0:
        raise FixtureBuildError(f"sourcing {setup} failed (exit {returncode}):\n{errors}")
    sourced = dict(entry.split("=", 1) for entry in dump.split("\0") if "=" in entry)
    for name in ("_", "SHLVL", "PWD", "OLDPWD"):  # bash's own: keep the caller's values
        sourced.pop(name, None)
        if name in base:
            sourced[name] = base[name]
    for name in _PATH_VARIABLES:
        if name in sourced:
            _prepend(sourced, name)  # drop empty entries ("a:" would add the cwd)
    return sourced
