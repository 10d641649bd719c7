"""One source at a time (pure): the lease on the robot's commands and the controller's states."""

from __future__ import annotations

import pytest

from ptc_msgs_util.source_lease import MAX_COUNTED_SENDERS, MAX_HISTORY, OTHERS, SourceLease

TIMEOUT_S = 0.2


def test_the_first_commander_holds_and_the_others_are_rejected_and_counted():
    lease = SourceLease(TIMEOUT_S)
    assert lease.offer("controller", 0.000)
    assert not lease.offer("intruder", 0.001)
    assert lease.offer("controller", 0.002)
    assert not lease.offer("intruder", 0.003)
    assert not lease.offer("other", 0.004)
    assert lease.holder == "controller"
    assert lease.rejected == {"intruder": 2, "other": 1}
    assert lease.rejected_total == 3
    assert lease.handovers == 1


def test_a_busy_intruder_never_takes_the_lease_while_the_holder_speaks():
    lease = SourceLease(TIMEOUT_S)
    applied = {"controller": 0, "intruder": 0}
    for tick in range(2000):  # 2 s: the holder at 1 kHz, the intruder at 4 kHz
        now = tick * 1e-3
        applied["controller"] += lease.offer("controller", now)
        for k in range(4):
            applied["intruder"] += lease.offer("intruder", now + k * 2.5e-4)
    assert applied == {"controller": 2000, "intruder": 0}


def test_the_lease_is_free_once_the_holder_was_silent_for_the_timeout():
    lease = SourceLease(TIMEOUT_S)
    assert lease.offer("controller", 1.0)
    assert not lease.offer("intruder", 1.0 + TIMEOUT_S - 1e-3)  # just within the timeout
    assert lease.holder_at(1.0 + TIMEOUT_S - 1e-3) == "controller"
    assert lease.holder_at(1.0 + TIMEOUT_S + 1e-6) is None
    assert lease.offer("intruder", 1.0 + TIMEOUT_S + 1e-6)  # silent for the timeout: handed
    assert not lease.offer("controller", 1.0 + TIMEOUT_S + 1e-3)
    assert lease.holder == "intruder"
    assert lease.handovers == 2


def test_the_holder_resuming_after_silence_is_no_handover():
    lease = SourceLease(TIMEOUT_S)
    lease.offer("controller", 0.0)
    assert lease.offer("controller", 5.0)
    assert lease.handovers == 1


def test_the_lease_follows_the_command_timeout():
    lease = SourceLease(TIMEOUT_S)
    lease.offer("controller", 0.0)
    lease.set_timeout(2.0)
    assert not lease.offer("intruder", 1.0)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="lease timeout"):
            lease.set_timeout(bad)
    assert lease.timeout_s == 2.0


def test_disabled_applies_every_command_like_the_real_robot():
    lease = SourceLease(TIMEOUT_S, enabled=False)
    assert lease.offer("controller", 0.0)
    assert lease.offer("intruder", 0.001)
    assert lease.rejected == {}




def test_a_required_name_refuses_others_from_the_first_message_and_a_second_of_its_name():
    lease = SourceLease(TIMEOUT_S, required="/baxter_sim")
    assert not lease.offer("stranger", 0.0, "/someone")  # first, but not the named node
    assert not lease.offer("unnamed", 0.0, None)  # the graph has not named it yet
    assert lease.offer("robot", 0.001, "/baxter_sim")
    assert not lease.offer("impostor", 0.002, "/baxter_sim")  # same name, second source
    assert lease.holder == "robot" and lease.since_s == 0.001
    assert lease.offer("impostor", 0.002 + TIMEOUT_S, "/baxter_sim")  # the holder went quiet
    assert lease.history == [("robot", 0.001), ("impostor", 0.002 + TIMEOUT_S)]
    assert lease.since_s == 0.002 + TIMEOUT_S


def test_the_history_and_the_counts_stay_bounded_under_a_flood_of_senders():
    lease = SourceLease(1e-3)
    for k in range(3 * MAX_HISTORY):  # a new sender every 2 ms: each takes the lease
        lease.offer(f"sender {k}", k * 2e-3)
    assert len(lease.history) == MAX_HISTORY and lease.handovers == 3 * MAX_HISTORY
    assert lease.since_s == (3 * MAX_HISTORY - 1) * 2e-3  # still the newest handover's time
    lease = SourceLease(10.0)
    lease.offer("holder", 0.0)
    for k in range(2 * MAX_COUNTED_SENDERS):
        lease.offer(f"intruder {k}", 1e-6 * k)
    assert len(lease.rejected) == MAX_COUNTED_SENDERS + 1
    assert lease.rejected[OTHERS] == MAX_COUNTED_SENDERS
    assert lease.rejected_total == 2 * MAX_COUNTED_SENDERS
