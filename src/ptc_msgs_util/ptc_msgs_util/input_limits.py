"""The rows the nodes' limits tables share, one builder per kind of input (pure).

A node's ``LIMITS`` table (beside its ``PARAMETERS`` and ``TOPICS``) is built from these,
so that one kind of message has the same limits wherever it is read, and the values are
those the parsers use (:mod:`ptc_msgs_util.cdr`, :mod:`ptc_msgs_util.spline`,
:mod:`ptc_msgs_util.gripper`, :mod:`ptc_msgs_util.status`).  Each value is what a real
sender needs with room to spare (Baxter's own messages are named), and bounds what a
stranger's message can cost.
"""

from __future__ import annotations

from ptc_msgs_util import gripper, spline, status_fields
from ptc_msgs_util.boundary import (
    JSON_DEPTH,
    JSON_INTEGER_DIGITS,
    MAX_INTEGER_DIGITS,
    MESSAGE_BYTES,
    NAME_CHARS,
    NAMES,
    POINTS,
    SPAN_S,
    STAMP_LAG_S,
    STAMP_LEAD_S,
    STATUSES,
    TEXT_CHARS,
    VALUES,
    InputLimit,
)
from ptc_msgs_util.cdr.joint_state import (
    MAX_JOINT_NAME_CHARS,
    MAX_JOINT_NAMES,
    MAX_JOINT_STATE_BYTES,
)

#: A message of fixed size (std_msgs Float64, Bool, Empty, UInt16, a Clock): its bytes.
FIXED_MESSAGE_BYTES = 64
#: A reference message: 10 000 knots of 7 joints take ~1.7 MB.
TRAJECTORY_BYTES = 4 * 1024 * 1024
#: The controller's batched diagnostics (the live view reads them): sample_batch points.
DIAGNOSTICS_BATCH_POINTS = 1000
DIAGNOSTIC_ARRAY_BYTES = 4 * 1024 * 1024
GRIPPER_MESSAGE_BYTES = 16384


def joint_state_rows(topic: str, what: str = "a joint state",
                     max_bytes: int = MAX_JOINT_STATE_BYTES, max_names: int = MAX_JOINT_NAMES,
                     sizes: str = "Baxter's 17 joints take ~800 bytes",
                     names: str = "Baxter has 17") -> tuple[InputLimit, ...]:
    """A sensor_msgs/JointState (states, or torque commands of one: smaller limits)."""
    return (
        InputLimit(topic, MESSAGE_BYTES, max_bytes, "bytes", f"{what}: {sizes}"),
        InputLimit(topic, NAMES, max_names, "names",
                   f"names (and values per array), counted before any is read; {names}"),
        InputLimit(topic, NAME_CHARS, MAX_JOINT_NAME_CHARS, "characters",
                   "a joint name (Baxter's are up to 12)"),
    )


def stamp_lead_row(topic: str, lead_s: float, why: str) -> InputLimit:
    """How far ahead of the node's clock a stamp may be."""
    return InputLimit(topic, STAMP_LEAD_S, lead_s, "s", why)


def stamp_lag_row(topic: str, lag_s: float, why: str) -> InputLimit:
    """How far behind the node's clock a stamp may be."""
    return InputLimit(topic, STAMP_LAG_S, lag_s, "s", why)


def fixed_rows(topic: str, what: str) -> tuple[InputLimit, ...]:
    """A message of fixed size: only its bytes are bounded (its values by their ranges)."""
    return (InputLimit(topic, MESSAGE_BYTES, FIXED_MESSAGE_BYTES, "bytes", what),)


def trajectory_rows(topic: str, what: str = "a reference") -> tuple[InputLimit, ...]:
    """A trajectory_msgs/JointTrajectory reference (knots of C2 quintics)."""
    return (
        InputLimit(topic, MESSAGE_BYTES, TRAJECTORY_BYTES, "bytes",
                   f"{what}: 10 000 knots of 7 joints take ~1.7 MB"),
        InputLimit(topic, POINTS, spline.MAX_KNOTS, "points",
                   "knots, counted before any is read (the pick-and-place has 9; a planner's "
                   "100 s at 100 Hz, 10 000)"),
        InputLimit(topic, SPAN_S, spline.MAX_SPAN_S, "s",
                   "from the first knot to the last (what a drawn path samples is bounded too)"),
        InputLimit(topic, NAMES, spline.MAX_NAMES, "names", "joint names"),
    )


def gripper_event_rows(topic: str) -> tuple[InputLimit, ...]:
    """The task's gripper events (a JointTrajectory of joint right_gripper)."""
    return (
        InputLimit(topic, MESSAGE_BYTES, 65536, "bytes", "the events (a few dozen bytes each)"),
        InputLimit(topic, POINTS, gripper.MAX_EVENTS, "events",
                   "grips and releases, counted before any is read (a pick and place: 2)"),
        InputLimit(topic, SPAN_S, spline.MAX_SPAN_S, "s", "an event's time"),
    )


def gripper_json_rows(topic: str, what: str) -> tuple[InputLimit, ...]:
    """A gripper command or state (the String JSON form, or EndEffectorCommand's args)."""
    return (
        InputLimit(topic, MESSAGE_BYTES, GRIPPER_MESSAGE_BYTES, "bytes", what),
        InputLimit(topic, TEXT_CHARS, gripper.MAX_JSON_CHARS, "characters",
                   "the JSON text (baxter_interface sends a flat object of a few numbers)"),
        InputLimit(topic, JSON_DEPTH, gripper.MAX_JSON_DEPTH, "levels",
                   "JSON nesting, measured before the text is parsed"),
        InputLimit(topic, JSON_INTEGER_DIGITS, MAX_INTEGER_DIGITS, "digits",
                   "an integer's digits (int64's); a float beyond a float's range, NaN or "
                   "Infinity is refused too"),
    )


def diagnostics_rows(topic: str) -> tuple[InputLimit, ...]:
    """A diagnostic_msgs/DiagnosticArray of the suite's statuses."""
    return (
        InputLimit(topic, MESSAGE_BYTES, DIAGNOSTIC_ARRAY_BYTES, "bytes",
                   "a DiagnosticArray (the recorder's per-publisher accounts are the longest)"),
        InputLimit(topic, STATUSES, status_fields.MAX_STATUSES, "statuses", "statuses an array"),
        InputLimit(topic, VALUES, status_fields.MAX_STATUS_VALUES, "keys", "keys a status"),
        InputLimit(topic, TEXT_CHARS, status_fields.MAX_VALUE_CHARS, "characters", "a value"),
        InputLimit(topic, JSON_DEPTH, status_fields.MAX_JSON_DEPTH, "levels",
                   "a JSON value's nesting (tracking, rejections)"),
    )


def batch_rows(topic: str) -> tuple[InputLimit, ...]:
    """The controller's batched samples (JointTrajectory, one point per answered state)."""
    return (
        InputLimit(topic, MESSAGE_BYTES, DIAGNOSTIC_ARRAY_BYTES, "bytes", "a batch"),
        InputLimit(topic, POINTS, DIAGNOSTICS_BATCH_POINTS, "points",
                   "points a batch (sample_batch is at most 1000)"),
        InputLimit(topic, NAMES, 64, "names", "channel names"),
    )
