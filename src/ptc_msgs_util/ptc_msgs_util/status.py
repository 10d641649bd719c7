"""The suite's ``/diagnostics`` contract: who reports, under which status name, which keys.

Every node publishes one ``diagnostic_msgs/DiagnosticStatus`` a second on ``/diagnostics``
(values are strings, as DiagnosticStatus has them).  This module owns the names and keys:
the nodes build their status from the dataclasses here, and everything that reads them (the
demo's progress line, the analysis of a recording, the tests) parses them back with the
same dataclasses.  A value that is missing or unreadable parses as None.  Pure: no ROS.

A status read off ``/diagnostics`` is a stranger's like any message: its values are read
within bounds and their shape checked (:mod:`ptc_msgs_util.status_fields`); the run's
``loop`` summary is :mod:`ptc_msgs_util.loop_summary`.  Every suite node's status carries
its input boundary's counts
(:class:`~ptc_msgs_util.ros.ingress.Ingress`): ``rejected_<label>`` per input and
``rejections`` (JSON: label -> kind -> count).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field

from ptc_msgs_util.baxter import (
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_SAMPLE,
)
from ptc_msgs_util.status_fields import (
    PARSERS,
    float_value,
    int_value,
    json_value,
    read_lease_history,
    rejection_counts,
    rejection_details,
    rejection_values,
    str_value,
    text_value,
    tracking_snapshot,
)

#: Status names on /diagnostics.
ROBOT_STATUS = "baxter_sim: loop"
CONTROLLER_STATUS = "pt_controller: law"
RECORDER_STATUS = "recorder"
LIVE_VIEW_STATUS = "live_view"
TRAJECTORY_STATUS = "pick_and_place"

#: The robot's rejection kind of well-formed commands from a commander not holding the lease.
FOREIGN_COMMAND = "foreign_command"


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
        commander_since_s: plant time at which the commander holding the arm took it, s.
        lease_history: every handover of the arm, in order: JSON list of ``{"node": name
            (or null), "gid": hex, "since_s": plant time}`` (:func:`lease_history`).
        rejections: per input (command, foreign_command, gripper_command, timeout, rate,
            enable, ...), what was refused; rejection_details: per input and kind.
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
    unstamped_commands: int | None = None
    unmatched_commands: int | None = None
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
    commander_since_s: float | None = None
    lease_history: str | None = None
    rejections: dict[str, int] = field(default_factory=dict)
    rejection_details: dict[str, dict[str, int]] = field(default_factory=dict)

    _DICTS = ("rejections", "rejection_details")

    def key_values(self) -> dict[str, str]:
        """The status's values, key -> string."""
        values = {f.name: text_value(getattr(self, f.name)) for f in dataclasses.fields(self)
                  if f.name not in self._DICTS}
        values.update(rejection_values(self.rejections, self.rejection_details))
        return values

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> RobotLoopStatus:
        """The status from its key -> string values (missing or unreadable: None)."""
        typed = {}
        for f in dataclasses.fields(cls):
            if f.name in cls._DICTS:
                continue
            typed[f.name] = PARSERS[f.type](values.get(f.name))
        return cls(**typed, rejections=rejection_counts(values, skip=("rejected_commands",)),
                   rejection_details=rejection_details(values))

    def handovers(self) -> list[dict]:
        """:attr:`lease_history` read back: ``{"node", "gid", "since_s"}`` per handover."""
        return read_lease_history(self.lease_history)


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
    state_source: str | None = None
    command_gid: str | None = None
    cpu_share: float | None = None
    rejections: dict[str, int] = field(default_factory=dict)
    rejection_details: dict[str, dict[str, int]] = field(default_factory=dict)

    COUNTS = ("answered", "stale_states", "future_states", "non_finite_torques", "expired",
              "missed_wakeups", "responses_held", "responses_dropped")

    def key_values(self) -> dict[str, str]:
        """The status's values, key -> string."""
        return {**{name: str(self.counts.get(name, 0)) for name in self.COUNTS},
                "state": text_value(self.state),
                "task_start_stamp_ns": text_value(self.task_start_stamp_ns),
                "compute_mean_ms": text_value(self.compute_mean_ms),
                "compute_max_ms": text_value(self.compute_max_ms),
                "tracking": json.dumps(self.tracking),
                "scheduling": text_value(self.scheduling),
                "realtime_threads": text_value(self.realtime_threads),
                "state_publishers": text_value(self.state_publishers),
                "state_source": text_value(self.state_source),
                "command_gid": text_value(self.command_gid),
                "cpu_share": text_value(self.cpu_share),
                **rejection_values(self.rejections, self.rejection_details)}

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> ControllerStatus:
        """The status from its key -> string values (missing or unreadable: None)."""
        counts = {name: int_value(values.get(name)) for name in cls.COUNTS}
        return cls(state=str_value(values.get("state")),
                   counts={k: v for k, v in counts.items() if v is not None},
                   task_start_stamp_ns=int_value(values.get("task_start_stamp_ns")),
                   compute_mean_ms=float_value(values.get("compute_mean_ms")),
                   compute_max_ms=float_value(values.get("compute_max_ms")),
                   tracking=tracking_snapshot(json_value(values.get("tracking"))),
                   scheduling=str_value(values.get("scheduling")),
                   realtime_threads=int_value(values.get("realtime_threads")),
                   state_publishers=int_value(values.get("state_publishers")),
                   state_source=str_value(values.get("state_source")),
                   command_gid=str_value(values.get("command_gid")),
                   cpu_share=float_value(values.get("cpu_share")),
                   rejections=rejection_counts(values),
                   rejection_details=rejection_details(values))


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
    rejections: dict[str, int] = field(default_factory=dict)
    rejection_details: dict[str, dict[str, int]] = field(default_factory=dict)

    PUBLISHERS_SUFFIX = " publishers"
    SOURCES = "sources"

    def key_values(self) -> dict[str, str]:
        """The status's values, key -> string."""
        return {**{topic: str(count) for topic, count in self.messages.items()},
                **{topic + self.PUBLISHERS_SUFFIX: str(count)
                   for topic, count in self.publishers.items()},
                **({} if self.sources is None else {self.SOURCES: self.sources}),
                **rejection_values(self.rejections, self.rejection_details)}

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> RecorderStatus:
        """The status from its key -> string values (unreadable counts left out)."""
        messages, publishers = {}, {}
        for key, text in values.items():
            count = int_value(text)
            if count is None or not key.startswith("/"):
                continue
            if key.endswith(cls.PUBLISHERS_SUFFIX):
                publishers[key[:-len(cls.PUBLISHERS_SUFFIX)]] = count
            else:
                messages[key] = count
        return cls(messages, publishers, str_value(values.get(cls.SOURCES)),
                   rejection_counts(values), rejection_details(values))


@dataclass(frozen=True)
class InputStatus:
    """A node's input boundary alone (``pick_and_place``: its refused parameter sets)."""

    rejections: dict[str, int] = field(default_factory=dict)
    rejection_details: dict[str, dict[str, int]] = field(default_factory=dict)

    def key_values(self) -> dict[str, str]:
        return rejection_values(self.rejections, self.rejection_details)

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> InputStatus:
        return cls(rejection_counts(values), rejection_details(values))


@dataclass(frozen=True)
class LiveViewStatus:
    """``live_view``: what the live view sent, to how many clients, and what it refused."""

    sent: int | None = None
    clients: int | None = None
    rejections: dict[str, int] = field(default_factory=dict)
    rejection_details: dict[str, dict[str, int]] = field(default_factory=dict)

    def key_values(self) -> dict[str, str]:
        return {"sent": text_value(self.sent), "clients": text_value(self.clients),
                **rejection_values(self.rejections, self.rejection_details)}

    @classmethod
    def parse(cls, values: Mapping[str, str]) -> LiveViewStatus:
        return cls(int_value(values.get("sent")), int_value(values.get("clients")),
                   rejection_counts(values), rejection_details(values))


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
