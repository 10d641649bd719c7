"""A node's one input boundary on ROS: every subscription, service and parameter set.

Every message is a stranger's.  :class:`Ingress` is the only place the suite's nodes create
subscriptions and services (``test_package_habits.py`` checks it), and every callback it
makes does the same three things: parse the message (bytes: every subscription is raw, so
even a message that does not deserialize reaches the guard instead of the executor), check
it, and only then hand the typed value to the node.  Anything raised on the way becomes a
refusal named by the input's label and the kind of check (:class:`InputRejected`'s
``kind``; any other exception is kind ``unexpected``, with its type), counted
(:meth:`Ingress.status_values`: ``rejected_<label>`` and the ``rejections`` details, on the
node's ``/diagnostics`` status) and logged at most once a second per input; nothing
propagates, nothing reaches the node's loop.

The work per message is the parser's: each is bounded by a size checked first (the
``message_bytes`` of the node's limits table before anything is decoded, then the counts,
spans and depths of :mod:`ptc_msgs_util.boundary`).

A latched input's message whose publisher the graph has not named yet is kept, not refused
(:class:`HeldUntilNamed`): it comes once, and the name may follow it.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from ptc_msgs_util.boundary import InputRejected, SourceNotYetNamed, check_size
from ptc_msgs_util.ros.publisher_take import PublisherTake, TakenMessage
from ptc_msgs_util.ros.rejections import RejectionLog
from ptc_msgs_util.status_fields import rejection_values

#: The label of refused parameter sets (``rejected_parameters``).
PARAMETERS_LABEL = "parameters"
#: The kind of an exception that is not a refusal of the boundary's own (a parser's bug).
UNEXPECTED = "unexpected"


#: How long a latched message whose publisher the graph has not named is kept, s, and how
#: often it is offered again meanwhile, ns (discovery here names a node in 0.5 to 3 s).
UNNAMED_HOLD_S = 10.0
UNNAMED_RETRY_NS = 20_000_000
#: The most publishers a latched input keeps a message of (the newest each) meanwhile.
MAX_HELD_PUBLISHERS = 4


class HeldUntilNamed:
    """A latched input's taker that keeps a message the graph cannot attribute yet.

    A transient-local message comes once, when the subscription matches its publisher; the
    publisher's node name reaches this node on its own discovery topic, possibly later.
    Refused then (:class:`~ptc_msgs_util.boundary.SourceNotYetNamed`), it would be lost for
    the run (seen: a controller that never got its reference, and a lock-step robot that
    waited for its first command until the demo gave up).  Kept instead: the newest message
    of each of at most :data:`MAX_HELD_PUBLISHERS` publishers, offered again (:meth:`take`)
    every :data:`UNNAMED_RETRY_NS` until the graph names its sender, for at most
    :data:`UNNAMED_HOLD_S`; then it is a counted ``source`` refusal.

    Attributes:
        source: the subscription's own taker (:class:`PublisherTake`), set once it exists.
    """

    def __init__(self, hold_s: float = UNNAMED_HOLD_S,
                 retry_ns: int = UNNAMED_RETRY_NS) -> None:
        self.source: PublisherTake | None = None
        self._hold_ns = int(hold_s * 1e9)
        self._retry_ns = retry_ns
        #: GID -> (message, first held at ns, next offered at ns).
        self._held: dict[bytes, tuple[TakenMessage, int, int]] = {}
        self._offered: tuple[TakenMessage, int] | None = None

    @property
    def held(self) -> int:
        """Messages kept until their publishers are named."""
        return len(self._held)

    def take(self) -> TakenMessage | None:
        """The next new message; else a kept one due to be offered again; else None."""
        self._offered = None
        message = self.source.take()
        if message is not None:
            self._held.pop(message.publisher_gid, None)  # its publisher's newer message
            return message
        if not self._held:
            return None
        now = time.monotonic_ns()
        for gid, (kept, since, due) in self._held.items():
            if due <= now:
                del self._held[gid]
                self._offered = (kept, since)
                return kept
        return None

    def hold(self, message: TakenMessage) -> bool:
        """Keep ``message``, refused as not named yet; False once it is kept no longer."""
        now = time.monotonic_ns()
        offered, self._offered = self._offered, None
        since = offered[1] if offered is not None and offered[0] is message else now
        gid = message.publisher_gid
        if now - since >= self._hold_ns or (
                gid not in self._held and len(self._held) >= MAX_HELD_PUBLISHERS):
            return False
        self._held[gid] = (message, since, now + self._retry_ns)
        return True


#: The encapsulations a ROS 2 message may have (XCDR1: CDR big and little endian); rclpy
#: deserializes bytes with any other header as if it were one of these.
ENCAPSULATIONS = (b"\x00\x00", b"\x00\x01")


def deserializer(msg_type: Any, max_bytes: float, what: str) -> Callable[[bytes], Any]:
    """A parse step: at most ``max_bytes`` bytes, a CDR encapsulation, rclpy's deserialization.

    rclpy (Fast CDR) checks each sequence's count against the bytes left before it
    allocates, so the work is bounded by the size checked first.
    """

    def parse(data: bytes) -> Any:
        check_size(len(data), max_bytes, what)
        if data[:2] not in ENCAPSULATIONS:
            raise InputRejected(f"{what}: not CDR (encapsulation {bytes(data[:2]).hex()})",
                                "malformed")
        try:
            return deserialize_message(data, msg_type)
        except Exception as error:  # noqa: BLE001 - rclpy raises several types for bad bytes
            raise InputRejected(f"{what}: not a {msg_type.__name__} ({error})",
                                "malformed") from None

    return parse


class Ingress:
    """The node's input boundary (module docstring).

    Args:
        node: the node whose inputs these are.
        period_s: the longest a refusal waits to be logged again, per input.
    """

    def __init__(self, node: Node, period_s: float = 1.0) -> None:
        self._node = node
        self._log = RejectionLog(node.get_logger(), period_s)
        #: Input label -> kind -> refusals.
        self.details: dict[str, dict[str, int]] = {}
        self._topics: dict[str, str] = {}
        self._unexpected_shown: set[str] = set()

    # --- refusals --------------------------------------------------------------------------
    def reject(self, label: str, kind: str, reason: str) -> None:
        """Count a refusal of input ``label`` of ``kind``, and log it (rate-limited)."""
        kinds = self.details.setdefault(label, {})
        kinds[kind] = kinds.get(kind, 0) + 1
        where = self._topics.get(label, label)
        self._log.reject(label, reason, f"refused on {where} ({kind})")

    def _unexpected(self, label: str, error: Exception) -> None:
        self.reject(label, UNEXPECTED, f"{type(error).__name__}: {str(error)[:200]}")
        if label not in self._unexpected_shown:  # the first one whole: it is a parser's bug
            self._unexpected_shown.add(label)
            self._node.get_logger().error(
                f"unexpected error on {self._topics.get(label, label)} (refused; the node "
                f"goes on):\n{''.join(traceback.format_exception(error))[-2000:]}")

    @property
    def totals(self) -> dict[str, int]:
        """Input label -> refusals of every kind."""
        return {label: sum(kinds.values()) for label, kinds in self.details.items()}

    def total(self, label: str) -> int:
        return sum(self.details.get(label, {}).values())

    def status_values(self) -> dict[str, str]:
        """The ``rejected_<label>`` counters and the ``rejections`` details of a status."""
        return rejection_values(self.totals, self.details)

    # --- callbacks -----------------------------------------------------------------------
    def guard(self, label: str, parse: Callable[[Any], Any],
              deliver: Callable[[Any], None],
              held: HeldUntilNamed | None = None) -> Callable[[Any], None]:
        """The callback: ``deliver(parse(message))``; whatever is raised, a counted refusal.

        ``deliver`` may refuse too (raise :class:`InputRejected`): a lease, say.  With
        ``held``, a message whose sender the graph has not named yet is kept there instead.
        """

        def callback(message: Any) -> None:
            try:
                deliver(parse(message))
            except SourceNotYetNamed as error:
                if held is None or not held.hold(message):
                    self.reject(error.label or label, error.kind, str(error))
            except InputRejected as error:
                self.reject(error.label or label, error.kind, str(error))
            except Exception as error:  # noqa: BLE001 - a stranger's message never ends the node
                self._unexpected(label, error)

        return callback

    def subscribe(self, msg_type: Any, topic: str, label: str, parse: Callable[[bytes], Any],
                  deliver: Callable[[Any], None], qos, held: HeldUntilNamed | None = None,
                  **options):
        """A raw subscription whose messages go through :meth:`guard`.

        ``parse`` gets the serialized bytes (:func:`deserializer` makes the usual first step).
        """
        self._topics[label] = topic
        return self._node.create_subscription(
            msg_type, topic, self.guard(label, parse, deliver, held), qos, raw=True, **options)

    def subscribe_taken(self, msg_type: Any, topic: str, label: str,
                        parse: Callable[[TakenMessage], Any], deliver: Callable[[Any], None],
                        qos, latched: bool = False
                        ) -> tuple[Any, PublisherTake | HeldUntilNamed]:
        """A raw subscription taken with its publisher's GID (:class:`PublisherTake`).

        Returns the subscription and its taker; a loop takes with the taker and calls the
        subscription's (guarded) callback with each :class:`TakenMessage`.  ``latched``: the
        taker keeps the messages of publishers not named yet (:class:`HeldUntilNamed`).
        """
        held = HeldUntilNamed() if latched else None
        subscription = self.subscribe(msg_type, topic, label, parse, deliver, qos, held)
        take = PublisherTake(subscription)
        if held is None:
            return subscription, take
        held.source = take
        return subscription, held

    def serve(self, srv_type: Any, name: str, label: str,
              handler: Callable[[Any, Any], Any]):
        """A service whose handler's exceptions are counted refusals (the response says so)."""
        self._topics[label] = name

        def callback(request: Any, response: Any) -> Any:
            try:
                return handler(request, response)
            except Exception as error:  # noqa: BLE001 - a caller's request never ends the node
                if isinstance(error, InputRejected):
                    self.reject(label, error.kind, str(error))
                else:
                    self._unexpected(label, error)
                for field, value in (("success", False), ("message", f"refused: {error}")):
                    if hasattr(response, field):
                        setattr(response, field, value)
                return response

        return self._node.create_service(srv_type, name, callback)

    def on_set_parameters(self, callback: Callable[[list], SetParametersResult]) -> None:
        """A parameters callback whose exceptions refuse the set (counted, with the reason)."""
        self._topics[PARAMETERS_LABEL] = "parameter set"

        def guarded(parameters: list) -> SetParametersResult:
            try:
                result = callback(parameters)
            except Exception as error:  # noqa: BLE001 - a caller's values never end the node
                if isinstance(error, InputRejected):
                    self.reject(PARAMETERS_LABEL, error.kind, str(error))
                else:
                    self._unexpected(PARAMETERS_LABEL, error)
                return SetParametersResult(successful=False, reason=f"refused: {error}")
            if not result.successful:
                self.reject(PARAMETERS_LABEL, "invalid", result.reason)
            return result

        self._node.add_on_set_parameters_callback(guarded)
