"""``ptc_trajectory``'s errors, under :class:`ptc_msgs_util.errors.PtcError`."""

from __future__ import annotations

from ptc_msgs_util.errors import PtcError


class TrajectoryError(PtcError):
    """Base of ``ptc_trajectory``'s errors."""


class WaypointFileError(TrajectoryError, ValueError):
    """A waypoint file that cannot be turned into a reference; the message names the line."""
