"""The suite's ``/diagnostics`` contract: who reports, under which status name, which keys.

Every node publishes one ``diagnostic_msgs/DiagnosticStatus`` a second on ``/diagnostics``
(values are strings, as DiagnosticStatus has them).  This module owns the names and keys:
the nodes build their status from the dataclasses here, and everything that reads them (the
demo's progress line, the analysis of a recording, the tests) parses them back with the
same dataclasses.  A value that is missing or unreadable parses as None.  Pure: no ROS.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ptc_msgs_util.baxter import (
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_SAMPLE,
)

#: Status names on /diagnostics.
ROBOT_STATUS = "baxter_sim: loop"
CONTROLLER_STATUS = "pt_controller: law"
RECORDER_STATUS = "recorder"

#: Prefix of the robot's per-kind rejection counters (``rejected_command``, ...).
REJECTED_PREFIX = "rejected_"
#: The robot's rejection kind of well-formed commands from a commander not holding the lease.
FOREIGN_COMMAND = "foreign_command"


def _text(value: Any) -> str:
    return str(value)


def _str(text: str | None) -> str | None:
    return None if text is None or text == "None" else text


def _float(text: str | None) -> float | None:
    if text is None or text == "None":
        return None
    try:
        return float(text)
    except ValueError:
        return None


def _int(text: str | None) -> int | None:
    number = _float(text)
    if number is None or not math.isfinite(number) or not number.is_integer():
        return None
    return int(number)


#: How a field's string parses, by the field's annotation.
_PARSERS = {"str | None": _str, "int | None": _int, "float | None": _float}


@dataclass(frozen=True)
class RobotLoopStatus:
    """``baxter_sim: loop``: the simulated robot's loop statistics (see ``loop_stats``).

    Attributes:
        state_rate_hz: rate of the joint states published.
        fresh_command_ratio: ticks whose applied command answered the newest state.
        fresh_ticks, stale_ticks: the ticks counted once the loop closed.
        missed_ticks: ticks that started more than a period late (or lock-step waits that
            timed out).
        round_trip_p50_ms, round_trip_p99_ms, round_trip_max_ms: state published to its
            answer received.
        round_trips: answers timed.
        timeouts: command timeouts (the arm left torque mode).
        rejected_commands: commands not applied.
        states_published: joint states published (a recording compares its count with it).
        mode: torque, hold or disabled.
        gravity_compensation: active or suppressed.
        plant_time_s: simulated time.
        limit_hits: joint-stop contacts of the plant.
        missed_wakeups: commands a poll found that no wait had reported (lock-step; in
            real time the robot takes what arrived at every tick and waits for nothing).
        empty_wakeups: waits that returned early with nothing to take (each then blocks a
            little: a real-time loop never spins).
        responses_held, responses_dropped: service responses that waited for the graph to
            list their client's reader, and those dropped because it never did (sending
            would have stopped the loop 100 ms: :mod:`ptc_msgs_util.ros.known_clients`).
        scheduling: what the loop thread runs with (``SCHED_FIFO 50, cpus [1]``).
        realtime_threads: threads of the process at the loop's real-time priority (the
            loop's and its data receiver; the middleware's other threads one below).
        cpu_share: cores the process used (all threads) over the last status period.
        commander: the node holding the commander lease (``none``; ``off`` without a lease).
        commander_policy: who may hold it: a node name (the ``commander`` parameter),
            ``first`` (the first valid commander) or ``off``.
        lease_holders: every commander that held the arm, in order, comma-separated.
        lease_holder_gids: their publisher GIDs (hex), in the same order.
        command_publishers: the nodes publishing on the command topic, comma-separated.
        foreign_commanders: whose commands were rejected for the lease, how many
            (``/node: 510``, comma-separated, most first).
        rejections: per kind of input (command, foreign_command, timeout, rate), what was
            rejected.
    """

    state_rate_hz: float | None = None
    fresh_command_ratio: float | None = None
    fresh_ticks: int | None = None
    stale_ticks: int | None = None
    missed_ticks: int | None = None
    round_trips: int | None = None
    timeouts: int | None = None
    rejected_commands: int | None = None
    states_published: int | None = None
    round_trip_p50_ms: float | None = None
    round_trip_p99_ms: float | None = None
    round_trip_max_ms: float | None = None
    mode: str | None = None
    gravity_compensation: str | None = None
    plant_time_s: float | None = None
    limit_hits: int | None = None
    missed_wakeups: int | None = None
    empty_wakeups: int | None = None
    responses_held: int | None = None
    responses_dropped: int | None = None
    scheduling: str | None = None
    realtime_threads: int | None = None
    cpu_share: float | None = None
    commander: str | None = None
    commander_policy: str | None = None
    lease_holders: str | None = None
    lease_holder_gids: str | None = None
    command_publishers: str | None = None
    foreign_commanders: str | None = None
    rejections: dict[str, int] = field(default_factory=dict)

    def key_values(self) -> dict[str, str]:
        """The status's values, key -> string."""
        values = {f.name: _text(getattr(self, f.name)) for f in dataclasses.fields(self)
                  if f.name != "rejections"}
        values.update({REJECTED_PREFIX + kind: str(count)
                       for kind, count in self.rejections.items()})
        return values

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> RobotLoopStatus:
        """The status from its key -> string values (missing or unreadable: None)."""
        typed = {}
        for f in dataclasses.fields(cls):
            if f.name == "rejections":
                continue
            typed[f.name] = _PARSERS[f.type](values.get(f.name))
        rejections = {key[len(REJECTED_PREFIX):]: _int(text) for key, text in values.items()
                      if key.startswith(REJECTED_PREFIX) and key != "rejected_commands"}
        return cls(**typed, rejections={k: v for k, v in rejections.items() if v is not None})


