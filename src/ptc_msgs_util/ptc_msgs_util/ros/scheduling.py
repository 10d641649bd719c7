"""A loop node applies its real-time parameters to itself (:mod:`ptc_msgs_util.realtime`)."""

from __future__ import annotations

from typing import Any

from rclpy.node import Node

from ptc_msgs_util import realtime


def apply_realtime_parameters(node: Node, values: dict[str, Any], role: str,
                              real_time: bool) -> str:
    """Apply ``realtime_priority`` and ``cpu_affinity`` of ``values``; log what came of it.

    Call it at the end of the node's construction, once every thread of the middleware is
    there.  In simulated time (``real_time`` false) nothing is applied: a lock-step loop has
    no deadline, and at real-time priority it would outrun the normal processes around it
    (the recorder).  Refusals are warnings, not errors.

    Returns:
        The scheduling the process runs with, e.g. ``SCHED_FIFO 50, cpus [1]``.

    Raises:
        ValueError: parameter values that mean nothing (the message names the parameter).
    """
    logger = node.get_logger()
    if not real_time:
        outcome = realtime.current()
        logger.info(f"simulated time: real-time settings not applied ({outcome.describe()})")
        return outcome.describe()
    outcome = realtime.apply_for_role(values["realtime_priority"], values["cpu_affinity"], role)
    for problem in outcome.problems:
        logger.warn(problem)
    logger.info(f"scheduling: {outcome.describe()}")
    return outcome.describe()
