"""What a bag says about how its run was made: run info, parameters, the law's values.

The law's parameters are, per parameter: what the caller gives (``law_overrides``), the
controller's recorded parameters (``/ptc/parameters`` or ``/parameter_events``: the value at
the task start, and every later change, in ``params["law_changes"]``), ``/ptc/run_info``,
the caller's defaults (said to be assumed); ``params["law_sources"]`` says which.  The last
status of each reporter on ``/diagnostics`` is the loop's statistics.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable, Mapping
from typing import Any

from rosbags.serde import SerdeError

from ptc_msgs_util.bag.decode import Skipped
from ptc_msgs_util.bag.samples import NS_PER_S
from ptc_msgs_util.bag.source import RawBag
from ptc_msgs_util.baxter import TOPIC_DIAGNOSTICS, TOPIC_RUN_INFO
from ptc_msgs_util.errors import RecordedMessageError
from ptc_msgs_util.parameter_history import (
    TOPIC_PARAMETER_EVENTS,
    TOPIC_PARAMETERS,
    ParameterHistory,
    changes_of_event,
)
from ptc_msgs_util.status import ROBOT_STATUS

#: The law's parameters the analysis needs (T, and zeta for zeta T).
REQUIRED_LAW_PARAMETERS = ("terminal_time_s", "zeta")


def newest_usable(bag: RawBag, topic: str, use: Callable[[object], Any],
                   notes: list[str]) -> Any:
    """``use`` of the newest message of a once-published topic that it accepts (None: none).

    Another publisher on the topic (a user's tool, a left-over node) may have sent something
    else since: each unusable message is named in ``notes`` and the one before is tried.
    """
    recorded = bag.messages(topic)
    if recorded is None:
        return None
    for row in range(len(recorded.raw) - 1, -1, -1):
        try:
            return use(bag.deserialize(recorded.raw[row], recorded.msgtype))
        except (ValueError, KeyError, TypeError, struct.error, SerdeError) as error:
            notes.append(f"{topic}: message {row} unusable ({str(error).split(': ')[-1]}); "
                         "ignored")
    return None


def run_info(bag: RawBag, notes: list[str]) -> dict:
    def use(message) -> dict:
        info = json.loads(message.data)  # JSONDecodeError is a ValueError
        if not isinstance(info, dict):
            raise RecordedMessageError("not a JSON object")
        return info

    return newest_usable(bag, TOPIC_RUN_INFO, use, notes) or {}


def parameter_history(bag: RawBag, skipped: Skipped) -> ParameterHistory:
    """Every parameter value the bag recorded, on ``/ptc/parameters`` and ``/parameter_events``."""
    changes = []
    for topic in (TOPIC_PARAMETERS, TOPIC_PARAMETER_EVENTS):
        recorded = bag.messages(topic)
        if recorded is None:
            continue
        for row, raw in enumerate(recorded.raw):
            try:
                changes += changes_of_event(bag.deserialize(raw, recorded.msgtype), topic)
            except (ValueError, KeyError, TypeError, struct.error, SerdeError) as error:
                skipped.add(topic, "undecodable", 1, f"message {row} cannot be decoded ({error})")
    return ParameterHistory(changes)


def _controller_node(history: ParameterHistory, loop: dict, notes: list[str]) -> str | None:
    """The node whose parameters are the law's: the one that recorded T and zeta.

    Several (two controllers in the graph): the robot's commander if it is one of them.
    """
    candidates = history.nodes_with(REQUIRED_LAW_PARAMETERS)
    if len(candidates) <= 1:
        return candidates[0] if candidates else None
    commander = str(loop.get(ROBOT_STATUS, {}).get("commander", ""))
    chosen = next((node for node in candidates if commander.startswith(node)), candidates[0])
    notes.append(f"several nodes recorded the law's parameters ({', '.join(candidates)}); "
                 f"used {chosen}'s")
    return chosen


def law_params(info: dict, history: ParameterHistory, loop: dict, task_start_ns: int,
                law_defaults: Mapping[str, Any] | None,
                overrides: Mapping[str, tuple[Any, str]] | None, notes: list[str]) -> dict:
    """The recorded scenario with the law's parameters, where each came from, and changes.

    Per parameter, the first of: ``overrides`` (the analysis's flags, a parameter file),
    the controller node's recorded parameters (the value at the task start, and every later
    change), ``/ptc/run_info``'s scenario, ``law_defaults`` (said to be assumed).

    Returns:
        The scenario dict with ``law`` (name -> value at the task start), ``law_sources``
        (name -> where it came from) and ``law_changes`` (``time_s``, ``name``, ``value``,
        ``source`` of each recorded change after the task start, in time order).
    """
    params = dict(info.get("scenario") or {})
    run_info_law = dict(params.get("law") or {})
    if "schedule" in run_info_law:  # bags written before the law was named by its parameters
        run_info_law.setdefault("gain_schedule", run_info_law.pop("schedule"))
    overrides = dict(overrides or {})
    names = list(dict.fromkeys([*REQUIRED_LAW_PARAMETERS, *(law_defaults or {}), *overrides]))
    node = _controller_node(history, loop, notes)
    law: dict[str, Any] = {}
    sources: dict[str, str] = {}
    changes: list[dict] = []
    for name in names:
        recorded = history.at(node, name, task_start_ns) if node is not None else None
        if name in overrides:
            law[name], sources[name] = overrides[name]
            if recorded is not None and recorded.value != law[name]:
                notes.append(f"{name} = {law[name]!r} from {sources[name]} overrides the "
                             f"recorded {recorded.value!r} ({recorded.topic}, {node})")
        elif recorded is not None:
            law[name], sources[name] = recorded.value, f"{recorded.topic} ({node})"
            changes += [{"time_s": (change.stamp_ns - task_start_ns) / NS_PER_S, "name": name,
                         "value": change.value, "source": f"{change.topic} ({node})"}
                        for change in history.changes_after(node, name, task_start_ns)]
        elif name in run_info_law:
            law[name], sources[name] = run_info_law[name], TOPIC_RUN_INFO
        elif law_defaults is not None and name in law_defaults:
            law[name] = law_defaults[name]
            sources[name] = "assumed: the controller's default"
            notes.append(f"the bag does not record the law's {name}; assumed the controller's "
                         f"default {law[name]}")
        elif name in REQUIRED_LAW_PARAMETERS:
            notes.append(f"the bag does not record the law's {name}")
    for change in sorted(changes, key=lambda change: change["time_s"]):
        notes.append(f"the law's {change['name']} changed to {change['value']!r} at t = "
                     f"{change['time_s']:.3f} s ({change['source']})")
    params["law"] = {**run_info_law, **law}
    params["law_sources"] = sources
    params["law_changes"] = sorted(changes, key=lambda change: change["time_s"])
    return params


def loop_statistics(bag: RawBag) -> dict:
    """The last status of each reporter on ``/diagnostics``.

    The robot's loop statistics, the controller's counts, the recorder's: status name ->
    level, message, key/values.
    """
    recorded = bag.messages(TOPIC_DIAGNOSTICS)
    if recorded is None:
        return {}
    latest: dict = {}
    for raw in recorded.raw:
        for status in bag.deserialize(raw, recorded.msgtype).status:
            latest[status.name] = {"level": int(status.level), "message": status.message,
                                   **{pair.key: pair.value for pair in status.values}}
    return latest
