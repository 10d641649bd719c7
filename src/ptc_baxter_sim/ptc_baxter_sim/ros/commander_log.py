"""The robot's log of who holds the arm, and of commands it applies but cannot time.

``/diagnostics`` says who holds the arm now; a user writing a commander of their own reads
the log.  Each change of the lease is logged once (who, from which plant time, why: the first
valid commander, or the holder was silent for the command timeout), and so is the lease
lapsing (no command for the timeout: the robot holds position).  A valid command without a
stamp, or stamped with no state the robot sent, is applied but its round trip and freshness
cannot be measured: counted (``unstamped_commands``, ``unmatched_commands`` in the status)
and said once, with what to do.  Called at the statistics' rate (1 Hz), off the loop's
hot path: a line may come up to a second after the change it names (its plant time is
the change's).
"""

from __future__ import annotations

from ptc_baxter_sim.loop_stats import LoopStatistics
from ptc_baxter_sim.ros.commander_names import CommanderNames
from ptc_msgs_util.source_lease import SourceLease

UNSTAMPED = ("commands arrive without a stamp (header.stamp 0): they are applied, but their "
             "round trip and freshness cannot be measured (fresh 0 %); stamp each command "
             "with the header.stamp of the joint state it answers")
UNMATCHED = ("commands arrive stamped with no joint state the robot sent: they are applied, "
             "but count as stale; stamp each command with the header.stamp of the joint "
             "state it answers (not the clock)")


class CommanderLog:
    """Says each lease change and each untimed kind of command once (module docstring).

    Args:
        logger: the robot's logger.
        lease: the commander lease.
        names: the command publishers' names.
        unstamped_by_type: the command type carries no stamp (baxter_core_msgs/JointCommand):
            nothing to say about stamps.
    """

    def __init__(self, logger, lease: SourceLease, names: CommanderNames,
                 unstamped_by_type: bool) -> None:
        self._logger = logger
        self._lease = lease
        self._names = names
        self._said_history = 0
        self._lapsed_said = False
        self._said = set() if not unstamped_by_type else {UNSTAMPED, UNMATCHED}

    def say(self, now_s: float, stats: LoopStatistics) -> None:
        """Log what changed since the last call; ``now_s``: the plant's time, s."""
        lease = self._lease
        for index in range(self._said_history, len(lease.history)):
            gid, since_s = lease.history[index]
            why = ("the first valid commander" if index == 0 else
                   f"{self._names.name(lease.history[index - 1][0])} was silent for "
                   f"{lease.timeout_s:g} s (the command timeout)")
            self._logger.info(f"the arm is commanded by {self._names.name(gid)} "
                              f"(publisher {gid.hex()}) from t = {since_s:.3f} s: {why}")
            self._lapsed_said = False
        self._said_history = len(lease.history)
        if lease.holder is not None and lease.holder_at(now_s) is None:
            if not self._lapsed_said:
                self._lapsed_said = True
                self._logger.info(f"no commander holds the arm at t = {now_s:.3f} s: "
                                  f"{self._names.name(lease.holder)} has been silent for the "
                                  f"command timeout ({lease.timeout_s:g} s); another may take "
                                  "it")
        else:
            self._lapsed_said = False
        for count, text in ((stats.unstamped_commands, UNSTAMPED),
                            (stats.unmatched_commands, UNMATCHED)):
            if count and text not in self._said:
                self._said.add(text)
                holder = self._names.name(lease.holder) if lease.holder is not None else "?"
                self._logger.warn(f"{holder}'s {text} ({count} so far; counted in the "
                                  "status)")
