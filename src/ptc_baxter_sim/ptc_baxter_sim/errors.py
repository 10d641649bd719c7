"""``ptc_baxter_sim``'s errors, under :class:`ptc_msgs_util.errors.PtcError`."""

from __future__ import annotations

from ptc_msgs_util.errors import PtcError


class SimulatedRobotError(PtcError):
    """Base of ``ptc_baxter_sim``'s errors."""


class PlantSetupError(SimulatedRobotError, ValueError):
    """A plant, disturbance, payload or initial state the simulation cannot start from."""


class RobotConfigError(SimulatedRobotError, ValueError):
    """A command timeout or hold gain Baxter's behaviours (:mod:`~ptc_baxter_sim.robot`) refuse."""
