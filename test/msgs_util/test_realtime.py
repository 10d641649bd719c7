"""Real-time settings of the loop processes: which cores, which policy, every thread."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from ptc_msgs_util import realtime
from ptc_msgs_util.realtime import RealtimeRequest, resolve_cpus


def test_auto_gives_the_robot_and_the_controller_a_core_each():
    assert resolve_cpus("auto", "robot", [0, 1]) == (0,)
    assert resolve_cpus("auto", "controller", [0, 1]) == (1,)
    # A 16-core machine, or a cgroup that allows only some cores: taken from the allowed set.
    assert resolve_cpus("auto", "robot", [4, 6, 9]) == (4,)
    assert resolve_cpus("AUTO", "controller", [9, 6, 4]) == (6,)


def test_auto_on_one_core_leaves_the_affinity_alone():
    assert resolve_cpus("auto", "robot", [3]) is None
    assert resolve_cpus("auto", "controller", [3]) is None


def test_explicit_cores_and_none():
    assert resolve_cpus("none", "robot", [0, 1]) is None
    assert resolve_cpus("", "robot", [0, 1]) is None
    assert resolve_cpus("1", "robot", [0, 1]) == (1,)
    assert resolve_cpus(1, "robot", [0, 1]) == (1,)  # `-p cpu_affinity:=1` is an integer
    assert resolve_cpus("3,2, 3", "controller", [0, 1, 2, 3]) == (2, 3)


@pytest.mark.parametrize("value", ["two", "1;2", ",", "1.5"])
def test_unreadable_affinity_is_an_error_that_names_the_parameter(value):
    with pytest.raises(ValueError, match="cpu_affinity"):
        resolve_cpus(value, "robot", [0, 1])


def test_a_core_outside_the_allowed_set_is_an_error():
    with pytest.raises(ValueError, match=r"cores \[7\] are not allowed"):
        resolve_cpus("1,7", "robot", [0, 1])


def test_unknown_role_and_out_of_range_priority():
    with pytest.raises(ValueError, match="role"):
        resolve_cpus("auto", "recorder", [0, 1])
    for priority in (-1, 100):
        with pytest.raises(ValueError, match="realtime_priority"):
            RealtimeRequest(priority)


def test_parameters_default_to_the_demo_settings():
    values = {spec.name: spec.default for spec in realtime.PARAMETERS}
    assert values == {"realtime_priority": realtime.DEFAULT_PRIORITY, "cpu_affinity": "auto"}


#: Run in a child: apply() from the main thread, with a thread started before and one after.
_CHILD = r"""
import json, os, sys, threading, time
from ptc_msgs_util import realtime
stop = threading.Event()
before = threading.Thread(target=stop.wait); before.start()
allowed = sorted(os.sched_getaffinity(0))
cpu = min(allowed)
outcome = realtime.apply(realtime.RealtimeRequest(int(sys.argv[1]), (cpu,)))
after = threading.Thread(target=stop.wait); after.start()
main = threading.get_native_id()
threads = {}
for tid in os.listdir("/proc/self/task"):
    tid = int(tid)
    threads[tid] = [os.sched_getscheduler(tid) == os.SCHED_FIFO,
                    sorted(os.sched_getaffinity(tid))]
fifo = realtime.realtime_threads()
at_priority = realtime.threads_at(int(sys.argv[1]))
lowered = realtime.apply(realtime.RealtimeRequest(max(int(sys.argv[1]) - 1, 0), (cpu,)),
                         [t for t in fifo if t != main])
stop.set()
print(json.dumps({"outcome": [outcome.policy, list(outcome.cpus), outcome.problems],
                  "cpu": cpu, "allowed": allowed, "main": threads.pop(main),
                  "before": threads[before.native_id], "after": threads[after.native_id],
                  "fifo": len(fifo), "at_priority": len(at_priority),
                  "at_priority_after": len(realtime.threads_at(int(sys.argv[1])))}))
"""


def _apply_in_child(priority: int) -> dict:
    result = subprocess.run([sys.executable, "-c", _CHILD, str(priority)], capture_output=True,
                            text=True, timeout=60, check=True)
    return json.loads(result.stdout)


def test_apply_sets_the_calling_thread_only():
    """The loop's thread gets the settings; the threads that were there keep theirs.

    (A thread the loop's thread starts afterwards inherits them: a node finds it with
    realtime_threads() and puts it back with demote().)
    """
    result = _apply_in_child(10)
    cpu, allowed = result["cpu"], result["allowed"]
    policy, cpus, problems = result["outcome"]
    assert result["main"][1] == [cpu] and cpus == [cpu]
    assert result["before"] == [False, allowed]  # the middleware's threads: untouched
    if problems:  # not permitted here: said so, and nothing half-applied
        assert "SCHED_FIFO priority 10 refused" in problems[0]
        assert policy == "SCHED_OTHER" and result["fifo"] == 0
        return
    assert policy == "SCHED_FIFO 10" and result["main"][0]
    assert result["after"] == [True, [cpu]]  # inherited from the loop's thread
    assert result["fifo"] == 2 and result["at_priority"] == 2
    assert result["at_priority_after"] == 1


def test_priority_zero_changes_no_policy():
    result = _apply_in_child(0)
    assert result["outcome"][0] == "SCHED_OTHER"
    assert not result["main"][0] and result["fifo"] == 0
    assert os.sched_getscheduler(0) != os.SCHED_FIFO  # the test process itself untouched


def test_the_data_receiver_is_told_from_discovery_by_its_port():
    """Fast DDS's ports: 7400 + 250 domain + 10 (discovery) / 11 (user data) + 2 id."""
    from ptc_msgs_util.ros.scheduling import is_user_data_port

    assert is_user_data_port(7411, 0) and is_user_data_port(7413, 0)
    assert not is_user_data_port(7410, 0) and not is_user_data_port(7412, 0)
    assert not is_user_data_port(7400, 0) and not is_user_data_port(7401, 0)  # multicast
    assert is_user_data_port(7400 + 250 * 42 + 11 + 2 * 7, 42)
    assert not is_user_data_port(7400 + 250 * 42 + 10 + 2 * 7, 42)
    assert not is_user_data_port(7400 + 250 * 41 + 11, 42)