@dataclass(frozen=True)
class ControllerStatus:
    """``pt_controller: law``: what the controller did.

    Attributes:
        state: waiting, commanding or stopped.
        counts: answered, rejected_states, stale_states, rejected_references,
            non_finite_torques, expired, missed_wakeups (states a wait did not report and a
            poll found: :meth:`HotSubscriptions.poll`), responses_held, responses_dropped
            (as the robot's).
        task_start_stamp_ns: stamp of the state at t = 0 (None before the task started).
        compute_mean_ms, compute_max_ms: state in to command out.
        tracking: the live per-joint figures (:meth:`metrics.RunningSummary.snapshot`).
        scheduling: what the controller's loop thread runs with (``SCHED_FIFO 50, cpus [0]``).
        realtime_threads: threads of the process at real-time priority (the loop's and its
            data receiver).
        command_gid: its command publisher's GID (hex): whether it held the arm is the
            robot's ``lease_holder_gids``.
        cpu_share: cores the process used (all threads) over the last status period.
        state_publishers: publishers of /robot/joint_states its subscription has matched
            (its own side of the match: the robot waits for it, see ``baxter_sim``).
    """

    state: str | None = None
    counts: dict[str, int] = field(default_factory=dict)
    task_start_stamp_ns: int | None = None
    compute_mean_ms: float | None = None
    compute_max_ms: float | None = None
    tracking: dict = field(default_factory=dict)
    scheduling: str | None = None
    realtime_threads: int | None = None
    state_publishers: int | None = None
    command_gid: str | None = None
    cpu_share: float | None = None

    COUNTS = ("answered", "rejected_states", "stale_states", "rejected_references",
              "non_finite_torques", "expired", "missed_wakeups", "responses_held",
              "responses_dropped")

    def key_values(self) -> dict[str, str]:
        """The status's values, key -> string."""
        return {**{name: str(self.counts.get(name, 0)) for name in self.COUNTS},
                "state": _text(self.state),
                "task_start_stamp_ns": _text(self.task_start_stamp_ns),
                "compute_mean_ms": _text(self.compute_mean_ms),
                "compute_max_ms": _text(self.compute_max_ms),
                "tracking": json.dumps(self.tracking),
                "scheduling": _text(self.scheduling),
                "realtime_threads": _text(self.realtime_threads),
                "state_publishers": _text(self.state_publishers),
                "command_gid": _text(self.command_gid),
                "cpu_share": _text(self.cpu_share)}

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> ControllerStatus:
        """The status from its key -> string values (missing or unreadable: None)."""
        try:
            tracking = json.loads(values.get("tracking") or "{}")
        except json.JSONDecodeError:
            tracking = {}
        counts = {name: _int(values.get(name)) for name in cls.COUNTS}
        return cls(state=_str(values.get("state")),
                   counts={k: v for k, v in counts.items() if v is not None},
                   task_start_stamp_ns=_int(values.get("task_start_stamp_ns")),
                   compute_mean_ms=_float(values.get("compute_mean_ms")),
                   compute_max_ms=_float(values.get("compute_max_ms")),
                   tracking=tracking if isinstance(tracking, dict) else {},
                   scheduling=_str(values.get("scheduling")),
                   realtime_threads=_int(values.get("realtime_threads")),
                   state_publishers=_int(values.get("state_publishers")),
                   command_gid=_str(values.get("command_gid")),
                   cpu_share=_float(values.get("cpu_share")))


