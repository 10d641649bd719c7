"""The ``loop`` object of a run's summary, from the robot's last status (pure).

What ``ptc demo --json`` and ``ptc analyze --json`` write, the loop's line, and whether the
run's controller held the arm alone (:meth:`LoopSummary.takeovers`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

from ptc_msgs_util.status import (
    CONTROLLER_STATUS,
    FOREIGN_COMMAND,
    ROBOT_STATUS,
    ControllerStatus,
    RobotLoopStatus,
)
from ptc_msgs_util.status_fields import read_lease_history


@dataclass(frozen=True)
class LoopSummary:
    """The ``loop`` object of the summaries, from the robot's last status.

    As ``ptc demo --json`` and ``ptc analyze --json`` write it.
    """

    state_rate_hz: float | None = None
    fresh_command_ratio: float | None = None
    stale_ticks: int | None = None
    missed_ticks: int | None = None
    round_trip_p50_ms: float | None = None
    round_trip_p99_ms: float | None = None
    round_trip_max_ms: float | None = None
    timeouts: int | None = None
    rejected_commands: int | None = None
    states_published: int | None = None
    unstamped_commands: int | None = None
    unmatched_commands: int | None = None
    missed_wakeups: int | None = None
    scheduling: str | None = None
    cpu_share: float | None = None
    commander: str | None = None
    commander_policy: str | None = None
    lease_holders: str | None = None
    lease_holder_gids: str | None = None
    command_publishers: str | None = None
    foreign_commanders: str | None = None
    lease_history: str | None = None
    foreign_commands: int | None = None
    controller_scheduling: str | None = None
    controller_command_gid: str | None = None
    controller_cpu_share: float | None = None

    #: Fields that are not the robot status's own.
    _DERIVED = ("foreign_commands", "controller_scheduling", "controller_command_gid",
                "controller_cpu_share")

    @classmethod
    def from_statuses(cls, statuses: Mapping[str, Mapping[str, str]]) -> LoopSummary:
        """From the last status of each reporter (status name -> key -> value)."""
        controller = ControllerStatus.parse(statuses.get(CONTROLLER_STATUS, {}))
        return cls.of(RobotLoopStatus.parse(statuses.get(ROBOT_STATUS, {})), controller)

    @classmethod
    def of(cls, robot: RobotLoopStatus,
           controller: ControllerStatus | None = None) -> LoopSummary:
        """From the robot's status (and the controller's scheduling and command GID)."""
        own = {f.name: getattr(robot, f.name) for f in dataclasses.fields(cls)
               if f.name not in cls._DERIVED}
        reported = robot.state_rate_hz is not None
        controller = controller or ControllerStatus()
        return cls(**own, foreign_commands=robot.rejections.get(FOREIGN_COMMAND, 0)
                   if reported else None, controller_scheduling=controller.scheduling,
                   controller_command_gid=controller.command_gid,
                   controller_cpu_share=controller.cpu_share)

    def to_dict(self) -> dict:
        """JSON form: the counters, and ``round_trip_ms`` {p50, p99, max}."""
        return {"state_rate_hz": self.state_rate_hz,
                "fresh_command_ratio": self.fresh_command_ratio,
                "stale_ticks": self.stale_ticks, "missed_ticks": self.missed_ticks,
                "round_trip_ms": {"p50": self.round_trip_p50_ms, "p99": self.round_trip_p99_ms,
                                  "max": self.round_trip_max_ms},
                "timeouts": self.timeouts, "rejected_commands": self.rejected_commands,
                "states_published": self.states_published,
                "unstamped_commands": self.unstamped_commands,
                "unmatched_commands": self.unmatched_commands,
                "missed_wakeups": self.missed_wakeups,
                "commander": self.commander, "commander_policy": self.commander_policy,
                "lease_holders": self.lease_holders,
                "lease_holder_gids": self.lease_holder_gids,
                "controller_command_gid": self.controller_command_gid,
                "command_publishers": self.command_publishers,
                "foreign_commands": self.foreign_commands,
                "foreign_commanders": self.foreign_commanders,
                "lease_history": read_lease_history(self.lease_history),
                "scheduling": {"robot": self.scheduling,
                               "controller": self.controller_scheduling},
                "cpu_share": {"robot": self.cpu_share,
                              "controller": self.controller_cpu_share}}

    def takeovers(self) -> list[str]:
        """One line per commander other than the run's controller that held the arm, and when.

        The run's controller is the one whose status reported ``command_gid``; every other
        publisher in the robot's ``lease_history`` took the arm from it at some moment
        (another node, or one that borrowed its name).  Empty without both figures.
        """
        own = self.controller_command_gid
        if not own or self.lease_history is None:
            return []
        return [f"{entry['node'] or 'an unnamed node'} (publisher {entry['gid']}, not the "
                f"run's controller, publisher {own}) held the arm from t = "
                f"{entry['since_s']:.3f} s" for entry in read_lease_history(self.lease_history)
                if entry["gid"] != own]

    def format(self) -> str:
        """One line of loop statistics (or why there are none)."""
        if self.state_rate_hz is None:
            return "loop: no statistics of the simulated robot in this run"

        def ms(value: float | None) -> str:
            return "n/a" if value is None or math.isnan(value) else f"{value:.2f}"

        ratio = self.fresh_command_ratio
        fresh = "n/a" if ratio is None or math.isnan(ratio) else f"{100 * ratio:.2f}%"
        return (f"loop: joint states at {self.state_rate_hz:.1f} Hz, fresh commands {fresh}, "
                f"stale ticks {self.stale_ticks}, missed ticks {self.missed_ticks}, round trip "
                f"p50 {ms(self.round_trip_p50_ms)} / p99 {ms(self.round_trip_p99_ms)} / max "
                f"{ms(self.round_trip_max_ms)} ms, timeouts {self.timeouts}"
                + (f", commands of other commanders rejected {self.foreign_commands}"
                   if self.foreign_commands else ""))
