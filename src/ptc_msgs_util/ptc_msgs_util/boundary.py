"""A node's input boundary, pure: what it refuses, within which limits, and bounded readers.

Every message a node takes is a stranger's.  Each callback (through
:mod:`ptc_msgs_util.ros.ingress`) parses and checks its message, within the limits of the
node's table, and only then hands over a typed value; whatever is wrong raises
:class:`InputRejected` (or one of its kinds: :class:`~ptc_msgs_util.cdr.CdrError`,
:class:`~ptc_msgs_util.joint_map.JointMapError`,
:class:`~ptc_msgs_util.gripper.GripperCommandError`), whose ``kind`` names the check.

The readers here bound their work before they allocate: a size, a count, a span or a
nesting depth in the message is compared with its limit first, in time linear in a size
that is itself capped (:func:`bounded_json` measures the nesting of a text of at most
``max_chars`` characters before it parses it, :func:`check_names` counts before it looks at
a name).

A node's limits are data: one table per node (:class:`InputLimit` rows, per topic), beside
its parameter and topic tables, generated into its page under ``docs/nodes/``.
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ptc_msgs_util.errors import MsgsUtilError

NANOSECONDS = 1_000_000_000


class InputRejected(MsgsUtilError, ValueError):
    """A message refused at a node's boundary; ``kind`` names the check it failed.

    Kinds: ``too_large`` (a size, count, span or depth over its limit), ``malformed`` (not
    the message it claims to be), ``invalid`` (well formed, but a value the node cannot
    use), ``out_of_range`` (a value outside the range the robot documents),
    ``stamp_ahead`` (stamped ahead of the node's clock), ``source`` (not from the node
    that matters), ``second_source`` (another publisher of that node holds the input).
    """

    kind = "invalid"
    #: The input the refusal is counted under, if not the one it arrived on (a command
    #: refused for its sender counts as ``foreign_command``); None: that one.
    label: str | None = None

    def __init__(self, reason: str, kind: str | None = None, label: str | None = None) -> None:
        super().__init__(reason)
        if kind is not None:
            self.kind = kind
        if label is not None:
            self.label = label



class SourceNotYetNamed(InputRejected):
    """A message whose publisher the graph has not named yet: a ``source`` refusal.

    Unlike a sender named otherwise, it may still be the right one: a node's name reaches
    the others on its own discovery topic, after the endpoints have matched.  A latched
    input keeps such a message instead (:class:`~ptc_msgs_util.ros.ingress.HeldUntilNamed`).
    """

    kind = "source"


@dataclass(frozen=True)
class InputLimit:
    """One row of a node's limits table: the most it accepts of one thing on one topic.

    Attributes:
        topic: the topic (or service, or ``parameters``) the limit applies to.
        name: what is limited (:data:`MESSAGE_BYTES`, :data:`NAMES`, ...).
        value: the limit (inclusive).
        unit: its unit.
        description: why this value (what a real sender needs, what it protects).
    """

    topic: str
    name: str
    value: float
    unit: str
    description: str


#: Names of the limits the suite's tables use.
MESSAGE_BYTES = "message_bytes"
NAMES = "names"
NAME_CHARS = "name_chars"
TEXT_CHARS = "text_chars"
JSON_DEPTH = "json_depth"
POINTS = "points"
SPAN_S = "span_s"
STAMP_LEAD_S = "stamp_lead_s"
STAMP_LAG_S = "stamp_lag_s"
JSON_INTEGER_DIGITS = "json_integer_digits"
STATUSES = "statuses"
VALUES = "values"


class Limits:
    """A node's limits table, looked up by topic: ``limits.of(topic)[NAMES]``."""

    def __init__(self, table: Iterable[InputLimit]) -> None:
        self.table = tuple(table)
        self._by_topic: dict[str, dict[str, float]] = {}
        for row in self.table:
            self._by_topic.setdefault(row.topic, {})[row.name] = row.value

    def of(self, topic: str) -> Mapping[str, float]:
        """The limits of ``topic`` (KeyError: the node has none for it)."""
        return self._by_topic[topic]

    @property
    def topics(self) -> tuple[str, ...]:
        return tuple(self._by_topic)


def check_size(size: int, limit: float, what: str) -> None:
    """Refuse ``what`` of ``size`` bytes (or elements) over ``limit``."""
    if size > limit:
        raise InputRejected(f"{what}: {size} bytes, over the limit of {int(limit)}", "too_large")


def check_count(count: int, limit: float, what: str) -> None:
    """Refuse a list ``what`` of ``count`` entries over ``limit``."""
    if count > limit:
        raise InputRejected(f"{what}: {count} entries, over the limit of {int(limit)}",
                            "too_large")


def check_text(value: Any, max_chars: float, what: str) -> str:
    """``value`` if it is a string of at most ``max_chars`` characters."""
    if not isinstance(value, str):
        raise InputRejected(f"{what} must be a string, got {type(value).__name__}", "malformed")
    if len(value) > max_chars:
        raise InputRejected(f"{what}: {len(value)} characters, over the limit of "
                            f"{int(max_chars)}", "too_large")
    return value


