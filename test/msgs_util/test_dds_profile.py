"""The suite's Fast DDS profile: which file a process selects, and no shared memory.

Fast DDS's shared-memory transport waits on a cross-process spin lock that livelocked the
SCHED_FIFO loop; the suite's processes must run without it.
"""

from __future__ import annotations

import os
import time
import xml.etree.ElementTree as ElementTree

import pytest
from ros_harness import ros_args

from ptc_msgs_util.ros import dds_profile
from ptc_msgs_util.ros.dds_profile import (
    DISCOVERY_RANGE_VARIABLE,
    LOCALHOST_PROFILE_FILE,
    PROFILE_FILE,
    PROFILES_VARIABLE,
    fastdds_profiles_path,
    use_suite_dds_profile,
    user_environment,
)

NAMESPACE = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


@pytest.fixture
def environment(monkeypatch):
    for name in (PROFILES_VARIABLE, DISCOVERY_RANGE_VARIABLE, dds_profile.LOCALHOST_ONLY_VARIABLE):
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


def test_default_range_selects_the_udp_profile(environment):
    use_suite_dds_profile()
    assert os.environ[PROFILES_VARIABLE] == str(fastdds_profiles_path(PROFILE_FILE))
    assert DISCOVERY_RANGE_VARIABLE not in os.environ


@pytest.mark.parametrize("variable,value", [(DISCOVERY_RANGE_VARIABLE, "LOCALHOST"),
                                            (DISCOVERY_RANGE_VARIABLE, "localhost"),
                                            (dds_profile.LOCALHOST_ONLY_VARIABLE, "1")])
def test_localhost_is_kept_by_the_profile_and_rcl_is_told_subnet(environment, variable, value):
    environment.setenv(variable, value)
    use_suite_dds_profile()
    assert os.environ[PROFILES_VARIABLE] == str(fastdds_profiles_path(LOCALHOST_PROFILE_FILE))
    assert os.environ[DISCOVERY_RANGE_VARIABLE] == "SUBNET"
    assert dds_profile.LOCALHOST_ONLY_VARIABLE not in os.environ
    use_suite_dds_profile()  # again: the selection stays
    assert os.environ[PROFILES_VARIABLE] == str(fastdds_profiles_path(LOCALHOST_PROFILE_FILE))
    # A child gets what the user set, and chooses for itself.
    child = user_environment(os.environ)
    assert child[DISCOVERY_RANGE_VARIABLE] == "LOCALHOST" and PROFILES_VARIABLE not in child


def test_a_profile_the_user_chose_is_left_alone(environment, tmp_path):
    own = tmp_path / "mine.xml"
    environment.setenv(PROFILES_VARIABLE, str(own))
    environment.setenv(DISCOVERY_RANGE_VARIABLE, "LOCALHOST")
    use_suite_dds_profile()
    assert os.environ[PROFILES_VARIABLE] == str(own)
    assert os.environ[DISCOVERY_RANGE_VARIABLE] == "LOCALHOST"
    assert user_environment(os.environ)[PROFILES_VARIABLE] == str(own)


@pytest.mark.parametrize("name", [PROFILE_FILE, LOCALHOST_PROFILE_FILE])
def test_profiles_use_udp_only_and_a_fast_heartbeat(name):
    root = ElementTree.parse(fastdds_profiles_path(name)).getroot()
    transports = {d.findtext("f:transport_id", namespaces=NAMESPACE):
                  d.findtext("f:type", namespaces=NAMESPACE)
                  for d in root.iterfind(".//f:transport_descriptor", NAMESPACE)}
    assert set(transports.values()) == {"UDPv4"}
    participant = root.find("f:participant", NAMESPACE)
    assert participant.get("is_default_profile") == "true"
    assert participant.findtext("f:rtps/f:useBuiltinTransports", namespaces=NAMESPACE) == "false"
    used = [t.text for t in participant.iterfind("f:rtps/f:userTransports/f:transport_id",
                                                  NAMESPACE)]
    assert used and all(transports[t] == "UDPv4" for t in used)
    period = root.find("f:data_writer/f:times/f:heartbeatPeriod", NAMESPACE)
    assert int(period.findtext("f:sec", namespaces=NAMESPACE)) == 0
    assert int(period.findtext("f:nanosec", namespaces=NAMESPACE)) <= 10_000_000
    if name == LOCALHOST_PROFILE_FILE:  # nothing leaves the machine
        whitelist = [a.text for a in root.iterfind(".//f:interfaceWhiteList/f:address",
                                                    NAMESPACE)]
        assert whitelist == ["127.0.0.1"]


@pytest.mark.ros
def test_suite_nodes_run_no_shared_memory_transport(ros):
    """Under LOCALHOST (the tests' range) rmw adds shared memory; the nodes must not have it.

    Fast DDS names its transport threads dds.shm.* and dds.udp.*.
    """
    processes = {name: ros.nodes.start(name, name, *args) for name, args in (
        ("pt_controller", ()), ("baxter_sim", ros_args(wait_for_subscribers=1)))}
    deadline = time.monotonic() + 30
    threads: dict[str, set[str]] = {}
    while time.monotonic() < deadline:
        threads = {name: _thread_names(process.pid) for name, process in processes.items()}
        if all(any(t.startswith("dds.udp") for t in names) for names in threads.values()):
            break
        time.sleep(0.2)
    for name, names in threads.items():
        assert any(t.startswith("dds.udp") for t in names), (name, names)
        assert not any(t.startswith("dds.shm") for t in names), (name, names)


def _thread_names(pid: int) -> set[str]:
    names = set()
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{tid}/comm", encoding="utf-8") as comm:
                names.add(comm.read().strip())
    except (FileNotFoundError, ProcessLookupError):
        pass
    return names
