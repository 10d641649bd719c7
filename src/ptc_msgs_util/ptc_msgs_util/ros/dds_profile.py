"""Selecting the suite's Fast DDS profile before a process starts ROS.

Every suite node (and ``ptc demo``, the benchmarks and the tests) selects
``config/fastdds_profiles.xml`` unless the user has chosen a profile file: UDP only, no
shared memory, and a 10 ms reliable heartbeat (the file says why).

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` needs care: rmw_fastrtps 8.4 (Jazzy) answers it by
replacing the profile's transports with shared memory + UDP.  The suite then selects
``config/fastdds_localhost_profiles.xml``, which keeps discovery and data on this machine by
itself (UDP on the loopback interface, unicast discovery to 127.0.0.1), and tells rcl
``SUBNET`` so that rmw leaves the profile as it is.  What the user asked for still holds:
nothing leaves the machine, and every participant on it discovers the nodes.
"""

from __future__ import annotations

import os
from pathlib import Path

PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"
DISCOVERY_RANGE_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
LOCALHOST_ONLY_VARIABLE = "ROS_LOCALHOST_ONLY"  # deprecated in Jazzy; means LOCALHOST
PROFILE_FILE = "fastdds_profiles.xml"
LOCALHOST_PROFILE_FILE = "fastdds_localhost_profiles.xml"


def fastdds_profiles_path(name: str = PROFILE_FILE) -> Path:
    """A profile file of the suite (installed share directory, else the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory("ptc_msgs_util")) / "config" / name
        if installed.is_file():
            return installed
    except (ImportError, LookupError, ValueError, OSError):  # not in an ament environment
        pass
    return Path(__file__).resolve().parents[2] / "config" / name


def _suite_profiles() -> tuple[str, str]:
    """The paths of the suite's two profiles: the default one, the LOCALHOST one."""
    return str(fastdds_profiles_path()), str(fastdds_profiles_path(LOCALHOST_PROFILE_FILE))


def wants_localhost(env: dict) -> bool:
    """Whether ``env`` keeps ROS discovery on this machine."""
    return (env.get(DISCOVERY_RANGE_VARIABLE, "").upper() == "LOCALHOST"
            or env.get(LOCALHOST_ONLY_VARIABLE) == "1")


def use_suite_dds_profile() -> None:
    """Select the suite's Fast DDS profile for this process, before it initialises ROS.

    A profile file the user chose is left alone (and with it rmw's own handling of
    LOCALHOST).  Calling it again keeps the selection.
    """
    env = os.environ
    chosen = env.get(PROFILES_VARIABLE)
    default, localhost = _suite_profiles()
    if chosen and chosen not in (default, localhost):
        return
    if wants_localhost(env) or chosen == localhost:
        env[PROFILES_VARIABLE] = localhost
        env[DISCOVERY_RANGE_VARIABLE] = "SUBNET"  # the profile itself keeps discovery local
        env.pop(LOCALHOST_ONLY_VARIABLE, None)
    else:
        env[PROFILES_VARIABLE] = default


def user_environment(env: dict) -> dict:
    """``env`` as the user set it, for a child process: this module's selection undone.

    Children choose their own profile (suite nodes) or keep Fast DDS's defaults (anything
    else, as a user's own tools would).
    """
    child = dict(env)
    chosen = child.get(PROFILES_VARIABLE)
    default, localhost = _suite_profiles()
    if chosen == localhost:
        child[DISCOVERY_RANGE_VARIABLE] = "LOCALHOST"
    if chosen in (default, localhost):
        del child[PROFILES_VARIABLE]
    return child