def check_names(names: Sequence[str], max_count: float, max_chars: float,
                what: str = "names") -> tuple[str, ...]:
    """The names as a tuple: at most ``max_count``, each at most ``max_chars``, no repeats.

    The count is checked before any name is looked at; duplicates are found in one pass.
    """
    check_count(len(names), max_count, what)
    result = tuple(names)
    for name in result:
        check_text(name, max_chars, f"a name of {what}")
    if len(set(result)) != len(result):
        repeated = sorted(name for name, count in Counter(result).items() if count > 1)
        raise InputRejected(f"{what}: duplicate names {_shown(repeated)}", "invalid")
    return result


def _shown(items: Sequence[str], most: int = 5) -> str:
    """A list for a message, cut to ``most`` items (a stranger's list may be long)."""
    shown = [item[:40] for item in items[:most]]
    return f"{shown}{f' and {len(items) - most} more' if len(items) > most else ''}"


def finite(value: Any, what: str) -> float:
    """``value`` as a finite float (a bool, a string, NaN or an infinity refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputRejected(f"{what} must be a number, got {type(value).__name__}", "malformed")
    try:
        number = float(value)
    except OverflowError:
        raise InputRejected(f"{what} is too large for a float", "out_of_range") from None
    if not math.isfinite(number):
        raise InputRejected(f"{what} must be finite, got {number}", "invalid")
    return number


def within(value: float, low: float, high: float, what: str, unit: str = "") -> float:
    """``value`` (finite) if ``low <= value <= high``; else an ``out_of_range`` refusal."""
    number = finite(value, what)
    if not low <= number <= high:
        raise InputRejected(f"{what} {number:g}{unit} is outside [{low:g}, {high:g}]{unit}",
                            "out_of_range")
    return number


def duration_ns(sec: int, nanosec: int, what: str) -> int:
    """A builtin_interfaces Duration (or Time) as ns; nanosec must be below 1e9."""
    if not 0 <= nanosec < NANOSECONDS:
        raise InputRejected(f"{what}: nanosec {nanosec} is not in [0, 1e9)", "malformed")
    return int(sec) * NANOSECONDS + int(nanosec)


def check_stamp_lead(stamp_ns: int, now_ns: int, lead_ns: float, what: str) -> None:
    """Refuse ``what`` stamped more than ``lead_ns`` ahead of the node's clock ``now_ns``."""
    if stamp_ns - now_ns > lead_ns:
        raise InputRejected(f"{what} is stamped {(stamp_ns - now_ns) * 1e-9:.3f} s ahead of "
                            f"this node's clock (at most {lead_ns * 1e-9:g} s)", "stamp_ahead")


# --- JSON --------------------------------------------------------------------------------
_JSON_ESCAPE = re.compile(r"\\.", re.DOTALL)
_JSON_STRING = re.compile(r'"[^"]*"')
_NOT_A_BRACKET = re.compile(r"[^\[\]{}]+")
_OPENING = np.zeros(256, dtype=np.int64)
_OPENING[[ord("["), ord("{")]] = 1
_CLOSING = np.zeros(256, dtype=np.int64)
_CLOSING[[ord("]"), ord("}")]] = 1
#: Digits of the longest integer a JSON text may hold (int64's 19 digits).
MAX_INTEGER_DIGITS = 19


def json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in a JSON text, in time linear in it.

    Brackets inside strings do not count: escapes go first (left to right, as JSON reads
    them), then everything between two quotes; each pass is one linear scan.  For an
    invalid text the figure may be too high (an unterminated string), never too low.
    """
    brackets = _NOT_A_BRACKET.sub("", _JSON_STRING.sub("", _JSON_ESCAPE.sub("", text)))
    if not brackets:
        return 0
    codes = np.frombuffer(brackets.encode("ascii"), dtype=np.uint8)
    return int(np.cumsum(_OPENING[codes] - _CLOSING[codes]).max())


def _refuse_constant(name: str) -> float:
    raise InputRejected(f"JSON holds {name}, which JSON does not allow", "invalid")


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INTEGER_DIGITS:
        raise InputRejected(f"JSON holds an integer of {len(text)} digits (at most "
                            f"{MAX_INTEGER_DIGITS})", "out_of_range")
    return int(text)


def _finite_float(text: str) -> float:
    number = float(text)
    if not math.isfinite(number):
        raise InputRejected(f"JSON holds {text[:40]}, too large for a float", "out_of_range")
    return number


def bounded_json(text: Any, max_chars: float, max_depth: float, what: str = "JSON") -> Any:
    """The value of a JSON text of at most ``max_chars`` and nesting ``max_depth``.

    Its size, then its nesting, are checked before it is parsed; integers longer than
    :data:`MAX_INTEGER_DIGITS` digits, floats beyond a float's range and NaN/Infinity are
    refused.  Anything else wrong is ``malformed``.
    """
    text = check_text(text, max_chars, what)
    depth = json_depth(text)
    if depth > max_depth:
        raise InputRejected(f"{what} is nested {depth} deep (at most {int(max_depth)})",
                            "too_large")
    try:
        return json.loads(text, parse_constant=_refuse_constant, parse_int=_bounded_int,
                          parse_float=_finite_float)
    except json.JSONDecodeError as error:
        raise InputRejected(f"{what} is not JSON ({error.msg} at {error.pos}): "
                            f"{text[:60]!r}", "malformed") from None
    except RecursionError:  # the depth check above makes this unreachable; kept as a net
        raise InputRejected(f"{what} is nested too deep", "too_large") from None
