"""The values of a ``/diagnostics`` status as text, and back: bounded, shape-checked (pure).

DiagnosticStatus values are strings.  The statuses of :mod:`ptc_msgs_util.status` write
their fields with these helpers and read them back with them; a value that is missing or
unreadable reads as None.  A status read off ``/diagnostics`` is a stranger's like any
message: :func:`status_values` takes one within :data:`MAX_STATUS_VALUES` keys of at most
:data:`MAX_VALUE_CHARS` characters, and the JSON values (``tracking``, ``rejections``,
``lease_history``) are read within bounds and their shape checked.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from ptc_msgs_util.baxter import NUM_ARM_JOINTS
from ptc_msgs_util.boundary import InputRejected, bounded_json, check_count, check_text

#: Prefix of every node's per-input rejection counters (``rejected_command``, ...).
REJECTED_PREFIX = "rejected_"
#: Key of the rejection details: JSON, input label -> kind of refusal -> count.
REJECTION_DETAILS = "rejections"
#: The most statuses a DiagnosticArray, and keys a status, may carry to be read, and the
#: longest value (the recorder's per-publisher accounts are the longest the suite writes).
MAX_STATUSES = 64
MAX_STATUS_VALUES = 256
MAX_VALUE_CHARS = 65536
MAX_JSON_DEPTH = 8

def text_value(value: Any) -> str:
    return str(value)


def str_value(text: str | None) -> str | None:
    return None if text is None or text == "None" else text


def float_value(text: str | None) -> float | None:
    if text is None or text == "None":
        return None
    try:
        return float(text)
    except ValueError:
        return None


def int_value(text: str | None) -> int | None:
    number = float_value(text)
    if number is None or not math.isfinite(number) or not number.is_integer():
        return None
    return int(number)


#: How a field's string parses, by the field's annotation.
PARSERS = {"str | None": str_value, "int | None": int_value, "float | None": float_value}


def status_values(name: str, pairs: Sequence[tuple[str, str]]) -> dict[str, str]:
    """One status's key -> value, within the limits (InputRejected past them).

    ``pairs``: its ``values`` as (key, value); the count is checked before any is read.
    """
    check_text(name, MAX_VALUE_CHARS, "a status name")
    check_count(len(pairs), MAX_STATUS_VALUES, f"status {name[:40]!r}")
    values = {}
    for key, value in pairs:
        values[check_text(key, 256, "a status key")] = check_text(
            value, MAX_VALUE_CHARS, f"status value {key[:40]!r}")
    return values


def json_value(text: str | None) -> Any:
    """A status's JSON value, or None if it is missing, over the limits or not JSON."""
    if text is None:
        return None
    try:
        return bounded_json(text, MAX_VALUE_CHARS, MAX_JSON_DEPTH)
    except InputRejected:
        return None


def number_or_none(value: Any) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool)
                             and math.isfinite(value))


def tracking_snapshot(value: Any) -> dict:
    """A controller's live figures (:meth:`metrics.RunningSummary.snapshot`), if well formed.

    Per joint lists of numbers (None where a time is not reached yet), a finite window
    error; anything else gives {} (unreadable, as a missing value).
    """
    if not isinstance(value, dict):
        return {}
    errors = value.get("max_abs_error_deg")
    per_joint = [value.get("peak_abs_torque_nm"), value.get("saturated_fraction")]
    if isinstance(errors, dict):
        per_joint += [errors.get("after_zeta_T"), errors.get("after_T")]
    shaped = isinstance(errors, dict) and all(
        isinstance(row, list) and len(row) == NUM_ARM_JOINTS and all(map(number_or_none, row))
        for row in per_joint)
    window = value.get("window_max_abs_error_deg")
    samples = value.get("samples")
    if not shaped or window is None or not number_or_none(window) or \
            not isinstance(samples, int) or isinstance(samples, bool):
        return {}
    return value


def rejection_counts(values: Mapping[str, str], skip: tuple[str, ...] = ()) -> dict[str, int]:
    """``rejected_<label>`` counters of a status: label -> count (unreadable ones left out)."""
    counts = {key[len(REJECTED_PREFIX):]: int_value(text) for key, text in values.items()
              if key.startswith(REJECTED_PREFIX) and key not in skip}
    return {label: count for label, count in counts.items() if count is not None}


def rejection_values(totals: Mapping[str, int],
                     details: Mapping[str, Mapping[str, int]]) -> dict[str, str]:
    """A status's rejection keys: ``rejected_<label>`` per input, and the details."""
    return {**{REJECTED_PREFIX + label: str(count) for label, count in totals.items()},
            REJECTION_DETAILS: json.dumps(details, sort_keys=True)}


def rejection_details(values: Mapping[str, str]) -> dict[str, dict[str, int]]:
    """The ``rejections`` detail of a status: label -> kind -> count ({} if unreadable)."""
    details = json_value(values.get(REJECTION_DETAILS))
    if not isinstance(details, dict):
        return {}
    return {str(label): {str(kind): count for kind, count in kinds.items()
                         if isinstance(count, int) and not isinstance(count, bool)}
            for label, kinds in details.items() if isinstance(kinds, dict)}


def lease_history(handovers: Sequence[tuple[str | None, str, float]]) -> str:
    """The robot's ``lease_history`` value: (node or None, GID hex, since s) per handover."""
    return json.dumps([{"node": node, "gid": gid, "since_s": round(since, 6)}
                       for node, gid, since in handovers])


def read_lease_history(text: str | None) -> list[dict]:
    """The handovers of a ``lease_history`` value (well-formed entries only)."""
    entries = json_value(text)
    if not isinstance(entries, list):
        return []
    return [entry for entry in entries if isinstance(entry, dict)
            and isinstance(entry.get("gid"), str) and number_or_none(entry.get("since_s"))
            and entry.get("since_s") is not None
            and (entry.get("node") is None or isinstance(entry.get("node"), str))]