@dataclass(frozen=True)
class RecorderStatus:
    """``recorder``: per topic, the messages recorded and the publishers matched.

    Keys: the topic (messages), the topic followed by ``PUBLISHERS_SUFFIX``, and ``sources``:
    per topic and publisher what was recorded and lost
    (:class:`~ptc_msgs_util.recording_sources.RecordingSources` as JSON).
    """

    messages: dict[str, int] = field(default_factory=dict)
    publishers: dict[str, int] = field(default_factory=dict)
    sources: str | None = None

    PUBLISHERS_SUFFIX = " publishers"
    SOURCES = "sources"

    def key_values(self) -> dict[str, str]:
        """The status's values, key -> string."""
        return {**{topic: str(count) for topic, count in self.messages.items()},
                **{topic + self.PUBLISHERS_SUFFIX: str(count)
                   for topic, count in self.publishers.items()},
                **({} if self.sources is None else {self.SOURCES: self.sources})}

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> RecorderStatus:
        """The status from its key -> string values (unreadable counts left out)."""
        messages, publishers = {}, {}
        for key, text in values.items():
            count = _int(text)
            if count is None or not key.startswith("/"):
                continue
            if key.endswith(cls.PUBLISHERS_SUFFIX):
                publishers[key[:-len(cls.PUBLISHERS_SUFFIX)]] = count
            else:
                messages[key] = count
        return cls(messages, publishers, _str(values.get(cls.SOURCES)))


def readers_matched_states(statuses: Mapping[str, Mapping[str, str]]) -> dict[str, bool]:
    """Per suite reader that reports it, whether it has matched a joint-state publisher.

    The readers' own side of the match (the controller's ``state_publishers``, the
    recorder's ``/robot/joint_states publishers``): a DDS writer can count a reader as
    matched while the reader has not matched the writer yet and drops its samples.
    """
    matched = {}
    if CONTROLLER_STATUS in statuses:
        count = ControllerStatus.parse(statuses[CONTROLLER_STATUS]).state_publishers
        matched[CONTROLLER_STATUS] = bool(count)
    if RECORDER_STATUS in statuses:
        count = RecorderStatus.parse(statuses[RECORDER_STATUS]).publishers.get(
            TOPIC_JOINT_STATES, 0)
        matched[RECORDER_STATUS] = count > 0
    return matched


#: Whose final count (status name, key) says how many messages a topic got: a recording
#: that holds it can count what it lost as published minus recorded.
PUBLISHED_COUNTS: dict[str, tuple[str, str]] = {
    TOPIC_JOINT_STATES: (ROBOT_STATUS, "states_published"),
    TOPIC_JOINT_COMMAND: (CONTROLLER_STATUS, "answered"),
    TOPIC_REFERENCE_SAMPLE: (CONTROLLER_STATUS, "answered"),
    TOPIC_CONTROLLER_DIAGNOSTICS: (CONTROLLER_STATUS, "answered"),
}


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
    missed_wakeups: int | None = None
    scheduling: str | None = None
    cpu_share: float | None = None
    commander: str | None = None
    commander_policy: str | None = None
    lease_holders: str | None = None
    lease_holder_gids: str | None = None
    command_publishers: str | None = None
    foreign_commanders: str | None = None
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
                "missed_wakeups": self.missed_wakeups,
                "commander": self.commander, "commander_policy": self.commander_policy,
                "lease_holders": self.lease_holders,
                "lease_holder_gids": self.lease_holder_gids,
                "controller_command_gid": self.controller_command_gid,
                "command_publishers": self.command_publishers,
                "foreign_commands": self.foreign_commands,
                "foreign_commanders": self.foreign_commanders,
                "scheduling": {"robot": self.scheduling,
                               "controller": self.controller_scheduling},
                "cpu_share": {"robot": self.cpu_share,
                              "controller": self.controller_cpu_share}}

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
