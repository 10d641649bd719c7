"""``ptc_bringup``'s errors, under :class:`ptc_msgs_util.errors.PtcError`."""

from __future__ import annotations

from ptc_msgs_util.errors import PtcError


class BringupError(PtcError):
    """Base of ``ptc_bringup``'s errors."""


class SpecError(BringupError, ValueError):
    """A sweep spec that does not describe runs; the message names the field."""
